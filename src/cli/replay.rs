//! `flapwing replay FILE.mcap`: republish a recording on ROS 2 with its timing, or (`--to-node`)
//! feed its commands into a fresh simulation and compare the states message by message.

use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::app::replay::{self, ReplayConfig, ReplaySummary};
use flapwing::bag::folder::BagSet;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::rerun::{self, RecordedRun, RerunReport};
use flapwing::readable::Readable;
use flapwing::ros::shutdown;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The recording (MCAP, ROS 2 profile): a file, or a bag folder (its files in sequence).
    #[arg(value_name = "FILE.mcap|FOLDER")]
    file: PathBuf,
    /// Playback speed: 1.0 = as recorded, 2.0 = twice as fast.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    rate: f64,
    /// Start again at the end, until SIGINT/SIGTERM.
    #[arg(long = "loop")]
    repeat: bool,
    /// Only these topics (comma-separated). Default: every topic the node published (not the
    /// commands and parameter events it received).
    #[arg(long, value_delimiter = ',', value_name = "TOPIC,...")]
    topics: Option<Vec<String>>,
    /// Skip this many seconds from the first message.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    start: f64,
    /// Play only this many seconds (recorded time).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Node name to publish as (default: the recorded node's, e.g. /flapwing).
    #[arg(long, value_name = "/NS/NAME")]
    name: Option<String>,
    /// Wall seconds between creating the publishers and the first message (DDS discovery).
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    delay: f64,
    /// Do not publish: rerun the recorded commands in a fresh engine and compare its states,
    /// aero, power and wingbeat summaries with the recorded ones (exit 1 if they differ).
    #[arg(long)]
    to_node: bool,
    /// With --to-node: largest |difference| allowed per field (default 0: identical bytes).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    tolerance: f64,
    /// With --to-node: print the report as JSON.
    #[arg(long)]
    json: bool,
    #[arg(long, help = super::damage::SKIP_HELP)]
    skip_damaged: bool,
}

fn print_rerun(r: &RerunReport, tolerance: f64) {
    println!(
        "flapwing replay --to-node: {} steps rerun, {} controls applied, divergences {} recorded / {} rerun",
        r.steps, r.controls_applied, r.divergences_recorded, r.divergences_rerun
    );
    for t in &r.topics {
        println!(
            "  {:32} {:>8} recorded {:>8} compared {:>8} identical  max |diff| {:.3e}  {}",
            t.type_name,
            t.recorded,
            t.compared,
            t.identical,
            t.max_abs_diff,
            if t.reproduced(tolerance) {
                "ok"
            } else {
                "DIFFERS"
            }
        );
        if let Some(m) = &t.first_mismatch {
            println!("    first difference: {m}");
        }
    }
    for p in &r.problems {
        println!("  problem: {p}");
    }
}

fn to_node(args: &Args) -> Result<()> {
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        bail!(
            "--tolerance {} must be a number >= 0",
            Readable(args.tolerance)
        );
    }
    let set = BagSet::open(&args.file, args.skip_damaged)?;
    super::damage::warn_set(&set);
    let run =
        RecordedRun::from_bag(&set, ReadOptions::skipping(args.skip_damaged)).map_err(|e| {
            // Damage errors name the file already.
            if e.is_damage() {
                anyhow::Error::new(e)
            } else {
                anyhow::Error::new(e).context(args.file.display().to_string())
            }
        })?;
    if let Some(t) = &run.truncated {
        eprintln!(
            "flapwing replay: warning: the recording ends early ({t}); comparing what is readable"
        );
    }
    let report = rerun::rerun(&run)?;
    if args.json {
        let skipped = serde_json::json!({
            "skipped_chunks": run.skipped,
            "lost": run.lost,
            "data_section": run.data_section,
            "truncated": run.truncated,
        });
        let mut doc = serde_json::to_value(&report)?;
        if let (Some(o), Some(d)) = (doc.as_object_mut(), skipped.as_object()) {
            o.extend(d.clone());
        }
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print_rerun(&report, args.tolerance);
    }
    super::damage::report_skipped(
        set.path(),
        &run.skipped,
        run.lost.as_ref(),
        run.data_section,
    );
    if !report.reproduced(args.tolerance) {
        std::process::exit(1);
    }
    Ok(())
}

fn print_replay(s: &ReplaySummary) {
    println!(
        "flapwing replay: {} messages as {} in {:.2} s ({} loop(s), {} errors); lateness p50 {:.0} us p99 {:.0} us max {:.0} us",
        s.sent,
        s.node,
        s.wall_seconds,
        s.loops,
        s.errors,
        s.late_p50_us,
        s.late_p99_us,
        s.late_max_us
    );
    for (topic, ty, n) in &s.topics {
        println!("  {topic:32} {ty:40} {n}");
    }
    if let Some(t) = &s.truncated {
        println!("  the recording ends early: {t}");
    }
}

pub fn run(args: Args) -> Result<()> {
    if args.to_node {
        return to_node(&args);
    }
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate {} must be a number > 0", Readable(args.rate));
    }
    if !(args.start.is_finite() && args.start >= 0.0) {
        bail!(
            "--start {} must be a number of seconds >= 0",
            Readable(args.start)
        );
    }
    if let Some(d) = args.duration
        && !(d.is_finite() && d >= 0.0)
    {
        bail!(
            "--duration {} must be a number of seconds >= 0",
            Readable(d)
        );
    }
    if !(args.delay.is_finite() && args.delay >= 0.0) {
        bail!(
            "--delay {} must be a number of seconds >= 0",
            Readable(args.delay)
        );
    }
    let set = BagSet::open(&args.file, args.skip_damaged)?;
    let config = ReplayConfig {
        rate: args.rate,
        repeat: args.repeat,
        topics: args.topics.clone(),
        start: args.start,
        duration: args.duration,
        node: args.name.clone(),
        domain_id: super::node::domain_id()?,
        delay: args.delay,
        read: ReadOptions::skipping(args.skip_damaged),
    };
    let stop = shutdown::install();
    super::damage::warn_set(&set);
    let summary = replay::run(&set, &config, stop).context("replay")?;
    print_replay(&summary);
    super::damage::report_skipped(set.path(), &summary.skipped, None, summary.data_section);
    Ok(())
}
