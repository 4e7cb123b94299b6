//! The simulation protocol of thesis §3.1: start from rest, drive for a number of wingbeats with
//! the adaptive solver, keep what the analysis needs. Pure: a model and options in, a
//! [`Trajectory`] out.

use super::steady::Settling;
use crate::model::lift_switch::Regularised;
use crate::model::{STATE_LEN, State, WingModel};
use crate::solver::{Dopri5, Dopri5Options, SolverError, SolverStats, SwitchedSystem};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// How means over the evaluation window are taken (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Averaging {
    /// Time average (uniform samples over whole drive periods).
    #[default]
    Time,
    /// Arithmetic mean over the solver's output points, as MATLAB's `mean` over `ode45` output
    /// with its default `Refine = 4` (each step's end plus three interior points).
    SolverPoints,
}

impl Averaging {
    pub fn name(self) -> &'static str {
        match self {
            Self::Time => "time",
            Self::SolverPoints => "solver-points",
        }
    }
}

/// Options of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunOptions {
    /// Wingbeats (drive periods) simulated from rest (thesis: 40).
    pub beats: u32,
    /// Last wingbeats evaluated (thesis: 10).
    pub eval_beats: u32,
    pub rtol: f64,
    pub atol: f64,
    /// The transient's relative tolerance (the wingbeats before the last `settle_beats` ahead
    /// of the window), its atol scaled alike; None: `transient_factor` × `rtol`. A looser
    /// transient only changes the state the settling wingbeats start from, whose memory a
    /// regular case loses within a few wingbeats (docs/model.md §13).
    pub transient_rtol: Option<f64>,
    /// The transient's tolerance as a multiple of `rtol` where `transient_rtol` is None (1: the
    /// thesis's protocol, one tolerance throughout). Missing from an older recording's options:
    /// 1, as it ran.
    #[serde(default = "one")]
    pub transient_factor: f64,
    /// Wingbeats just before the window taken at `rtol` after the transient (0: the transient's
    /// tolerance up to the window). Missing from an older recording's options: 0, as it ran.
    #[serde(default)]
    pub settle_beats: u32,
    /// Step budget for the whole run: a case that needs more is reported as stalled.
    pub max_steps: u64,
    /// Uniform samples per drive period kept for the analysis.
    pub samples_per_beat: u32,
    pub averaging: Averaging,
    /// |φ|, |θ|, |ψ| beyond this is flagged as outside the physical range (Table 4.1: π/2).
    pub angle_limit: f64,
    /// |φ| or |ψ| beyond this ends the run as diverged; θ always ends it at ±π/2, where the
    /// Euler angles are singular (gimbal lock, `kinematics::rates_from_omega`).
    pub divergence_limit: f64,
    /// Keep uniform samples of the whole run (for a time series), not only the window.
    pub keep_transient: bool,
    /// Locate the lift switch (ω_z = 0) and restart on its far side, instead of stepping
    /// through the regularised switch (docs/model.md §7): off by default, since it moves the
    /// answers of the violent cases by up to 5e-4 (measured over the default sweep). Written
    /// out only when on, so the options' JSON (in recordings) is what it was.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub locate_switch: bool,
    /// Integrate every wingbeat even where the motion has settled onto a periodic orbit
    /// ([`super::steady`]): by default the wingbeats that would only repeat the one before are
    /// taken as its copies (docs/model.md §19). Written out only when on.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub all_beats: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            beats: 40,
            eval_beats: 10,
            rtol: 1e-6,
            atol: 1e-9,
            transient_rtol: None,
            transient_factor: TRANSIENT_FACTOR,
            settle_beats: SETTLE_BEATS,
            max_steps: 400_000,
            samples_per_beat: 512,
            averaging: Averaging::Time,
            angle_limit: FRAC_PI_2,
            divergence_limit: f64::INFINITY,
            keep_transient: false,
            locate_switch: false,
            all_beats: false,
        }
    }
}

/// The default transient tolerance, in multiples of `rtol`, and the wingbeats at `rtol` that
/// follow it before the window: over the default sweep the periodic cases' L and PL move by a
/// median of 5e-12 (docs/model.md §13).
pub const TRANSIENT_FACTOR: f64 = 10.0;
pub const SETTLE_BEATS: u32 = 10;

fn one() -> f64 {
    1.0
}

