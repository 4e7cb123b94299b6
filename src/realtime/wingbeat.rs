//! Wingbeat summaries built on the fly from a fixed-step trajectory: a wingbeat runs from one
//! stroke minimum (φ̇ from − to +, thesis eq. 3.1) to the next; the crossing time is interpolated
//! inside the step and each step's integrals of lift and input power (from the stepper, or
//! trapezoids between dense samples) are split there on the cubic Hermite interpolant of the
//! running integral. Buffers are allocated once; nothing allocates
//! per step.
//!
//! A wingbeat is completed in two parts: the tracker measures its means, extremes and
//! recurrence at the crossing ([`CompletedWingbeat`]) and keeps its samples until the next one
//! completes ([`WingbeatTracker::completed_samples`]); the Fourier fit of those samples
//! ([`CompletedWingbeat::summarize`]) can then run anywhere. The node runs it on its publisher
//! thread, so the real-time loop does the physics only.

use super::hermite;
use crate::analysis::Pattern;
use crate::analysis::fourier::{self, FourierSeries};
use crate::model::{Coefficients, State};
use serde::Serialize;
use std::f64::consts::TAU;

/// Figures of one completed wingbeat (SI; angles in rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WingbeatSummary {
    /// Index of the wingbeat, from 0 (the first complete one after a start or reset).
    pub wingbeat: u64,
    /// Non-dimensional time at its start and end.
    pub t_start: f64,
    pub t_end: f64,
    pub lift_to_weight: f64,
    /// Mean F_Z / mean input power (2.93), s/m.
    pub power_loading: f64,
    pub stroke_max: f64,
    pub stroke_min: f64,
    pub deviation_max: f64,
    pub deviation_min: f64,
    pub rotation_max: f64,
    pub rotation_min: f64,
    pub stroke: FourierSeries,
    pub deviation: FourierSeries,
    pub rotation: FourierSeries,
    pub pattern: Pattern,
    pub coefficients: Coefficients,
}

/// A completed wingbeat before its Fourier fit: the figures measured at the crossing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompletedWingbeat {
    pub wingbeat: u64,
    pub t_start: f64,
    pub t_end: f64,
    pub lift_to_weight: f64,
    pub power_loading: f64,
    /// min φ, max φ, min θ, max θ, min ψ, max ψ.
    pub extremes: [f64; 6],
    /// The state at its start repeated the previous wingbeat's within [`PERIODIC_TOL`].
    pub periodic: bool,
    pub coefficients: Coefficients,
    /// Number of samples ([`WingbeatSamples`]) it holds.
    pub samples: usize,
}

/// The angles of one wingbeat at its step ends (t̂, and φ, θ, ψ in rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WingbeatSamples<'a> {
    pub t: &'a [f64],
    pub q: [&'a [f64]; 3],
}

impl CompletedWingbeat {
    /// The summary: the three-harmonic fits (3.30-3.32) of `samples` (this wingbeat's) and the
    /// pattern they and the recurrence give (§4.4).
    pub fn summarize(&self, samples: WingbeatSamples<'_>) -> WingbeatSummary {
        let (t, q) = (samples.t, samples.q);
        let w = TAU / (self.t_end - self.t_start);
        let [stroke, mut deviation, rotation] = fourier::fit_many(t, [q[0], q[1], q[2]], w);
        // A figure-of-eight's deviation runs at twice the stroke frequency (§4.4).
        if deviation.amplitude[1] > deviation.amplitude[0] {
            [deviation] = fourier::fit_many(t, [q[1]], 2.0 * w);
        }
        let pattern = match (self.periodic, deviation.frequency > 1.5 * w) {
            (false, _) => Pattern::Erratic,
            (true, true) => Pattern::FigureOfEight,
            (true, false) => Pattern::Oval,
        };
        let e = &self.extremes;
        WingbeatSummary {
            wingbeat: self.wingbeat,
            t_start: self.t_start,
            t_end: self.t_end,
            lift_to_weight: self.lift_to_weight,
            power_loading: self.power_loading,
            stroke_min: e[0],
            stroke_max: e[1],
            deviation_min: e[2],
            deviation_max: e[3],
            rotation_min: e[4],
            rotation_max: e[5],
            stroke,
            deviation,
            rotation,
            pattern,
            coefficients: self.coefficients,
        }
    }
}

