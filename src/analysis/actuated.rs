//! `simulate` with an actuator: the protocol of §3.1 on the driven wing (its six states and the
//! actuator's) fed a built-in waveform, with the adaptive solver, and the run's figures with the
//! actuator's own (electrical power, current, the power balance). Pure, like the protocol.
//!
//! The wing's figures come from [`summary::analyse`] on the wing's states; those that depend on
//! the drive (the input power, the power loading, the power balance's input) are taken from the
//! actuator's torque instead of the internal sinusoid's.

use super::protocol::{self, RunOptions, Trajectory};
use super::summary::{self, PowerBalance, RunSummary, SeriesRow};
use super::wingbeat::StrokeCycle;
use crate::model::actuated::{ACTUATED_STATE_LEN, ActuatedWing};
use crate::model::{ActuatorSample, STATE_LEN, WingOutputs};
use serde::Serialize;

/// A driven run: the wing's trajectory and the actuator's state at each kept sample.
#[derive(Debug, Clone)]
pub struct ActuatedTrajectory {
    pub wing: Trajectory,
    /// The actuator's state (the DC motor's current when L > 0) at each of `wing.samples`.
    pub actuator_states: Vec<f64>,
}

/// The actuator's figures over the evaluation window, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ActuatorSummary {
    pub actuator: &'static str,
    /// Mean Σ u i, W.
    pub mean_electrical_power_w: f64,
    /// Mean torque · φ̇ into the wing at the stroke joint, W.
    pub mean_power_to_wing_w: f64,
    /// Mean losses in the actuator (R i², damping, friction, gearbox), W.
    pub mean_losses_w: f64,
    /// to_wing / electrical.
    pub efficiency: f64,
    pub peak_current_a: f64,
    pub rms_current_a: f64,
    pub peak_drive: f64,
    pub peak_torque_nm: f64,
    /// |∫electrical − ∫(losses + to_wing) − ΔE_stored| / ∫|electrical| over the window
    /// (trapezoids on the samples; the exact check is tests/actuator.rs's).
    pub power_balance_residual: f64,
}

/// Integrates the driven wing from rest with the protocol of §3.1, stepped exactly as the
/// internal drive's run ([`protocol::integrate`] on the regularised switch): a torque source fed
/// the internal sinusoid is the internal run to rounding.
pub fn run(wing: &ActuatedWing, opts: &RunOptions) -> ActuatedTrajectory {
    let y0 = crate::model::Actuation::rest_state(wing.model);
    let mut states = Vec::new();
    let traj = protocol::integrate(wing, wing.model, y0, opts, false, |y| {
        states.push(y[STATE_LEN])
    });
    ActuatedTrajectory {
        wing: traj,
        actuator_states: states,
    }
}

/// The driven observables of every kept sample (t̂, wing outputs, actuator sample).
pub fn samples(
    wing: &ActuatedWing,
    traj: &ActuatedTrajectory,
) -> Vec<(f64, WingOutputs, ActuatorSample)> {
    traj.wing
        .samples
        .iter()
        .zip(&traj.actuator_states)
        .map(|((t, y), x)| {
            let mut full = [0.0; ACTUATED_STATE_LEN];
            full[..STATE_LEN].copy_from_slice(y);
            full[STATE_LEN] = *x;
            let (o, a) = wing.outputs(*t, &full);
            (*t, o, a)
        })
        .collect()
}

/// The time series of the kept samples, with the actuator's torque and power in the outputs.
pub fn series(wing: &ActuatedWing, traj: &ActuatedTrajectory) -> Vec<(SeriesRow, ActuatorSample)> {
    let cycle = StrokeCycle::new(&traj.wing.stroke_minima);
    samples(wing, traj)
        .into_iter()
        .map(|(t, outputs, a)| {
            let (n, tau) = cycle.at(t);
            let row = SeriesRow {
                wingbeat: n,
                stroke_cycle: tau,
                outputs,
            };
            (row, a)
        })
        .collect()
}

/// The run's figures: the wing's (with the actuator's input power) and the actuator's.
pub fn analyse(
    wing: &ActuatedWing,
    traj: &ActuatedTrajectory,
    opts: &RunOptions,
) -> (RunSummary, ActuatorSummary) {
    let mut s = summary::analyse(wing.model, &traj.wing, opts);
    let (w0, w1) = traj.wing.window;
    let all = samples(wing, traj);
    let window: Vec<_> = all
        .iter()
        .filter(|(t, _, _)| *t >= w0 - 1e-12 && *t < w1 - 1e-9)
        .collect();
    let n = window.len().max(1) as f64;
    let mean = |f: &dyn Fn(&WingOutputs, &ActuatorSample) -> f64| {
        window.iter().map(|(_, o, a)| f(o, a)).sum::<f64>() / n
    };
    let p_in = mean(&|o, _| o.input_power);
    s.mean_input_power_w = p_in;
    s.power_loading_s_per_m = s.mean_lift_n / p_in;
    let pb_in = mean(&|o, _| o.input_power_mech);
    let abs_in = mean(&|o, _| o.input_power_mech.abs());
    let p = s.power;
    s.power = PowerBalance {
        input_w: pb_in,
        relative_residual: ((pb_in + p.aero_w + p.spring_w + p.gravity_w)
            - p.kinetic_energy_rate_w)
            .abs()
            / abs_in,
        ..p
    };
    let electrical = mean(&|_, a| a.power.electrical);
    let to_wing = mean(&|_, a| a.power.to_wing);
    let losses =
        mean(&|_, a| a.power.resistive + a.power.damping + a.power.friction + a.power.gear);
    let peak = |f: &dyn Fn(&ActuatorSample) -> f64| {
        window.iter().fold(0.0f64, |m, (_, _, a)| m.max(f(a).abs()))
    };
    let residual = balance_residual(wing, &window);
    let a = ActuatorSummary {
        actuator: wing.actuation.params().kind.name(),
        mean_electrical_power_w: electrical,
        mean_power_to_wing_w: to_wing,
        mean_losses_w: losses,
        efficiency: to_wing / electrical,
        peak_current_a: peak(&|a| a.current),
        rms_current_a: mean(&|_, a| a.current * a.current).sqrt(),
        peak_drive: peak(&|a| a.drive.u0),
        peak_torque_nm: peak(&|a| a.torque),
        power_balance_residual: residual,
    };
    (s, a)
}

/// The actuator's energy balance over the window by trapezoids on the samples.
fn balance_residual(wing: &ActuatedWing, w: &[&(f64, WingOutputs, ActuatorSample)]) -> f64 {
    if w.len() < 2 {
        return f64::NAN;
    }
    let secs = |t: f64| wing.model.seconds(t);
    let (mut net, mut abs) = (0.0, 0.0);
    for pair in w.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let dt = secs(b.0) - secs(a.0);
        let out = |s: &ActuatorSample| {
            s.power.resistive + s.power.damping + s.power.friction + s.power.gear + s.power.to_wing
        };
        net += 0.5 * dt * ((a.2.power.electrical - out(&a.2)) + (b.2.power.electrical - out(&b.2)));
        abs += 0.5 * dt * (a.2.power.electrical.abs() + b.2.power.electrical.abs());
    }
    let stored = w[w.len() - 1].2.stored_energy - w[0].2.stored_energy;
    (net - stored).abs() / abs
}
