//! The figures of one run (thesis §2.7-2.9, §3.1, §4.4): lift-to-weight ratio, power loading,
//! angle extremes and amplitudes, the Fourier fit with response frequencies and phase offsets,
//! the pattern, the power balance; and the time series itself.

use super::fourier::{self, FourierSeries};
use super::pattern::{self, Pattern};
use super::protocol::{Averaging, Outcome, RunOptions, Trajectory};
use super::wingbeat::StrokeCycle;
use crate::model::{Coefficients, STATE_LEN, State, WingModel, WingOutputs};
use serde::Serialize;

/// Relative recurrence below which the motion counts as periodic (see `pattern::period`).
pub const PERIODIC_TOL: f64 = 1e-3;

/// A Fourier series in degrees, as the thesis tabulates it (Tables 4.4-4.5, B.1-B.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FourierDeg {
    /// Response frequency ω_q, rad per unit non-dimensional time (2π = drive frequency).
    pub frequency: f64,
    pub a0_deg: f64,
    pub amplitude_deg: [f64; 3],
    pub phase_deg: [f64; 3],
}

impl From<&FourierSeries> for FourierDeg {
    fn from(s: &FourierSeries) -> Self {
        Self {
            frequency: s.frequency,
            a0_deg: s.a0.to_degrees(),
            amplitude_deg: s.amplitude.map(f64::to_degrees),
            phase_deg: s.phase.map(f64::to_degrees),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FourierSet {
    pub phi: FourierDeg,
    pub theta: FourierDeg,
    pub psi: FourierDeg,
}

/// Cycle-averaged powers over the window, W (one wing), and their balance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerBalance {
    pub input_w: f64,
    pub aero_w: f64,
    pub spring_w: f64,
    pub gravity_w: f64,
    /// (KE(end) − KE(start)) / window length: what the four must sum to.
    pub kinetic_energy_rate_w: f64,
    /// |Σ − ΔKE/Δt| / mean |input power|.
    pub relative_residual: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolverWork {
    pub steps: u64,
    pub rejected: u64,
    pub evaluations: u64,
}

/// Everything `flapwing simulate --json` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub coefficients: Coefficients,
    pub outcome: Outcome,
    /// L = 2 F̄_Z / (m g) (2.86).
    pub lift_to_weight: f64,
    /// Mean power loading F̄_Z / P̄_input (2.93, docs/model.md §8), s/m.
    pub power_loading_s_per_m: f64,
    pub mean_lift_n: f64,
    /// Mean of the thesis's input power (2.92), W.
    pub mean_input_power_w: f64,
    pub phi_max_deg: f64,
    pub phi_min_deg: f64,
    pub theta_max_deg: f64,
    pub theta_min_deg: f64,
    pub psi_max_deg: f64,
    pub psi_min_deg: f64,
    /// (max − min) / 2 of φ, ψ, θ over the window, degrees.
    pub stroke_amplitude_deg: f64,
    pub rotation_amplitude_deg: f64,
    pub deviation_amplitude_deg: f64,
    /// max(|φ|, |θ|, |ψ|) ≤ π/2 over the window (Table 4.1).
    pub within_physical_range: bool,
    pub fourier: FourierSet,
    /// β_θ = α_θ1 − α_φ1, β_ψ = α_ψ1 − α_φ1 (3.33-3.34), wrapped to (−180°, 180°].
    pub beta_theta_deg: f64,
    pub beta_psi_deg: f64,
    pub pattern: Pattern,
    /// Period of the motion in drive periods (None: not periodic within 4).
    pub period_beats: Option<usize>,
    /// Largest relative change of the state from one drive period to the next in the window.
    pub recurrence: f64,
    /// Mean stroke-cycle length t̂_c (3.1) over the window, in drive periods.
    pub stroke_cycle_length: Option<f64>,
    pub power: PowerBalance,
    pub averaging: Averaging,
    pub window_beats: u32,
    pub solver: SolverWork,
}

fn wrap_deg(a: f64) -> f64 {
    let w = (a + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

/// Analyses a trajectory. For a run that did not complete, the window is what was reached.
pub fn analyse(model: &WingModel, traj: &Trajectory, opts: &RunOptions) -> RunSummary {
    let (w0, w1) = traj.window;
    let window: Vec<&(f64, State)> = traj
        .samples
        .iter()
        .filter(|(t, _)| *t >= w0 - 1e-12 && *t < w1 - 1e-9)
        .collect();
    let t: Vec<f64> = window.iter().map(|(t, _)| *t).collect();
    let outs: Vec<WingOutputs> = window.iter().map(|(t, y)| model.outputs(*t, y)).collect();

    let mean = |v: &mut dyn Iterator<Item = f64>| {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
        if n == 0 { f64::NAN } else { s / n as f64 }
    };
    let (lift, p_in) = match opts.averaging {
        Averaging::Time => (
            mean(&mut outs.iter().map(|o| o.lift)),
            mean(&mut outs.iter().map(|o| o.input_power)),
        ),
        Averaging::SolverPoints => {
            let pts: Vec<WingOutputs> = traj
                .solver_points
                .iter()
                .map(|(t, y)| model.outputs(*t, y))
                .collect();
            (
                mean(&mut pts.iter().map(|o| o.lift)),
                mean(&mut pts.iter().map(|o| o.input_power)),
            )
        }
    };
    let half_weight = 0.5 * model.params().insect.insect_mass * model.params().insect.gravity;

    let col = |k: usize| -> Vec<f64> { window.iter().map(|(_, y)| y[k]).collect() };
    let (phi, theta, psi) = (col(0), col(1), col(2));
    let max = |v: &[f64]| v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);

    // Scales for the recurrence test: each angle's amplitude (at least 1°), each rate's peak.
    let mut scale: State = [0.0; STATE_LEN];
    for (k, s) in scale.iter_mut().enumerate() {
        let c = col(k);
        *s = if k < 3 {
            (0.5 * (max(&c) - min(&c))).max(1f64.to_radians())
        } else {
            c.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-3)
        };
    }
    let beats = opts.eval_beats as usize;
    let recurrence = pattern::recurrence(&traj.period_states, 1, beats, &scale);
    let period = if traj.outcome.completed() {
        pattern::period(&traj.period_states, beats, &scale, PERIODIC_TOL, 4)
    } else {
        None
    };
    // A motion repeating every drive period, sampled over whole periods, is fitted by the
    // discrete transform; anything else by least squares at its estimated frequency.
    let per_beat = opts.samples_per_beat.max(1) as usize;
    let whole = w0.fract() == 0.0 && !t.is_empty() && t.len().is_multiple_of(per_beat);
    let grid = (period == Some(1) && whole).then(|| fourier::PeriodicGrid::new(per_beat));
    let fit = |q: &[f64]| match &grid {
        Some(g) => g.fit(q, g.response_multiple(q)),
        None => fourier::fit(&t, q, fourier::response_frequency(&t, q)),
    };
    let (f_phi, f_theta, f_psi) = (fit(&phi), fit(&theta), fit(&psi));
    let pat = pattern::classify(period, f_phi.frequency, f_theta.frequency);

    // Power balance over the window.
    let ke = |i: usize| outs.get(i).map(|o| o.kinetic_energy).unwrap_or(f64::NAN);
    let span_s = model.seconds(w1 - w0);
    let end_ke = traj
        .period_states
        .get(opts.beats as usize)
        .map(|y| model.outputs(w1, y).kinetic_energy)
        .unwrap_or(f64::NAN);
    let pb_in = mean(&mut outs.iter().map(|o| o.input_power_mech));
    let pb_aero = mean(&mut outs.iter().map(|o| o.aero_power));
    let pb_spring = mean(&mut outs.iter().map(|o| o.spring_power));
    let pb_grav = mean(&mut outs.iter().map(|o| o.gravity_power));
    let ke_rate = (end_ke - ke(0)) / span_s;
    let abs_in = mean(&mut outs.iter().map(|o| o.input_power_mech.abs()));
    let power = PowerBalance {
        input_w: pb_in,
        aero_w: pb_aero,
        spring_w: pb_spring,
        gravity_w: pb_grav,
        kinetic_energy_rate_w: ke_rate,
        relative_residual: ((pb_in + pb_aero + pb_spring + pb_grav) - ke_rate).abs() / abs_in,
    };

    let cycle = StrokeCycle::new(&traj.stroke_minima);
    let cycles = cycle.cycles_within(w0, w1);
    let stroke_cycle_length = if cycles.is_empty() {
        None
    } else {
        Some(cycles.iter().map(|(a, b)| b - a).sum::<f64>() / cycles.len() as f64)
    };
    let all = phi
        .iter()
        .chain(&theta)
        .chain(&psi)
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let fs = FourierSet {
        phi: (&f_phi).into(),
        theta: (&f_theta).into(),
        psi: (&f_psi).into(),
    };
    RunSummary {
        coefficients: model.coefficients(),
        outcome: traj.outcome.clone(),
        lift_to_weight: lift / half_weight,
        power_loading_s_per_m: lift / p_in,
        mean_lift_n: lift,
        mean_input_power_w: p_in,
        phi_max_deg: max(&phi).to_degrees(),
        phi_min_deg: min(&phi).to_degrees(),
        theta_max_deg: max(&theta).to_degrees(),
        theta_min_deg: min(&theta).to_degrees(),
        psi_max_deg: max(&psi).to_degrees(),
        psi_min_deg: min(&psi).to_degrees(),
        stroke_amplitude_deg: 0.5 * (max(&phi) - min(&phi)).to_degrees(),
        rotation_amplitude_deg: 0.5 * (max(&psi) - min(&psi)).to_degrees(),
        deviation_amplitude_deg: 0.5 * (max(&theta) - min(&theta)).to_degrees(),
        within_physical_range: all <= opts.angle_limit,
        beta_theta_deg: wrap_deg(fs.theta.phase_deg[0] - fs.phi.phase_deg[0]),
        beta_psi_deg: wrap_deg(fs.psi.phase_deg[0] - fs.phi.phase_deg[0]),
        fourier: fs,
        pattern: pat,
        period_beats: period,
        recurrence,
        stroke_cycle_length,
        power,
        averaging: opts.averaging,
        window_beats: opts.eval_beats,
        solver: SolverWork {
            steps: traj.stats.accepted,
            rejected: traj.stats.rejected,
            evaluations: traj.stats.evaluations,
        },
    }
}

/// A summary of nothing (NaN figures): the shape of a summary, e.g. for table headers.
pub fn empty_summary() -> RunSummary {
    let nan = f64::NAN;
    let f = FourierDeg {
        frequency: nan,
        a0_deg: nan,
        amplitude_deg: [nan; 3],
        phase_deg: [nan; 3],
    };
    RunSummary {
        coefficients: Coefficients {
            k_phi: nan,
            k_theta: nan,
            k_psi: nan,
            m_max: nan,
        },
        outcome: Outcome::Completed,
        lift_to_weight: nan,
        power_loading_s_per_m: nan,
        mean_lift_n: nan,
        mean_input_power_w: nan,
        phi_max_deg: nan,
        phi_min_deg: nan,
        theta_max_deg: nan,
        theta_min_deg: nan,
        psi_max_deg: nan,
        psi_min_deg: nan,
        stroke_amplitude_deg: nan,
        rotation_amplitude_deg: nan,
        deviation_amplitude_deg: nan,
        within_physical_range: false,
        fourier: FourierSet {
            phi: f,
            theta: f,
            psi: f,
        },
        beta_theta_deg: nan,
        beta_psi_deg: nan,
        pattern: Pattern::Erratic,
        period_beats: None,
        recurrence: nan,
        stroke_cycle_length: None,
        power: PowerBalance {
            input_w: nan,
            aero_w: nan,
            spring_w: nan,
            gravity_w: nan,
            kinetic_energy_rate_w: nan,
            relative_residual: nan,
        },
        averaging: Averaging::Time,
        window_beats: 0,
        solver: SolverWork {
            steps: 0,
            rejected: 0,
            evaluations: 0,
        },
    }
}

/// One row of the time series, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesRow {
    pub wingbeat: usize,
    pub stroke_cycle: f64,
    pub outputs: WingOutputs,
}

/// The time series of the kept samples.
pub fn series(model: &WingModel, traj: &Trajectory) -> Vec<SeriesRow> {
    let cycle = StrokeCycle::new(&traj.stroke_minima);
    traj.samples
        .iter()
        .map(|(t, y)| {
            let (n, tau) = cycle.at(*t);
            SeriesRow {
                wingbeat: n,
                stroke_cycle: tau,
                outputs: model.outputs(*t, y),
            }
        })
        .collect()
}

/// The time series of the last complete stroke cycle (between the last two stroke minima,
/// thesis Fig. 3.4-3.5: "the 40th stroke cycle"); empty if fewer than two minima were kept.
pub fn last_stroke_cycle(model: &WingModel, traj: &Trajectory) -> Vec<SeriesRow> {
    let n = traj.stroke_minima.len();
    if n < 2 {
        return Vec::new();
    }
    series(model, traj)
        .into_iter()
        .filter(|r| r.wingbeat == n - 1)
        .collect()
}
