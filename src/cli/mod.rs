//! Subcommands. Each parses its flags, calls the library and prints; errors become one line on
//! stderr and exit code 2.

mod bench;
mod output;
mod simulate;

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
    /// Time one case in-process: integration, analysis, one derivative evaluation.
    Bench(bench::Args),
}

pub fn main() -> ExitCode {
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
        Command::Bench(args) => bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("flapwing: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