impl RunOptions {
    /// The transient's relative tolerance: `transient_rtol`, else `transient_factor` × `rtol`.
    pub fn transient_tolerance(&self) -> f64 {
        self.transient_rtol
            .unwrap_or(self.rtol * self.transient_factor)
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Outcome {
    /// Reached the last wingbeat.
    Completed,
    /// An angle diverged (beyond the divergence limit, or θ at the ±π/2 singularity) at `t` (s).
    Diverged {
        t: f64,
        angle: &'static str,
        value: f64,
    },
    /// The solver gave up (step budget or step-size collapse, typically on the sliding surface
    /// ω_z = 0 of the erratic cases) at time `t` (s).
    Stalled { t: f64, reason: String },
}

impl Outcome {
    pub fn completed(&self) -> bool {
        matches!(self, Outcome::Completed)
    }
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Diverged { .. } => "diverged",
            Outcome::Stalled { .. } => "stalled",
        }
    }
}

/// What a run leaves for the analysis: non-dimensional time t̂ and states.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Uniform samples t̂ = k / samples_per_beat (from 0, or from the window start).
    pub samples: Vec<(f64, State)>,
    /// Solver output points inside the window (Refine = 4), kept only for
    /// [`Averaging::SolverPoints`] (empty otherwise).
    pub solver_points: Vec<(f64, State)>,
    /// Times t̂ of the stroke-angle minima (φ̇ crossing from − to +), located on the dense output.
    pub stroke_minima: Vec<f64>,
    /// States at integer t̂ (drive period boundaries), index = beat.
    pub period_states: Vec<State>,
    pub window: (f64, f64),
    pub outcome: Outcome,
    pub stats: SolverStats,
    /// Wingbeats not integrated but taken as repeats of a settled periodic motion
    /// ([`super::steady`]): its samples, minima and period states are those of the beat before.
    pub repeated_beats: u32,
}

const REFINE: usize = 4;

/// Runs the protocol.
pub fn run(model: &WingModel, opts: &RunOptions) -> Trajectory {
    let y0 = model.rest_state();
    // The internal drive, cos 2πt̂, has period 1 in t̂: a settled motion's wingbeats repeat.
    if opts.locate_switch {
        integrate(model, model, y0, opts, true, |_| {})
    } else {
        integrate(&Regularised(model), model, y0, opts, true, |_| {})
    }
}

