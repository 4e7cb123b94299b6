//! `flapwing export FILE.mcap --csv DIR`: one CSV per topic, decoded from the file's own
//! schemas (any ROS 2 recording).

use anyhow::Result;
use clap::Args as ClapArgs;
use flapwing::bag::export;
use flapwing::bag::folder::BagSet;
use flapwing::bag::messages::ReadOptions;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The recording: a file, or a bag folder (its files exported as one recording).
    #[arg(value_name = "FILE.mcap|FOLDER")]
    file: PathBuf,
    /// Write one CSV file per topic into DIR (created if missing).
    #[arg(long, value_name = "DIR")]
    csv: PathBuf,
    /// Only these topics (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "TOPIC,...")]
    topics: Option<Vec<String>>,
    #[arg(long, help = super::damage::SKIP_HELP)]
    skip_damaged: bool,
}

pub fn run(args: Args) -> Result<()> {
    let set = BagSet::open(&args.file, args.skip_damaged)?;
    super::damage::warn_set(&set);
    let report = export::export_csv(
        &set,
        &args.csv,
        args.topics.as_deref(),
        ReadOptions::skipping(args.skip_damaged),
    )?;
    for bag in set.bags() {
        if let Some(d) = bag.damage() {
            eprintln!(
                "flapwing: note: {} is damaged or unfinished ({}); exported its {} readable messages",
                bag.path().display(),
                d.reason,
                bag.message_count()
            );
        }
    }
    for s in &report.skipped {
        eprintln!("flapwing: warning: {} skipped: {}", s.topic, s.reason);
    }
    for t in &report.topics {
        println!(
            "  {}  {}  {} messages, {} columns -> {}",
            t.topic,
            t.type_name,
            t.messages,
            t.columns + 3,
            t.file.display()
        );
    }
    println!(
        "exported {} topic(s), {} messages, into {}",
        report.topics.len(),
        report.topics.iter().map(|t| t.messages).sum::<u64>(),
        args.csv.display()
    );
    super::damage::report_skipped(
        set.path(),
        &report.skipped_chunks,
        report.lost.as_ref(),
        report.data_section,
    );
    Ok(())
}
