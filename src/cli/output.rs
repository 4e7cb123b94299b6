//! Rendering of results: the readable table, the JSON document and the time-series CSV.

use anyhow::Result;
use flapwing::analysis::{RunOptions, RunSummary, SeriesRow};
use flapwing::model::WingModel;
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// The model readings and derived constants a result depends on.
pub fn model_json(model: &WingModel) -> serde_json::Value {
    let p = model.params();
    let chord = model.aero().chord();
    let i = p.inertia();
    let [k_phi, k_theta, k_psi] = p.stiffness_si();
    json!({
        "chord_model": p.options.chord.name(),
        "inertia_model": p.options.inertia.name(),
        "lift_direction": p.options.lift_direction,
        "switch_width": p.options.switch_width,
        "include_gravity": p.options.gravity,
        "include_aerodynamics": p.options.aerodynamics,
        "chord_beta_p": chord.p,
        "chord_beta_q": chord.q,
        "chord_r1_hat": chord.radius_of_moment(1),
        "chord_r2_hat": chord.radius_of_moment(2),
        "inertia_kg_m2": { "xx": i.ixx, "yy": i.iyy, "zz": i.izz, "yz": i.iyz },
        "stiffness_si_n_m_per_rad": { "k_phi": k_phi, "k_theta": k_theta, "k_psi": k_psi },
        "torque_amplitude_n_m": p.torque_amplitude_si(),
        "flap_frequency_hz": p.insect.flap_frequency,
        "insect_mass_kg": p.insect.insect_mass,
    })
}

pub fn summary_json(model: &WingModel, s: &RunSummary, run: &RunOptions) -> Result<String> {
    let mut v = serde_json::to_value(s)?;
    if let Some(obj) = v.as_object_mut() {
        obj.insert("model".into(), model_json(model));
        obj.insert("run".into(), serde_json::to_value(run)?);
    }
    Ok(serde_json::to_string_pretty(&v)?)
}

pub fn summary_table(model: &WingModel, s: &RunSummary) -> String {
    let c = &s.coefficients;
    let p = model.params();
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("  {k:<28} {v}\n"));
    line(
        "coefficients",
        format!(
            "k_phi {}  k_theta {}  k_psi {}  m_max {}",
            c.k_phi, c.k_theta, c.k_psi, c.m_max
        ),
    );
    line(
        "model",
        format!(
            "chord {}, inertia {}, averaging {}",
            p.options.chord.name(),
            p.options.inertia.name(),
            s.averaging.name()
        ),
    );
    line("outcome", s.outcome.name().to_string());
    line("lift-to-weight L", format!("{:.4}", s.lift_to_weight));
    line(
        "power loading",
        format!("{:.4} s/m", s.power_loading_s_per_m),
    );
    line("mean lift (one wing)", format!("{:.4e} N", s.mean_lift_n));
    line(
        "mean input power",
        format!("{:.4e} W", s.mean_input_power_w),
    );
    line(
        "stroke phi",
        format!(
            "{:+.2} .. {:+.2} deg (amplitude {:.2})",
            s.phi_min_deg, s.phi_max_deg, s.stroke_amplitude_deg
        ),
    );
    line(
        "deviation theta",
        format!(
            "{:+.2} .. {:+.2} deg (amplitude {:.2})",
            s.theta_min_deg, s.theta_max_deg, s.deviation_amplitude_deg
        ),
    );
    line(
        "rotation psi",
        format!(
            "{:+.2} .. {:+.2} deg (amplitude {:.2})",
            s.psi_min_deg, s.psi_max_deg, s.rotation_amplitude_deg
        ),
    );
    line(
        "pattern",
        format!(
            "{} (period {}, recurrence {:.1e})",
            s.pattern.name(),
            s.period_beats
                .map(|p| format!("{p} beat(s)"))
                .unwrap_or_else(|| "none".into()),
            s.recurrence
        ),
    );
    for (name, f) in [
        ("phi", &s.fourier.phi),
        ("theta", &s.fourier.theta),
        ("psi", &s.fourier.psi),
    ] {
        line(
            &format!("fourier {name}"),
            format!(
                "w {:.4}  a0 {:+.3}  1: {:.3} @ {:+.2}  2: {:.3} @ {:+.2}  3: {:.3} @ {:+.2} deg",
                f.frequency,
                f.a0_deg,
                f.amplitude_deg[0],
                f.phase_deg[0],
                f.amplitude_deg[1],
                f.phase_deg[1],
                f.amplitude_deg[2],
                f.phase_deg[2]
            ),
        );
    }
    line(
        "phase offsets",
        format!(
            "beta_theta {:+.2} deg  beta_psi {:+.2} deg",
            s.beta_theta_deg, s.beta_psi_deg
        ),
    );
    line(
        "power balance",
        format!(
            "in {:.3e} aero {:.3e} spring {:.3e} grav {:.3e} W (residual {:.1e})",
            s.power.input_w,
            s.power.aero_w,
            s.power.spring_w,
            s.power.gravity_w,
            s.power.relative_residual
        ),
    );
    line(
        "solver",
        format!(
            "{} steps, {} rejected, {} evaluations, {} wingbeats repeated",
            s.solver.steps, s.solver.rejected, s.solver.evaluations, s.solver.repeated_beats
        ),
    );
    out
}

