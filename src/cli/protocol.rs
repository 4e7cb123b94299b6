//! Flags shared by the commands that run cases (simulate, bench, sweep, optimize): the base
//! parameter file and the protocol's overrides, resolved in one place: built-in defaults, then
//! the file, then the flags; validated.

use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::analysis::{Averaging, RunOptions};
use flapwing::config::{ParamsFile, validate_run};
use flapwing::model::{ChordReading, WingParameters};
use std::path::PathBuf;

#[derive(ClapArgs, Debug, Clone)]
pub struct ProtocolArgs {
    /// Parameter file (ROS 2 layout, SI units), e.g. params/r3.yaml. Default: built-in (case R3).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Wingbeats simulated from rest (thesis: 40).
    #[arg(long)]
    pub beats: Option<u32>,
    /// Last wingbeats evaluated (thesis: 10).
    #[arg(long)]
    pub eval_beats: Option<u32>,
    /// Relative tolerance of the adaptive solver.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Relative tolerance of the transient, up to ten wingbeats before the evaluation window
    /// (default: 10 × --rtol; docs/model.md §13).
    #[arg(long)]
    pub transient_rtol: Option<f64>,
    /// Aerodynamic chord: inertia-implied (default) or printed-r1.
    #[arg(long, value_parser = parse_chord)]
    pub chord_model: Option<ChordReading>,
    /// Means over time (default) or over the solver's output points (MATLAB-style).
    #[arg(long, value_parser = parse_averaging)]
    pub averaging: Option<Averaging>,
    /// Locate the lift switch (ω_z = 0) and restart on its far side instead of stepping through
    /// the regularised switch (docs/model.md §7; moves the violent cases' answers).
    #[arg(long)]
    pub locate_switch: bool,
    /// Integrate every wingbeat, also those that only repeat a motion settled onto a periodic
    /// orbit (by default taken as copies of the wingbeat before; docs/model.md §19).
    #[arg(long)]
    pub all_beats: bool,
}

pub fn parse_chord(s: &str) -> Result<ChordReading, String> {
    match s {
        "inertia-implied" => Ok(ChordReading::InertiaImplied),
        "printed-r1" => Ok(ChordReading::PrintedR1),
        _ => Err(format!(
            "unknown chord model `{s}` (inertia-implied, printed-r1)"
        )),
    }
}

pub fn parse_averaging(s: &str) -> Result<Averaging, String> {
    match s {
        "time" => Ok(Averaging::Time),
        "solver-points" => Ok(Averaging::SolverPoints),
        _ => Err(format!("unknown averaging `{s}` (time, solver-points)")),
    }
}

impl ProtocolArgs {
    /// Defaults ← file ← flags, then `adjust` (e.g. coefficient overrides), then validation.
    pub fn resolve_with(
        &self,
        adjust: impl FnOnce(&mut WingParameters),
    ) -> Result<(WingParameters, RunOptions)> {
        let mut params = WingParameters::default();
        let mut run = RunOptions::default();
        if let Some(path) = &self.params {
            ParamsFile::load(path)?.apply(&mut params, &mut run, &path.display().to_string())?;
        }
        if let Some(v) = self.beats {
            run.beats = v;
        }
        if let Some(v) = self.eval_beats {
            run.eval_beats = v;
        } else if run.eval_beats > run.beats {
            run.eval_beats = run.beats;
        }
        if let Some(v) = self.rtol {
            run.rtol = v;
        }
        if self.transient_rtol.is_some() {
            run.transient_rtol = self.transient_rtol;
        }
        if let Some(v) = self.chord_model {
            params.options.chord = v;
        }
        if let Some(v) = self.averaging {
            run.averaging = v;
        }
        if self.locate_switch {
            run.locate_switch = true;
        }
        if self.all_beats {
            run.all_beats = true;
        }
        adjust(&mut params);
        params.validate().context("invalid parameters")?;
        if let Err(m) = validate_run(&run) {
            bail!("invalid run options: {m}");
        }
        Ok((params, run))
    }
}