/// The sample buffers of a wingbeat (allocated once).
#[derive(Debug, Clone)]
struct SampleBuffers {
    t: Vec<f64>,
    q: [Vec<f64>; 3],
}

impl SampleBuffers {
    fn with_capacity(capacity: usize) -> Self {
        Self {
            t: Vec::with_capacity(capacity),
            q: std::array::from_fn(|_| Vec::with_capacity(capacity)),
        }
    }
    fn clear(&mut self) {
        self.t.clear();
        for q in &mut self.q {
            q.clear();
        }
    }
    fn view(&self) -> WingbeatSamples<'_> {
        WingbeatSamples {
            t: &self.t,
            q: [&self.q[0], &self.q[1], &self.q[2]],
        }
    }
}

/// One sample of the integrands at a step boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub t_hat: f64,
    pub state: State,
    /// φ̇, rad per unit t̂ (its sign finds the stroke minima, its value places them).
    pub stroke_rate: f64,
    /// F_Z, N.
    pub lift: f64,
    /// Input power (2.92), W.
    pub input_power: f64,
    /// ∫F_Z dt̂ and ∫P dt̂ over the step that ends here (0 for the first point).
    pub lift_integral: f64,
    pub power_integral: f64,
}

/// Accumulates one wingbeat at a time.
#[derive(Debug, Clone)]
pub struct WingbeatTracker {
    half_weight: f64,
    capacity: usize,
    prev: Option<Point>,
    /// Start of the wingbeat under way (None before the first stroke minimum).
    start: Option<f64>,
    lift_integral: f64,
    power_integral: f64,
    ext: [f64; 6],
    /// The wingbeat under way's samples, and the last completed one's.
    current: SampleBuffers,
    completed: SampleBuffers,
    /// State at the start of the last two wingbeats (recurrence test).
    start_state: Option<State>,
    last_delta: f64,
    count: u64,
}

/// Relative change of the state between successive wingbeat starts below which the motion
/// counts as periodic.
pub const PERIODIC_TOL: f64 = 1e-3;

/// A reversal of the stroke from − to + ends the wingbeat only if φ there lies in this lowest
/// fraction of the range the wingbeat has covered so far: the stroke minimum of eq. 3.1, not a
/// brief reversal in mid-stroke (which some motions of Table 4.1's low-k̂θ corner make twice
/// per drive period; docs/model.md §15).
pub const MINIMUM_BAND: f64 = 0.25;

/// After this long (drive periods) any reversal from − to + ends the wingbeat, so that a motion
/// whose amplitude shrank after a command cannot hold one wingbeat open.
pub const LONGEST_WINGBEAT: f64 = 1.5;

/// A wingbeat lasts at least this long (drive periods): a stroke that bottoms out twice per
/// drive period, with a bump between (an asymmetric figure-of-eight of the low-k̂θ corner), has
/// two minima in [`MINIMUM_BAND`], and only one of them can end a wingbeat of the period's
/// length. The stroke follows the drive, so a periodic motion's wingbeat is about one period.
pub const SHORTEST_WINGBEAT: f64 = 0.5;

impl WingbeatTracker {
    /// `half_weight` = m g / 2 (N); `steps_per_beat` sizes the buffers (four wingbeats' worth).
    pub fn new(half_weight: f64, steps_per_beat: usize) -> Self {
        let capacity = 4 * steps_per_beat.max(16);
        Self {
            half_weight,
            capacity,
            prev: None,
            start: None,
            lift_integral: 0.0,
            power_integral: 0.0,
            ext: [0.0; 6],
            current: SampleBuffers::with_capacity(capacity),
            completed: SampleBuffers::with_capacity(capacity),
            start_state: None,
            last_delta: f64::INFINITY,
            count: 0,
        }
    }

    /// Most samples a wingbeat holds (the rest of a longer one count in its means and extremes,
    /// not in its fit).
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Forgets everything (after a reset of the wing).
    pub fn clear(&mut self) {
        self.prev = None;
        self.start = None;
        self.start_state = None;
        self.last_delta = f64::INFINITY;
        self.count = 0;
        self.completed.clear();
        self.begin(0.0);
    }

    fn begin(&mut self, t0: f64) {
        self.lift_integral = 0.0;
        self.power_integral = 0.0;
        self.ext = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        self.current.clear();
        self.start = Some(t0);
    }