/// Columns of the time-series CSV, SI units.
pub const SERIES_COLUMNS: &[&str] = &[
    "time_s",
    "wingbeat",
    "stroke_cycle",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "phi_rate_rad_s",
    "theta_rate_rad_s",
    "psi_rate_rad_s",
    "omega_x_rad_s",
    "omega_y_rad_s",
    "omega_z_rad_s",
    "angle_of_attack_rad",
    "force_x_n",
    "force_y_n",
    "force_z_n",
    "force_tran_z_n",
    "force_rot_z_n",
    "moment_x_n_m",
    "moment_y_n_m",
    "moment_z_n_m",
    "force_coefficient",
    "input_torque_n_m",
    "input_power_w",
    "aero_power_w",
    "spring_power_w",
    "gravity_power_w",
];

pub fn write_series_csv(path: &Path, rows: &[SeriesRow]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "{}", SERIES_COLUMNS.join(","))?;
    for r in rows {
        write_row(&mut w, r, &[])?;
    }
    w.flush()
}

/// The actuator's columns after [`SERIES_COLUMNS`] in `simulate --csv` with an actuator.
pub const ACTUATOR_COLUMNS: &[&str] = &[
    "drive_u0",
    "drive_u1_v",
    "current_a",
    "electrical_power_w",
    "actuator_losses_w",
    "actuator_stored_energy_j",
];

/// The time series of a driven run: the wing's columns (the drive's torque and power those of
/// the actuator), then [`ACTUATOR_COLUMNS`].
pub fn write_actuated_series_csv(
    path: &Path,
    rows: &[(SeriesRow, flapwing::model::ActuatorSample)],
) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        w,
        "{},{}",
        SERIES_COLUMNS.join(","),
        ACTUATOR_COLUMNS.join(",")
    )?;
    for (r, a) in rows {
        let p = &a.power;
        let losses = p.resistive + p.damping + p.friction + p.gear;
        let extra = [
            a.drive.u0,
            a.drive.u1,
            a.current,
            p.electrical,
            losses,
            a.stored_energy,
        ];
        write_row(&mut w, r, &extra)?;
    }
    w.flush()
}

fn write_row(w: &mut impl Write, r: &SeriesRow, extra: &[f64]) -> std::io::Result<()> {
    let o = &r.outputs;
    let m = o.aero.moment();
    let vals = [
        o.angles.phi,
        o.angles.theta,
        o.angles.psi,
        o.rates.phi,
        o.rates.theta,
        o.rates.psi,
        o.omega.x,
        o.omega.y,
        o.omega.z,
        o.aero.alpha,
        o.force_body.x,
        o.force_body.y,
        o.force_body.z,
        o.force_tran_body.z,
        o.force_rot_body.z,
        m.x,
        m.y,
        m.z,
        o.force_coefficient,
        o.input_torque,
        o.input_power,
        o.aero_power,
        o.spring_power,
        o.gravity_power,
    ];
    write!(w, "{:e},{},{}", o.time, r.wingbeat, r.stroke_cycle)?;
    for v in vals.iter().chain(extra) {
        write!(w, ",{v:e}")?;
    }
    writeln!(w)
}

/// The actuator's lines after [`summary_table`] for a driven run.
pub fn actuator_table(
    a: &flapwing::model::ActuatorParams,
    w: &flapwing::model::Waveform,
    s: &flapwing::analysis::actuated::ActuatorSummary,
) -> String {
    let unit = a.kind.drive_unit();
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("  {k:<28} {v}\n"));
    line(
        "actuator",
        format!(
            "{} fed {} {:.4} {unit} + {:.4} {unit} at {} Hz{}",
            s.actuator,
            w.shape.name(),
            w.amplitude,
            w.offset,
            w.frequency,
            if w.split != 0.0 {
                format!(", split {}", w.split)
            } else {
                String::new()
            }
        ),
    );
    if a.kind == flapwing::model::ActuatorKind::Piezo {
        line("bias rail", format!("{} V", w.bias));
    }
    line(
        "electrical power",
        format!(
            "{:.4e} W (to the wing {:.4e} W, losses {:.4e} W, efficiency {:.3})",
            s.mean_electrical_power_w, s.mean_power_to_wing_w, s.mean_losses_w, s.efficiency
        ),
    );
    line(
        "current",
        format!(
            "peak {:.4e} A, rms {:.4e} A",
            s.peak_current_a, s.rms_current_a
        ),
    );
    line(
        "peak torque",
        format!(
            "{:.4e} N m (peak drive {:.4} {unit})",
            s.peak_torque_nm, s.peak_drive
        ),
    );
    line(
        "actuator energy balance",
        format!("{:.1e} (relative, trapezoids)", s.power_balance_residual),
    );
    out
}