/// The protocol's stepping loop on a switched form of the wing whose first six states are the
/// wing's (eq. 3.2; any further ones, as an actuator's, follow): the same steps, tolerance
/// schedule, samples and minima whatever drives it. `keep` sees the full state of each uniform
/// sample, after the wing's six are kept in the trajectory. `periodic`: the system is periodic
/// in t̂ with period 1, so that wingbeats which only repeat a settled motion may be skipped
/// (with only the wing's states, whose copies the trajectory holds; not with a transient kept
/// or means over the solver's points, which depend on the steps).
pub(crate) fn integrate<const N: usize, S: SwitchedSystem<N>>(
    sys: &S,
    model: &WingModel,
    y0: [f64; N],
    opts: &RunOptions,
    periodic: bool,
    mut keep: impl FnMut(&[f64; N]),
) -> Trajectory {
    const { assert!(N >= STATE_LEN) };
    let t_end = f64::from(opts.beats);
    let t_eval = f64::from(opts.beats.saturating_sub(opts.eval_beats));
    // Where the loose transient tolerance (if any) gives way to the window's.
    let t_tight = f64::from(
        opts.beats
            .saturating_sub(opts.eval_beats)
            .saturating_sub(opts.settle_beats),
    );
    let dt = 1.0 / f64::from(opts.samples_per_beat.max(1));
    // The transient's tolerance (scaled atol), switched to the window's at t_tight.
    let r = opts.transient_tolerance();
    let (rtol0, atol0) = if t_tight > 0.0 {
        (r, opts.atol * r / opts.rtol)
    } else {
        (opts.rtol, opts.atol)
    };
    let mut switched = rtol0 == opts.rtol;
    let sopts = Dopri5Options {
        rtol: rtol0,
        atol: atol0,
        max_steps: opts.max_steps,
        // Never step over more than 1/20 of a period: keeps minima and samples well resolved.
        h_max: 0.05,
        ..Default::default()
    };
    let mut solver = Dopri5::new_switched(sys, 0.0, y0, sopts);
    let sample_start = if opts.keep_transient { 0.0 } else { t_eval };
    let mut traj = Trajectory {
        samples: Vec::with_capacity(((t_end - sample_start) / dt) as usize + 2),
        solver_points: Vec::new(),
        stroke_minima: Vec::new(),
        period_states: vec![wing_part(&y0)],
        window: (t_eval, t_end),
        outcome: Outcome::Completed,
        stats: SolverStats::default(),
        repeated_beats: 0,
    };
    let mut k_next = (sample_start / dt).round() as u64;
    if sample_start == 0.0 {
        traj.samples.push((0.0, wing_part(&y0)));
        keep(&y0);
        k_next = 1;
    }
    let solver_points = opts.averaging == Averaging::SolverPoints;
    if solver_points && t_eval <= 0.0 {
        traj.solver_points.push((0.0, wing_part(&y0)));
    }
    let skip_repeats = periodic
        && N == STATE_LEN
        && !opts.all_beats
        && !opts.keep_transient
        && opts.averaging == Averaging::Time;
    let mut settling = Settling::<N>::default();
    // The last wingbeat's samples before the window (from the tight tolerance on), by phase:
    // a motion that settles there gives the window as their copies.
    let mut phases = Phases::new(
        if skip_repeats {
            opts.samples_per_beat
        } else {
            0
        },
        t_tight as u64,
        k_next,
    );
    let mut next_period = 1u32;
    let mut rate_prev = WingModel::stroke_rate(&wing_part(&y0));
    let mut buf = [0.0; N];
    while solver.t() < t_end {
        if !switched && solver.t() >= t_tight {
            solver.set_tolerances(opts.rtol, opts.atol);
            switched = true;
        }
        let stop = if switched { t_end } else { t_tight };
        if let Err(e) = solver.step_switched(sys, stop) {
            traj.outcome = Outcome::Stalled {
                t: model.seconds(solver.t()),
                reason: match e {
                    SolverError::TooManySteps { max_steps, .. } => {
                        format!("step budget of {max_steps} steps used up")
                    }
                    other => other.to_string(),
                },
            };
            break;
        }
        let (t0, t1) = (solver.t_prev(), solver.t());
        if let Some((angle, value)) = diverged(solver.y(), opts.divergence_limit) {
            traj.outcome = Outcome::Diverged {
                t: model.seconds(t1),
                angle,
                value,
            };
            break;
        }
        // Stroke minima: φ̇ from − to + inside the step, located on the dense output.
        // f(t, y) at the step's end is the solver's next first stage: φ̇ is its first component.
        let rate1 = solver.dy()[0];
        if rate_prev < 0.0 && rate1 >= 0.0 {
            traj.stroke_minima
                .push(stroke_minimum(&solver, (t0, rate_prev), (t1, rate1)));
        }
        rate_prev = rate1;
        // Uniform samples (and before the window, the last wingbeat's by phase).
        phases.take(&solver, t1, dt, &mut buf);
        loop {
            let tk = k_next as f64 * dt;
            if tk > t1 + 1e-12 * t1.max(1.0) {
                break;
            }
            solver.interpolate(tk.min(t1), &mut buf);
            traj.samples.push((tk, wing_part(&buf)));
            keep(&buf);
            k_next += 1;
        }
        // Period boundaries.
        while f64::from(next_period) <= t1 + 1e-12 {
            let beat = next_period;
            solver.interpolate(f64::from(beat).min(t1), &mut buf);
            traj.period_states.push(wing_part(&buf));
            next_period += 1;
            // From the tight tolerance on, a motion that repeats from `beat` on has its
            // wingbeats to the end copied from the last one (whose steps are the full run's).
            // Moving on from a settled loose transient was measured and not kept: it moves the
            // steps' grid against the period, and with it some answers (docs/model.md §19).
            if skip_repeats
                && switched
                && settling.settled(&buf, opts.rtol, opts.atol)
                && beat < opts.beats
                && phases.full(beat)
            {
                repeat_to_end(
                    &mut traj,
                    &phases,
                    wing_part(&buf),
                    beat,
                    opts.beats,
                    k_next,
                    dt,
                );
                traj.stats = solver.stats();
                return traj;
            }
        }
        // Solver output points (Refine = 4) inside the window, for the means that take them.
        if solver_points && t1 >= t_eval {
            for j in 1..=REFINE {
                let tj = t0 + (t1 - t0) * j as f64 / REFINE as f64;
                if tj >= t_eval {
                    solver.interpolate(tj, &mut buf);
                    traj.solver_points.push((tj, wing_part(&buf)));
                }
            }
        }
    }
    traj.stats = solver.stats();
    traj
}

/// The uniform samples of the last wingbeat before the window, from the tight tolerance's start,
/// each in the slot of its phase (k mod samples per beat): the latest sample at every phase.
struct Phases {
    per_beat: u32,
    /// The next sample to take, and the first of the window (not taken here).
    k_next: u64,
    k_window: u64,
    /// How many have been taken.
    taken: u64,
    slots: Vec<State>,
}

impl Phases {
    /// For `per_beat` samples a wingbeat (0: none kept), from wingbeat `from` to the window's
    /// first sample `k_window`.
    fn new(per_beat: u32, from: u64, k_window: u64) -> Self {
        Self {
            per_beat,
            k_next: from * u64::from(per_beat),
            k_window,
            taken: 0,
            slots: vec![[0.0; STATE_LEN]; per_beat as usize],
        }
    }

