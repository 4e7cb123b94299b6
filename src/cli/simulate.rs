//! `flapwing simulate`: one case from rest, thesis protocol (§3.1).

use super::output;
use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::analysis::{self, Averaging, RunOptions};
use flapwing::config::{ParamsFile, validate_run};
use flapwing::model::{ChordReading, WingModel, WingParameters};
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// Write the time series (SI units) of the whole run to FILE as CSV.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Draw the wing trajectory (Fig. 3.4) and kinematics (Fig. 3.5) of the last stroke cycle
    /// into DIR (PNG and SVG).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// The flags that define a case: parameter file, coefficient overrides, protocol.
#[derive(ClapArgs, Debug)]
pub struct CaseArgs {
    /// Parameter file (ROS 2 layout, SI units), e.g. params/r3.yaml. Default: built-in (case R3).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Stroke stiffness coefficient k̂φ (overrides the file).
    #[arg(long, allow_negative_numbers = true)]
    k_phi: Option<f64>,
    /// Deviation stiffness coefficient k̂θ.
    #[arg(long, allow_negative_numbers = true)]
    k_theta: Option<f64>,
    /// Rotation stiffness coefficient k̂ψ.
    #[arg(long, allow_negative_numbers = true)]
    k_psi: Option<f64>,
    /// Input torque coefficient M̂max.
    #[arg(long, allow_negative_numbers = true)]
    m_max: Option<f64>,
    /// Wingbeats simulated from rest (thesis: 40).
    #[arg(long)]
    beats: Option<u32>,
    /// Last wingbeats evaluated (thesis: 10).
    #[arg(long)]
    eval_beats: Option<u32>,
    /// Relative tolerance of the adaptive solver.
    #[arg(long)]
    rtol: Option<f64>,
    /// Relative tolerance before the evaluation window (default: --rtol throughout).
    #[arg(long)]
    transient_rtol: Option<f64>,
    /// Aerodynamic chord: inertia-implied (default) or printed-r1.
    #[arg(long, value_parser = parse_chord)]
    chord_model: Option<ChordReading>,
    /// Means over time (default) or over the solver's output points (MATLAB-style).
    #[arg(long, value_parser = parse_averaging)]
    averaging: Option<Averaging>,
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

/// Built-in defaults, then the file, then the flags; validated.
pub fn resolve(args: &CaseArgs) -> Result<(WingParameters, RunOptions)> {
    let mut params = WingParameters::default();
    let mut run = RunOptions::default();
    if let Some(path) = &args.params {
        let file = ParamsFile::load(path)?;
        file.apply(&mut params, &mut run, &path.display().to_string())?;
    }
    let c = &mut params.coefficients;
    for (dst, src) in [
        (&mut c.k_phi, args.k_phi),
        (&mut c.k_theta, args.k_theta),
        (&mut c.k_psi, args.k_psi),
        (&mut c.m_max, args.m_max),
    ] {
        if let Some(v) = src {
            *dst = v;
        }
    }
    if let Some(v) = args.beats {
        run.beats = v;
    }
    if let Some(v) = args.eval_beats {
        run.eval_beats = v;
    } else if run.eval_beats > run.beats {
        run.eval_beats = run.beats;
    }
    if let Some(v) = args.rtol {
        run.rtol = v;
    }
    if args.transient_rtol.is_some() {
        run.transient_rtol = args.transient_rtol;
    }
    if let Some(v) = args.chord_model {
        params.options.chord = v;
    }
    if let Some(v) = args.averaging {
        run.averaging = v;
    }
    params.validate().context("invalid parameters")?;
    if let Err(m) = validate_run(&run) {
        bail!("invalid run options: {m}");
    }
    Ok((params, run))
}

pub fn run(args: Args) -> Result<()> {
    let (params, mut run) = resolve(&args.case)?;
    run.keep_transient = args.csv.is_some();
    let model = WingModel::new(params)?;
    let (summary, traj) = analysis::simulate(&model, &run);
    if let Some(path) = &args.csv {
        let rows = analysis::summary::series(&model, &traj);
        output::write_series_csv(path, &rows)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(dir) = &args.plot {
        let c = model.coefficients();
        let label = super::case_plots::coefficient_label(&c);
        let case = super::case_plots::Case {
            label,
            model: &model,
            trajectory: &traj,
        };
        let files = super::case_plots::draw(dir, "", "", &[case])?;
        if !args.json {
            println!(
                "  figures: {}",
                files
                    .iter()
                    .map(|f| f.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if args.json {
        println!("{}", output::summary_json(&model, &summary, &run)?);
    } else {
        print!("{}", output::summary_table(&model, &summary));
    }
    Ok(())
}
