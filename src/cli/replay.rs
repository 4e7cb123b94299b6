//! `flapwing replay FILE.mcap`: republish a recording on ROS 2 with its timing, serve it to
//! Foxglove (`--foxglove`, no DDS), or (`--to-node`) feed its commands into a fresh simulation
//! and compare the states message by message.

use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::app::replay::{self, ReplayConfig, ReplaySummary};
use flapwing::bag::folder::BagSet;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::rerun::{RerunReport, StreamedRun};
use flapwing::foxglove::ServerConfig;
use flapwing::foxglove::replay as fox_replay;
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
    #[command(flatten)]
    foxglove: super::foxglove_args::FoxgloveArgs,
    /// With --foxglove: start playing --delay seconds after a client first subscribes.
    #[arg(long, requires = "foxglove")]
    wait_subscriber: bool,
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
    let streamed =
        StreamedRun::from_bag(&set, ReadOptions::skipping(args.skip_damaged)).map_err(|e| {
            // Damage errors name the file already.
            if e.is_damage() {
                anyhow::Error::new(e)
            } else {
                anyhow::Error::new(e).context(args.file.display().to_string())
            }
        })?;
    let run = &streamed.run;
    if let Some(t) = &run.truncated {
        eprintln!(
            "flapwing replay: warning: the recording ends early ({t}); comparing what is readable"
        );
    }
    let report = streamed.rerun(&set)?;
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

fn print_foxglove(s: &fox_replay::ReplaySummary) {
    let pct = |cpu: Option<f64>| match cpu {
        Some(c) if s.play_seconds > 0.0 => format!("{:.1} %", 100.0 * c / s.play_seconds),
        _ => "n/a".into(),
    };
    println!(
        "flapwing replay --foxglove: {} messages in {:.2} s ({} loop(s)); lateness p50 {:.0} us p99 {:.0} us max {:.0} us",
        s.played, s.wall_seconds, s.loops, s.late_p50_us, s.late_p99_us, s.late_max_us
    );
    println!(
        "  clients: {} connection(s), {} messages dropped for slow clients; CPU while playing: process {}, server thread {} of a core",
        s.clients.connections,
        s.clients.dropped,
        pct(s.cpu_process_s),
        pct(s.cpu_server_thread_s)
    );
    for c in &s.clients.clients {
        println!(
            "  client {}: {} subscriptions, {} dropped{}",
            c.id,
            c.subscriptions,
            c.dropped,
            if c.connected { "" } else { " (gone)" }
        );
    }
    for (topic, schema, n, sent) in &s.topics {
        println!("  {topic:32} {schema:40} {n:>8} played {sent:>8} sent");
    }
    if let Some(t) = &s.truncated {
        println!("  the recording ends early: {t}");
    }
}

fn foxglove(args: &Args, server: ServerConfig) -> Result<()> {
    let set = BagSet::open(&args.file, args.skip_damaged)?;
    let config = fox_replay::ReplayConfig {
        rate: args.rate,
        repeat: args.repeat,
        topics: args.topics.clone(),
        start: args.start,
        duration: args.duration,
        delay: args.delay,
        wait_subscriber: args.wait_subscriber,
        read: ReadOptions::skipping(args.skip_damaged),
        server,
    };
    let stop = shutdown::install();
    super::damage::warn_set(&set);
    let summary = fox_replay::run(&set, &config, stop, |a| {
        // One line a script can wait for, then the address to give Foxglove.
        println!("flapwing replay: serving Foxglove on ws://{a}");
    })
    .context("replay --foxglove")?;
    print_foxglove(&summary);
    super::damage::report_skipped(set.path(), &summary.skipped, None, summary.data_section);
    Ok(())
}

pub fn run(args: Args) -> Result<()> {
    if args.to_node {
        if args.foxglove.foxglove.is_some() {
            bail!("--to-node and --foxglove exclude each other");
        }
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
    if let Some(server) = args.foxglove.server()? {
        return foxglove(&args, server);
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