    /// Takes the samples up to the last step's end `t1`.
    fn take<const N: usize>(&mut self, solver: &Dopri5<N>, t1: f64, dt: f64, buf: &mut [f64; N]) {
        while self.per_beat > 0 && self.k_next < self.k_window {
            let tk = self.k_next as f64 * dt;
            if tk > t1 + 1e-12 * t1.max(1.0) {
                break;
            }
            solver.interpolate(tk.min(t1), buf);
            self.slots[(self.k_next % u64::from(self.per_beat)) as usize] = wing_part(buf);
            self.k_next += 1;
            self.taken += 1;
        }
    }

    /// Whether the wingbeat ending at `beat` is all here (or past the window's start, where the
    /// window's own samples hold it).
    fn full(&self, beat: u32) -> bool {
        let p = u64::from(self.per_beat);
        p > 0 && (self.taken >= p || u64::from(beat) * p > self.k_window)
    }

    /// The latest sample at the phase of sample `k`.
    fn at(&self, k: u64) -> State {
        self.slots[(k % u64::from(self.per_beat)) as usize]
    }
}

/// The wingbeats after `beat` up to `beats` as copies of the one before it, the motion having
/// settled at `beat` (in state `y`): its samples from `k_next` on (each the sample a period
/// earlier: in the window, or before it by phase), its stroke minima and its period state.
fn repeat_to_end(
    traj: &mut Trajectory,
    phases: &Phases,
    y: State,
    beat: u32,
    beats: u32,
    mut k_next: u64,
    dt: f64,
) {
    let m = beats - beat;
    let (start, end) = (f64::from(beat) - 1.0, f64::from(beat));
    traj.stroke_minima.retain(|&t| t < end);
    let first = traj.stroke_minima.partition_point(|&t| t < start);
    let template = traj.stroke_minima[first..].to_vec();
    for k in 1..=m {
        traj.stroke_minima
            .extend(template.iter().map(|t| t + f64::from(k)));
    }
    traj.period_states.extend((0..m).map(|_| y));
    let per_beat = u64::from(phases.per_beat);
    while k_next <= u64::from(beats) * per_beat {
        let earlier = k_next - per_beat;
        let y = if earlier >= phases.k_window {
            traj.samples[(earlier - phases.k_window) as usize].1
        } else {
            phases.at(k_next)
        };
        traj.samples.push((k_next as f64 * dt, y));
        k_next += 1;
    }
    traj.repeated_beats = m;
}

/// The wing's six states of a longer state.
#[inline]
fn wing_part<const N: usize>(y: &[f64; N]) -> State {
    let mut w = [0.0; STATE_LEN];
    w.copy_from_slice(&y[..STATE_LEN]);
    w
}

/// Where φ̇ crosses from − to + between `a` and `b` (times with the rates there) on the last
/// step's dense output: regula falsi, Illinois variant, to 1e-12 of a drive period (a dozen
/// evaluations of the interpolant where bisection took forty).
fn stroke_minimum<const N: usize>(solver: &Dopri5<N>, a: (f64, f64), b: (f64, f64)) -> f64 {
    let ((mut ta, mut ra), (mut tb, mut rb)) = (a, b);
    let mut buf = [0.0; N];
    let mut kept = 0i8;
    for _ in 0..100 {
        if tb - ta < 1e-12 {
            break;
        }
        let secant = (ta * rb - tb * ra) / (rb - ra);
        let m = if secant > ta && secant < tb {
            secant
        } else {
            0.5 * (ta + tb)
        };
        solver.interpolate(m, &mut buf);
        let r = WingModel::stroke_rate(&wing_part(&buf));
        if r == 0.0 {
            return m;
        }
        if r < 0.0 {
            (ta, ra) = (m, r);
            if kept == 1 {
                rb *= 0.5;
            }
            kept = 1;
        } else {
            (tb, rb) = (m, r);
            if kept == -1 {
                ra *= 0.5;
            }
            kept = -1;
        }
    }
    0.5 * (ta + tb)
}

fn diverged<const N: usize>(y: &[f64; N], limit: f64) -> Option<(&'static str, f64)> {
    let names = ["stroke", "deviation", "rotation"];
    for (i, name) in names.iter().enumerate() {
        let lim = if i == 1 {
            limit.min(FRAC_PI_2 - 1e-6)
        } else {
            limit
        };
        if !y[i].is_finite() || y[i].abs() > lim {
            return Some((name, y[i]));
        }
    }
    if y[3..].iter().any(|v| !v.is_finite()) {
        let what = if N > STATE_LEN {
            "angular velocity or actuator current"
        } else {
            "angular velocity"
        };
        return Some((what, f64::NAN));
    }
    None
}
