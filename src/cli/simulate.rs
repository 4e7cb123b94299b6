//! `flapwing simulate`: one case from rest, thesis protocol (§3.1).

use super::output;
use super::protocol::ProtocolArgs;
use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::analysis::{self, Averaging, RunOptions};
use flapwing::config::{ParamsFile, WaveformKeys};
use flapwing::model::{
    ActuatedWing, Actuation, ActuatorKind, ActuatorParams, WaveShape, Waveform, WingModel,
    WingParameters,
};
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
    #[command(flatten)]
    drive: DriveArgs,
}

/// The drive source and the built-in waveform it is fed (docs/hil.md). Each overrides the
/// parameter file's key of the same name.
#[derive(ClapArgs, Debug)]
pub struct DriveArgs {
    /// What drives the stroke: internal (M_max cos 2πft, the thesis), torque (N·m), dc_motor or
    /// piezo (volts); file key `actuator`.
    #[arg(long, value_name = "KIND")]
    actuator: Option<String>,
    /// Amplitude of the waveform fed to the actuator: V (dc_motor, piezo) or N·m (torque;
    /// default there: the internal M_max). File key `drive_amplitude`.
    #[arg(long, value_name = "U", allow_negative_numbers = true)]
    drive_amplitude: Option<f64>,
    /// Constant added to the waveform, V or N·m (piezo default: half the bias). `drive_offset`.
    #[arg(long, value_name = "U", allow_negative_numbers = true)]
    drive_offset: Option<f64>,
    /// The piezo's bias rail, V (the second channel; default 0). `drive_bias`.
    #[arg(long, value_name = "V", allow_negative_numbers = true)]
    drive_bias: Option<f64>,
    /// sine (offset + amplitude·cos 2πft, default) or split_cycle (flappy's split-cycle cosine:
    /// the first half-stroke takes (0.5 + --split-cycle) of the period). `drive_waveform`.
    #[arg(long, value_name = "SHAPE")]
    waveform: Option<String>,
    /// Split-cycle parameter in (-0.5, 0.5) (flappy's `sc`). `split_cycle`.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    split_cycle: Option<f64>,
    /// Drive at this frequency (Hz) instead of the file's flap_frequency, keeping the springs
    /// in N·m/rad (k̂ rescaled): for frequency sweeps of a physical wing.
    #[arg(long, value_name = "HZ")]
    drive_frequency: Option<f64>,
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
    if let Some((actuator, waveform)) = resolve_drive(&args, &params)? {
        return run_actuated(&args, params, actuator, waveform, run);
    }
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

/// The actuator and its waveform, when the file or the flags name an external one.
fn resolve_drive(
    args: &Args,
    params: &WingParameters,
) -> Result<Option<(ActuatorParams, Waveform)>> {
    let d = &args.drive;
    let (mut actuator, keys) = match &args.case.protocol.params {
        Some(path) => {
            let origin = path.display().to_string();
            let file = ParamsFile::load(path)?;
            (file.actuator(&origin)?, file.actuator.waveform)
        }
        None => (ActuatorParams::default(), WaveformKeys::default()),
    };
    if let Some(name) = &d.actuator {
        let kind = ActuatorKind::from_name(name).with_context(|| {
            format!("--actuator `{name}` is not one of internal, torque, dc_motor, piezo")
        })?;
        actuator = actuator.as_kind(kind);
    }
    let wave_flags = d.drive_amplitude.is_some()
        || d.drive_offset.is_some()
        || d.drive_bias.is_some()
        || d.waveform.is_some()
        || d.split_cycle.is_some()
        || d.drive_frequency.is_some();
    if actuator.is_internal() {
        if wave_flags {
            bail!(
                "the drive flags need an external actuator (--actuator torque|dc_motor|piezo or the file's `actuator`)"
            );
        }
        return Ok(None);
    }
    let shape = match &d.waveform {
        Some(s) => WaveShape::from_name(s)
            .with_context(|| format!("--waveform `{s}` is not one of sine, split_cycle"))?,
        None => keys.shape.unwrap_or_default(),
    };
    let amplitude = match d.drive_amplitude.or(keys.amplitude) {
        Some(a) => a,
        None if actuator.kind == ActuatorKind::Torque => params.torque_amplitude_si(),
        None => bail!(
            "{} needs a drive amplitude (--drive-amplitude or the file's drive_amplitude, volts)",
            actuator.kind.name()
        ),
    };
    let bias = d.drive_bias.or(keys.bias).unwrap_or(0.0);
    let offset =
        d.drive_offset
            .or(keys.offset)
            .unwrap_or(if actuator.kind == ActuatorKind::Piezo {
                0.5 * bias
            } else {
                0.0
            });
    let waveform = Waveform {
        shape,
        amplitude,
        offset,
        bias,
        split: d.split_cycle.or(keys.split).unwrap_or(0.0),
        frequency: d.drive_frequency.unwrap_or(params.insect.flap_frequency),
    };
    waveform.validate().map_err(anyhow::Error::msg)?;
    let peak = waveform.offset.abs() + waveform.amplitude.abs();
    if peak > actuator.max_drive || waveform.bias.abs() > actuator.max_drive {
        bail!(
            "the waveform reaches {peak} {}, over max_drive = {} {}",
            actuator.kind.drive_unit(),
            actuator.max_drive,
            actuator.kind.drive_unit()
        );
    }
    Ok(Some((actuator, waveform)))
}

/// `simulate` with an actuator fed its waveform: the adaptive solver on the driven wing.
fn run_actuated(
    args: &Args,
    params: WingParameters,
    actuator: ActuatorParams,
    waveform: Waveform,
    run: RunOptions,
) -> Result<()> {
    if args.mcap.is_some() {
        bail!("--mcap records the internal drive only; with an actuator use --csv or --json");
    }
    if run.averaging != Averaging::Time {
        bail!("with an actuator the means are time averages (--averaging time)");
    }
    let params = flapwing::model::actuated::at_frequency(&params, waveform.frequency);
    let model = WingModel::new(params)?;
    let actuation = Actuation::new(actuator, &model)?;
    let wing = ActuatedWing {
        model: &model,
        actuation: &actuation,
        waveform: &waveform,
    };
    let traj = analysis::actuated::run(&wing, &run);
    let (summary, act) = analysis::actuated::analyse(&wing, &traj, &run);
    if let Some(path) = &args.csv {
        let rows = analysis::actuated::series(&wing, &traj);
        output::write_actuated_series_csv(path, &rows)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(dir) = &args.plot {
        let c = model.coefficients();
        let case = super::case_plots::Case {
            label: super::case_plots::coefficient_label(&c),
            model: &model,
            trajectory: &traj.wing,
        };
        super::case_plots::draw(dir, "", "", &[case])?;
    }
    if args.json {
        let mut v: serde_json::Value =
            serde_json::from_str(&output::summary_json(&model, &summary, &run)?)?;
        if let Some(obj) = v.as_object_mut() {
            obj.insert("actuator".into(), serde_json::to_value(act)?);
            obj.insert(
                "actuator_parameters".into(),
                serde_json::to_value(actuator)?,
            );
            obj.insert("waveform".into(), serde_json::to_value(waveform)?);
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", output::summary_table(&model, &summary));
        print!("{}", output::actuator_table(&actuator, &waveform, &act));
    }
    Ok(())
}
