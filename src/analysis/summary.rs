//! The figures of one run (thesis §2.7-2.9, §3.1, §4.4): lift-to-weight ratio, power loading,
//! angle extremes and amplitudes, the Fourier fit with response frequencies and phase offsets,
//! the pattern, the power balance; and the time series itself.

use super::fourier::{self, FourierSeries};
use super::pattern::{self, Pattern};
use super::protocol::{Averaging, Outcome, RunOptions, Trajectory};
use super::wingbeat::StrokeCycle;
use crate::model::{Coefficients, PowerFigures, STATE_LEN, State, WingModel, WingOutputs};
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
    /// Wingbeats taken as repeats of a settled periodic motion, not integrated. Written out
    /// only when some were, so a run that integrates them all reports as it did.
    #[serde(skip_serializing_if = "none_repeated")]
    pub repeated_beats: u32,
}

fn none_repeated(n: &u32) -> bool {
    *n == 0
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

/// Running sums of the window's figures, in sample order (as the means always were).
#[derive(Default)]
struct Sums {
    n: usize,
    lift: f64,
    input: f64,
    input_mech: f64,
    abs_input_mech: f64,
    aero: f64,
    spring: f64,
    gravity: f64,
}

impl Sums {
    fn add(&mut self, o: &PowerFigures) {
        self.n += 1;
        self.lift += o.lift;
        self.input += o.input_power;
        self.input_mech += o.input_power_mech;
        self.abs_input_mech += o.input_power_mech.abs();
        self.aero += o.aero_power;
        self.spring += o.spring_power;
        self.gravity += o.gravity_power;
    }

    fn mean(&self, sum: f64) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            sum / self.n as f64
        }
    }
}

fn wrap_deg(a: f64) -> f64 {
    let w = (a + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

/// Analyses a trajectory. For a run that did not complete, the window is what was reached.
pub fn analyse(model: &WingModel, traj: &Trajectory, opts: &RunOptions) -> RunSummary {
    let (w0, w1) = traj.window;
    let window: &[(f64, State)] = {
        let a = traj.samples.partition_point(|(t, _)| *t < w0 - 1e-12);
        let b = a + traj.samples[a..].partition_point(|(t, _)| *t < w1 - 1e-9);
        &traj.samples[a..b]
    };
    let t: Vec<f64> = window.iter().map(|(t, _)| *t).collect();

    // One pass: the means (as sums), the angle columns, their ranges and the rates' peaks.
    let mut sums = Sums::default();
    let mut lo: State = [f64::INFINITY; STATE_LEN];
    let mut hi: State = [f64::NEG_INFINITY; STATE_LEN];
    let mut peak: State = [0.0; STATE_LEN];
    let (mut phi, mut theta, mut psi) = (
        Vec::with_capacity(window.len()),
        Vec::with_capacity(window.len()),
        Vec::with_capacity(window.len()),
    );
    let mut ke_start = f64::NAN;
    for (i, (ti, y)) in window.iter().enumerate() {
        let o = model.power_figures(*ti, y);
        if i == 0 {
            ke_start = o.kinetic_energy;
        }
        sums.add(&o);
        for k in 0..STATE_LEN {
            lo[k] = lo[k].min(y[k]);
            hi[k] = hi[k].max(y[k]);
            peak[k] = peak[k].max(y[k].abs());
        }
        phi.push(y[0]);
        theta.push(y[1]);
        psi.push(y[2]);
    }
    let (lift, p_in) = match opts.averaging {
        Averaging::Time => (sums.mean(sums.lift), sums.mean(sums.input)),
        Averaging::SolverPoints => {
            let (mut l, mut p) = (0.0, 0.0);
            for (t, y) in &traj.solver_points {
                let (li, pi) = model.lift_and_input_power(*t, y);
                l += li;
                p += pi;
            }
            let n = traj.solver_points.len();
            if n == 0 {
                (f64::NAN, f64::NAN)
            } else {
                (l / n as f64, p / n as f64)
            }
        }
    };
    let half_weight = 0.5 * model.params().insect.insect_mass * model.params().insect.gravity;

    let max = |k: usize| hi[k];
    let min = |k: usize| lo[k];

    // Scales for the recurrence test: each angle's amplitude (at least 1°), each rate's peak.
    let mut scale: State = [0.0; STATE_LEN];
    for (k, s) in scale.iter_mut().enumerate() {
        *s = if k < 3 {
            (0.5 * (max(k) - min(k))).max(1f64.to_radians())
        } else {
            peak[k].max(1e-3)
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
    let (f_phi, f_theta, f_psi) = match &grid {
        Some(g) => (
            g.fit_response(&phi),
            g.fit_response(&theta),
            g.fit_response(&psi),
        ),
        None => {
            // One scan of the spectrum for the three angles (the same numbers as three).
            let [w_phi, w_theta, w_psi] =
                fourier::response_frequencies(&t, [&phi[..], &theta[..], &psi[..]]);
            (
                fourier::fit(&t, &phi, w_phi),
                fourier::fit(&t, &theta, w_theta),
                fourier::fit(&t, &psi, w_psi),
            )
        }
    };
    let pat = pattern::classify(period, f_phi.frequency, f_theta.frequency);

    // Power balance over the window.
    let span_s = model.seconds(w1 - w0);
    let end_ke = traj
        .period_states
        .get(opts.beats as usize)
        .map(|y| model.power_figures(w1, y).kinetic_energy)
        .unwrap_or(f64::NAN);
    let pb_in = sums.mean(sums.input_mech);
    let pb_aero = sums.mean(sums.aero);
    let pb_spring = sums.mean(sums.spring);
    let pb_grav = sums.mean(sums.gravity);
    let ke_rate = (end_ke - ke_start) / span_s;
    let abs_in = sums.mean(sums.abs_input_mech);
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
    let all = peak[0].max(peak[1]).max(peak[2]);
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
        phi_max_deg: max(0).to_degrees(),
        phi_min_deg: min(0).to_degrees(),
        theta_max_deg: max(1).to_degrees(),
        theta_min_deg: min(1).to_degrees(),
        psi_max_deg: max(2).to_degrees(),
        psi_min_deg: min(2).to_degrees(),
        stroke_amplitude_deg: 0.5 * (max(0) - min(0)).to_degrees(),
        rotation_amplitude_deg: 0.5 * (max(2) - min(2)).to_degrees(),
        deviation_amplitude_deg: 0.5 * (max(1) - min(1)).to_degrees(),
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
            repeated_beats: traj.repeated_beats,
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
            repeated_beats: 0,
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
