//! `flapwing merge`: joins the CSV files of `flapwing sweep --shard K/N` into one file in case
//! order, refusing mismatched headers and duplicated cases, reporting missing ones.

use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::study::table;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Shard files written by `flapwing sweep --shard K/N`.
    #[arg(required = true, value_name = "SHARD.csv")]
    inputs: Vec<PathBuf>,
    /// Merged output file.
    #[arg(long, short, value_name = "FILE")]
    out: PathBuf,
    /// Number of cases in the whole grid: fail if any is missing.
    #[arg(long)]
    expect: Option<usize>,
    /// Draw the sweep's maps (as `sweep --plot`) from the merged table into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let mut tables = Vec::new();
    for path in &args.inputs {
        let origin = path.display().to_string();
        let text =
            std::fs::read_to_string(path).with_context(|| format!("cannot read {origin}"))?;
        tables.push((origin.clone(), table::parse(&text, &origin)?));
    }
    let merged = table::merge(&tables)?;
    let gaps = merged.gaps(args.expect);
    if args.expect.is_some() && !gaps.is_empty() {
        let shown: Vec<String> = gaps.iter().take(10).map(|g| g.to_string()).collect();
        bail!(
            "{} of {} cases missing (first: {}): is a shard absent?",
            gaps.len(),
            args.expect.unwrap_or(0),
            shown.join(", ")
        );
    }
    std::fs::write(&args.out, merged.to_text())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if let Some(dir) = &args.plot {
        let cells = super::sweep_plots::cells_from_table(&merged)?;
        let files = super::sweep_plots::draw(dir, &cells)?;
        println!("  figures: {} files in {}", files.len(), dir.display());
    }
    println!(
        "merged {} files, {} cases -> {}{}",
        tables.len(),
        merged.rows.len(),
        args.out.display(),
        if gaps.is_empty() {
            String::new()
        } else {
            format!(" ({} index gaps)", gaps.len())
        }
    );
    Ok(())
}