    fn record(&mut self, p: &Point) {
        for k in 0..3 {
            self.ext[2 * k] = self.ext[2 * k].min(p.state[k]);
            self.ext[2 * k + 1] = self.ext[2 * k + 1].max(p.state[k]);
        }
        let b = &mut self.current;
        if b.t.len() < self.capacity {
            b.t.push(p.t_hat);
            for k in 0..3 {
                b.q[k].push(p.state[k]);
            }
        }
    }

    /// Feeds the point at the end of a step; returns the summary of a wingbeat completed inside
    /// the step. `coefficients` are those in force.
    pub fn push(&mut self, p: Point, coefficients: Coefficients) -> Option<WingbeatSummary> {
        self.push_unfitted(p, coefficients)
            .map(|c| c.summarize(self.completed_samples()))
    }

    /// The samples of the wingbeat [`push_unfitted`](Self::push_unfitted) returned last (empty
    /// after [`clear`](Self::clear)); they stay until the next one completes.
    pub fn completed_samples(&self) -> WingbeatSamples<'_> {
        self.completed.view()
    }

    /// Whether a reversal from − to + at stroke angle `phi`, time `t`, is the stroke minimum that
    /// ends the wingbeat under way ([`MINIMUM_BAND`], [`SHORTEST_WINGBEAT`],
    /// [`LONGEST_WINGBEAT`]); the first one always is.
    fn is_stroke_minimum(&self, phi: f64, t: f64) -> bool {
        let Some(t0) = self.start else {
            return true;
        };
        let (lo, hi) = (self.ext[0], self.ext[1]);
        let elapsed = t - t0;
        // "Not above the band", not "at most the band": a window with no samples yet (extremes
        // ±∞, the band NaN) accepts the reversal.
        let band = lo + MINIMUM_BAND * (hi - lo);
        elapsed > LONGEST_WINGBEAT
            || (elapsed >= SHORTEST_WINGBEAT
                && phi.partial_cmp(&band) != Some(std::cmp::Ordering::Greater))
    }

    /// [`push`](Self::push) without the Fourier fit: the completed wingbeat's figures, its
    /// samples in [`completed_samples`](Self::completed_samples).
    pub fn push_unfitted(
        &mut self,
        p: Point,
        coefficients: Coefficients,
    ) -> Option<CompletedWingbeat> {
        let prev = self.prev.replace(p)?;
        let crossing = prev.stroke_rate < 0.0
            && p.stroke_rate >= 0.0
            && self.is_stroke_minimum(prev.state[0].min(p.state[0]), p.t_hat);
        if !crossing {
            if self.start.is_some() {
                self.lift_integral += p.lift_integral;
                self.power_integral += p.power_integral;
                self.record(&p);
            }
            return None;
        }
        // The stroke minimum inside the step: where the cubic Hermite interpolant of φ (ends and
        // slopes φ̇) has its minimum.
        let h = p.t_hat - prev.t_hat;
        let s = hermite::minimum(
            prev.state[0],
            h * prev.stroke_rate,
            p.state[0],
            h * p.stroke_rate,
        );
        let tc = prev.t_hat + s * h;
        let lerp = |a: f64, b: f64| a + s * (b - a);
        // The step's integrals split at tc on the cubic Hermite interpolant of the running
        // integral (its ends' slopes are the integrands there): fourth order, like the step.
        let split = |f0: f64, total: f64, f1: f64| hermite::value(0.0, h * f0, total, h * f1, s);
        let lift_a = split(prev.lift, p.lift_integral, p.lift);
        let power_a = split(prev.input_power, p.power_integral, p.input_power);
        let mut summary = None;
        if let Some(t0) = self.start {
            self.lift_integral += lift_a;
            self.power_integral += power_a;
            summary = self.finish(t0, tc, coefficients);
        }
        // The new wingbeat starts at tc with the rest of the step.
        let mut state_c = prev.state;
        for (k, v) in state_c.iter_mut().enumerate() {
            *v = lerp(prev.state[k], p.state[k]);
        }
        self.begin(tc);
        self.lift_integral += p.lift_integral - lift_a;
        self.power_integral += p.power_integral - power_a;
        self.record(&p);
        if let Some(s0) = self.start_state {
            self.last_delta = relative_change(&s0, &state_c);
        }
        self.start_state = Some(state_c);
        summary
    }

    fn finish(
        &mut self,
        t0: f64,
        t1: f64,
        coefficients: Coefficients,
    ) -> Option<CompletedWingbeat> {
        let period = t1 - t0;
        if period.is_nan() || period <= 0.0 {
            return None;
        }
        let mean_lift = self.lift_integral / period;
        let mean_power = self.power_integral / period;
        // Its samples become the completed ones; the old buffers take the next wingbeat's.
        std::mem::swap(&mut self.current, &mut self.completed);
        let completed = CompletedWingbeat {
            wingbeat: self.count,
            t_start: t0,
            t_end: t1,
            lift_to_weight: mean_lift / self.half_weight,
            power_loading: mean_lift / mean_power,
            extremes: self.ext,
            periodic: self.last_delta < PERIODIC_TOL,
            coefficients,
            samples: self.completed.t.len(),
        };
        self.count += 1;
        Some(completed)
    }
}

