//! `flapwing repair IN OUT`: the readable part of a crashed or damaged recording, as a finished
//! file; every damaged chunk dropped is listed.

use anyhow::Result;
use clap::Args as ClapArgs;
use flapwing::bag::inspect::utc_iso8601;
use flapwing::bag::repair;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The damaged or unfinished recording.
    #[arg(value_name = "IN.mcap")]
    input: PathBuf,
    /// The finished copy to write (must differ from IN).
    #[arg(value_name = "OUT.mcap")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    let r = repair::repair(&args.input, &args.output)?;
    let span = match (r.start_ns, r.end_ns) {
        (Some(a), Some(b)) => format!(
            "{} .. {} ({:.3} s)",
            utc_iso8601(a),
            utc_iso8601(b),
            b.saturating_sub(a) as f64 * 1e-9
        ),
        _ => "no messages".to_owned(),
    };
    println!(
        "repaired {} -> {}: {} messages recovered, {span}",
        r.input.display(),
        r.output.display(),
        r.messages
    );
    println!(
        "  {} channels, {} schemas, {} metadata records, {} attachments",
        r.channels, r.schemas, r.metadata_records, r.attachments
    );
    if r.input_finished && r.whole() {
        println!("  the input was already finished: nothing lost");
    } else {
        println!("  lost: {}", r.lost());
    }
    Ok(())
}
