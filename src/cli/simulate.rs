//! `flapwing simulate`: one case from rest, thesis protocol (§3.1).

use super::output;
use super::protocol::ProtocolArgs;
use anyhow::{Context, Result};
use clap::Args as ClapArgs;
use flapwing::analysis::{self, RunOptions};
use flapwing::model::{WingModel, WingParameters};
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
    /// Write the whole run (state, aero, power, /tf at every dense sample, one wingbeat summary
    /// per wingbeat) to FILE as an MCAP recording with the node's topics; time = simulated time.
    #[arg(long, value_name = "FILE.mcap")]
    mcap: Option<PathBuf>,
}

/// The flags that define a case: the protocol and the coefficient overrides.
#[derive(ClapArgs, Debug)]
pub struct CaseArgs {
    #[command(flatten)]
    protocol: ProtocolArgs,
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
}

/// Built-in defaults, then the file, then the flags; validated.
pub fn resolve(args: &CaseArgs) -> Result<(WingParameters, RunOptions)> {
    args.protocol.resolve_with(|p| {
        let c = &mut p.coefficients;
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
    })
}

pub fn run(args: Args) -> Result<()> {
    let (params, mut run) = resolve(&args.case)?;
    run.keep_transient = args.csv.is_some() || args.mcap.is_some();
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
    if let Some(path) = &args.mcap {
        let counts = write_mcap(path, &model, &traj, &summary, &run)?;
        if !args.json {
            let n: u64 = counts.iter().map(|c| c.messages).sum();
            println!("  recording: {} ({n} messages)", path.display());
        }
    }
    if args.json {
        println!("{}", output::summary_json(&model, &summary, &run)?);
    } else {
        print!("{}", output::summary_table(&model, &summary));
    }
    Ok(())
}

fn write_mcap(
    path: &std::path::Path,
    model: &WingModel,
    traj: &analysis::Trajectory,
    summary: &analysis::RunSummary,
    run: &RunOptions,
) -> Result<Vec<flapwing::bag::writer::TopicCount>> {
    let info = flapwing::msgs::run_info::RunInfo {
        source: "simulate",
        node: "/flapwing",
        params: model.params(),
        engine: None,
        extra: vec![
            ("run_options", serde_json::to_string(run)?),
            ("summary", output::summary_json(model, summary, run)?),
            (
                "time_base",
                "simulated time from the start of the run".into(),
            ),
        ],
    };
    let meta = flapwing::msgs::run_info::run_metadata(&info);
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let w = std::io::BufWriter::new(file);
    flapwing::bag::simulation::write(w, Default::default(), model, traj, meta)
        .with_context(|| format!("cannot write {}", path.display()))
}