/// max |Δq| over the angles relative to 1° and over the rates relative to their size.
fn relative_change(a: &State, b: &State) -> f64 {
    let mut d: f64 = 0.0;
    for k in 0..3 {
        d = d.max((a[k] - b[k]).abs() / 1f64.to_radians().max(a[k].abs()));
    }
    for k in 3..6 {
        d = d.max((a[k] - b[k]).abs() / (1e-3 + a[k].abs().max(b[k].abs()) + 1.0));
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// Wingbeats of the stroke φ(t̂) (the rest of the state zero), sampled at `n` per period.
    fn wingbeats(phi: impl Fn(f64) -> f64, dphi: impl Fn(f64) -> f64, n: usize) -> Vec<(f64, f64)> {
        let mut tracker = WingbeatTracker::new(1.0, n);
        let mut out = Vec::new();
        for i in 0..=8 * n {
            let t = i as f64 / n as f64;
            let mut state = [0.0; 6];
            state[0] = phi(t);
            let p = Point {
                t_hat: t,
                state,
                stroke_rate: dphi(t),
                lift: 1.0,
                input_power: 1.0,
                lift_integral: if i == 0 { 0.0 } else { 1.0 / n as f64 },
                power_integral: if i == 0 { 0.0 } else { 1.0 / n as f64 },
            };
            if let Some(w) = tracker.push(p, Coefficients::default()) {
                out.push((w.t_start, w.t_end));
            }
        }
        out
    }

    /// φ = −cos 2πt̂ + 0.1 sin 12πt̂ reverses from − to + three times per period: at its lowest
    /// point (φ = −1.07), 0.13 of a period before it in a second, shallower bottom (−0.87), and
    /// near the top (+0.85). Only the first is the stroke minimum: a wingbeat per period, each
    /// one period long. A plain sinusoid gives the same.
    #[test]
    fn a_wingbeat_ends_only_at_the_stroke_minimum() {
        let n = 240;
        let wiggly = wingbeats(
            |t| -(TAU * t).cos() + 0.1 * (6.0 * TAU * t).sin(),
            |t| TAU * (TAU * t).sin() + 0.6 * TAU * (6.0 * TAU * t).cos(),
            n,
        );
        let plain = wingbeats(|t| -(TAU * t).cos(), |t| TAU * (TAU * t).sin(), n);
        for beats in [&wiggly, &plain] {
            assert!(beats.len() >= 6, "{beats:?}");
            for (t0, t1) in &beats[1..] {
                assert!((t1 - t0 - 1.0).abs() < 1e-9, "{beats:?}");
            }
        }
    }

    /// A motion whose reversals all fall outside the band (the amplitude shrank) still ends a
    /// wingbeat after LONGEST_WINGBEAT.
    #[test]
    fn a_shrunken_stroke_still_ends_its_wingbeat() {
        let n = 240;
        // Full amplitude for the first period, then a tenth of it around +0.8.
        let phi = |t: f64| {
            if t < 1.0 {
                -(TAU * t).cos()
            } else {
                0.8 - 0.1 * (TAU * t).cos()
            }
        };
        let dphi = |t: f64| {
            if t < 1.0 {
                TAU * (TAU * t).sin()
            } else {
                0.1 * TAU * (TAU * t).sin()
            }
        };
        let beats = wingbeats(phi, dphi, n);
        assert!(beats.len() >= 4, "{beats:?}");
        assert!(
            beats
                .iter()
                .all(|(t0, t1)| t1 - t0 <= LONGEST_WINGBEAT + 1.0),
            "{beats:?}"
        );
    }
}
