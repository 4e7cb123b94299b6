//! Subcommands. Each parses its flags, calls the library and prints; errors become one line on
//! stderr and exit code 2 (1 for damage found in a recording, with a hint on what reads on).

mod bench;
mod case_plots;
mod damage;
mod export;
mod foxglove_args;
mod inspect;
mod logging;
mod merge;
mod node;
mod optimize;
mod output;
mod protocol;
mod repair;
mod replay;
mod reproduce;
mod simulate;
mod sweep;
mod sweep_plots;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "flapwing",
    version,
    about = "Virtual flapping-wing actuator testbed (Yi Qin 2014): simulate the three-DOF wing"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one case from rest and report lift, power loading and kinematics.
    Simulate(simulate::Args),
    /// Run a grid of cases in parallel (thesis §3.2): one CSV row per case.
    Sweep(sweep::Args),
    /// Join the CSV files of `sweep --shard K/N` runs.
    Merge(merge::Args),
    /// Find optimal springs: GA + Nelder-Mead (thesis ch. 4).
    Optimize(optimize::Args),
    /// Regenerate the thesis's tables and figures into DIR with a report.md.
    Reproduce(reproduce::Args),
    /// Run the wing as a ROS 2 node in real time (topics, services, parameters).
    Node(node::Args),
    /// Time one case in-process: integration, analysis, one derivative evaluation.
    Bench(bench::Args),
    /// Describe an MCAP recording: topics, counts, rates, QoS, metadata, finished or crashed.
    Inspect(inspect::Args),
    /// Write an MCAP recording's topics as CSV files (any ROS 2 recording).
    Export(export::Args),
    /// Copy the readable part of a crashed MCAP recording into a finished file.
    Repair(repair::Args),
    /// Republish an MCAP recording on ROS 2 (or serve it to Foxglove) with its timing, or rerun
    /// its commands (--to-node).
    Replay(replay::Args),
}

pub fn main() -> ExitCode {
    logging::init();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Optimize(args) => optimize::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Node(args) => node::run(args),
        Command::Inspect(args) => match inspect::run(args) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::Export(args) => export::run(args),
        Command::Repair(args) => repair::run(args),
        Command::Replay(args) => replay::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if damage::is_damage(&e) => {
            eprintln!("flapwing: error: {e:#}");
            eprintln!(
                "flapwing: the recording is damaged: `--skip-damaged` reads on without the damaged part, `flapwing repair` copies the rest into a whole file"
            );
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("flapwing: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
