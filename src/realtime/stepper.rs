//! The fixed step of the real-time engine: classical RK4 on the wing, made accurate at a coarse
//! step where the right-hand side is not smooth, and cheap where the engine would repeat work.
//!
//! - **The lift switch.** Where ω_z changes sign the lift flips side (2.41; docs/model.md §7):
//!   the right-hand side jumps, and an RK4 step across the jump is only first-order accurate.
//!   Every step holds the lift on its start's side throughout (sign ω_z exactly: the model's
//!   regularised switch is for adaptive solvers). A step whose ends have opposite signs of ω_z
//!   is split where ω_z = 0, located on the cubic Hermite interpolant of that step and of the
//!   slope at its end on the same side (the continuation past the switch), and redone as two
//!   RK4 steps, each with the lift on its own side throughout ([`LiftSide`]).
//! - **Stiff springs.** A step is divided into equal substeps so that h·ω_n stays below
//!   [`MAX_STEP_TIMES_MODE`] for the stiffest spring mode ω_n ([`WingModel::stiffest_mode`]):
//!   a stiff deviation spring's oscillation, excited at every stroke reversal, would otherwise
//!   set the error, and Table 4.1's category A would make RK4 unstable at coarse steps.
//! - **The wingbeat means.** ∫F_Z dt and ∫P dt over the step are integrated with the step's own
//!   RK4 weights (F_Z and P at every stage), as two more components of the state would be:
//!   fourth order, where the trapezoid at the step's ends is second order.
//! - **Shared work.** The evaluation at the step's end, which the tracker needs for F_Z, P and
//!   φ̇, is kept as the next step's first stage. The stages' sines and cosines of θ and ψ are
//!   advanced from the step start's by series ([`Trig::advanced`]), and so are the boundaries'
//!   (re-anchored from libm every [`ANCHOR_EVERY`]); the drive's phase is rotated likewise.
//!
//! [`WingRk4::plain`] turns all of that off but the kept first stage: that is exactly the generic
//! [`crate::solver::Rk4`], bit for bit (`tests/realtime.rs`), kept as the reference the
//! additions are measured against (`examples/engine_accuracy.rs`, `benches/engine.rs`).
//!
//! The kept first stage belongs to the model it was computed with: [`WingRk4::retune`] (new
//! coefficients or model) and [`WingRk4::invalidate`] (new state, or a new drive value) drop it.
//!
//! What drives the stroke is a [`StrokeDrive`]: the model's sinusoid ([`Internal`], what
//! [`WingRk4::step`] takes, unchanged to the bit) or an actuator with its drive signal
//! ([`Actuated`], [`WingRk4::step_driven`]), whose state (the DC motor's current) is integrated
//! with the wing's by the same stages.

use super::hermite;
use crate::model::actuated::Actuation;
use crate::model::aero::LiftSide;
use crate::model::dynamics::drive_phase;
use crate::model::kinematics::Trig;
use crate::model::{DriveValue, State, Waveform, WingModel};

/// The substep keeps h·ω_n at or below this for the stiffest spring mode: 18 steps per period
/// of the fastest natural oscillation. That is for accuracy, not stability (RK4's interval on
/// the imaginary axis ends at 2.83; category A, k̂θ = 5·10⁴, blows up at 100 steps per wingbeat,
/// h·ω_n = 2.2): a deviation mode that the stroke reversals excite costs L and PL 3.8e-4 at
/// h·ω_n = 0.42 (R4 at 100 steps), 1.4e-4 at 0.39, 6e-5 at 0.35 and 7e-6 at 0.21.
/// Measured: docs/model.md §15.
pub const MAX_STEP_TIMES_MODE: f64 = 0.35;

/// A boundary's sines and cosines of θ, ψ come from libm at least this often (the others are
/// advanced from the previous boundary's by series, each adding at most an ulp or two).
pub const ANCHOR_EVERY: u32 = 16;

/// The drive's phase at a boundary: cos 2πt̂ (the drive, [`drive_phase`]) and sin 2πt̂ (to
/// rotate it to the stages' times).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Phase {
    cos: f64,
    sin: f64,
}

impl Phase {
    fn at(t: f64) -> Self {
        let (sin, cos) = (std::f64::consts::TAU * t).sin_cos();
        Self { cos, sin }
    }

    /// The phase `by` = (cos 2πΔ, sin 2πΔ) later.
    fn rotated(&self, by: (f64, f64)) -> Self {
        Self {
            cos: self.cos * by.0 - self.sin * by.1,
            sin: self.sin * by.0 + self.cos * by.1,
        }
    }
}

/// (cos 2πΔ, sin 2πΔ).
fn turn(delta: f64) -> (f64, f64) {
    let (s, c) = (std::f64::consts::TAU * delta).sin_cos();
    (c, s)
}

/// What the wingbeat tracker needs at a step boundary, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// F_Z (2.85), N.
    pub lift: f64,
    /// Input power (2.92), W.
    pub input_power: f64,
    /// φ̇, rad per unit t̂ (its sign finds the stroke minima, its value places them).
    pub stroke_rate: f64,
    /// The drive's torque on the wing about the stroke axis, N m.
    pub torque: f64,
    /// The actuator's current, A (0 for the internal drive and for `torque`).
    pub current: f64,
}

/// The signal an actuator is fed: a value held (zero-order hold) or a built-in waveform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveSignal {
    Held(DriveValue),
    Waveform(Waveform),
}

impl DriveSignal {
    /// The drive at t̂ (`frequency` converts it to seconds).
    #[inline]
    pub fn at(&self, t_hat: f64, frequency: f64) -> DriveValue {
        match self {
            Self::Held(v) => *v,
            Self::Waveform(w) => w.at(t_hat / frequency),
        }
    }
}

/// What drives the stroke in a step (see the module documentation).
pub trait StrokeDrive {
    /// The derivative at a stage at time `t` (drive phase `drive` = cos 2πt̂ for the internal
    /// sinusoid) with actuator state `x`: (F_Z in N, input power in W, dx/dt̂).
    #[allow(clippy::too_many_arguments)]
    fn stage(
        &self,
        model: &WingModel,
        t: f64,
        drive: f64,
        y: &State,
        x: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (f64, f64, f64);

    /// [`Self::stage`] with the observation a step boundary reports.
    #[allow(clippy::too_many_arguments)]
    fn boundary(
        &self,
        model: &WingModel,
        t: f64,
        drive: f64,
        y: &State,
        x: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (Observation, f64);
}

/// The model's own drive, M_max cos 2πft (2.10).
#[derive(Debug, Clone, Copy)]
pub struct Internal;

impl StrokeDrive for Internal {
    #[inline]
    fn stage(
        &self,
        model: &WingModel,
        _t: f64,
        drive: f64,
        y: &State,
        _x: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (f64, f64, f64) {
        let (lift, power) = model.rhs_observed(drive, y, trig, dy, side);
        (lift, power, 0.0)
    }

    #[inline]
    fn boundary(
        &self,
        model: &WingModel,
        _t: f64,
        drive: f64,
        y: &State,
        _x: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (Observation, f64) {
        let (lift, input_power) = model.rhs_observed(drive, y, trig, dy, side);
        let o = Observation {
            lift,
            input_power,
            stroke_rate: dy[0],
            torque: model.drive_torque(drive),
            current: 0.0,
        };
        (o, 0.0)
    }
}

/// An actuator fed a drive signal.
#[derive(Debug, Clone, Copy)]
pub struct Actuated<'a> {
    pub actuation: &'a Actuation,
    pub signal: &'a DriveSignal,
}

impl StrokeDrive for Actuated<'_> {
    #[inline]
    fn stage(
        &self,
        model: &WingModel,
        t: f64,
        _drive: f64,
        y: &State,
        x: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (f64, f64, f64) {
        let u = self.signal.at(t, model.frequency());
        let s = self.actuation.rhs_observed(model, &u, y, x, trig, dy, side);
        (s.lift, s.input_power, s.state_rate)
    }

    #[inline]
    fn boundary(
        &self,
        model: &WingModel,
        t: f64,
        _drive: f64,
        y: &State,
        x: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (Observation, f64) {
        let u = self.signal.at(t, model.frequency());
        let s = self.actuation.rhs_observed(model, &u, y, x, trig, dy, side);
        let o = Observation {
            lift: s.lift,
            input_power: s.input_power,
            stroke_rate: dy[0],
            torque: s.torque,
            current: s.current,
        };
        (o, s.state_rate)
    }
}

/// One completed step: the observation at its end and the integrals over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    pub end: Observation,
    /// ∫F_Z dt̂ over the step, N (times non-dimensional time).
    pub lift_integral: f64,
    /// ∫P dt̂ over the step, W (times non-dimensional time).
    pub power_integral: f64,
}

#[derive(Debug, Clone, Copy)]
struct Boundary {
    k1: State,
    /// The actuator state's rate there.
    kx: f64,
    observation: Observation,
    /// sin, cos of θ and ψ there: the stages' are advanced from them.
    trig: Trig,
    phase: Phase,
}

/// The result of one RK4 step before its end is evaluated.
struct Advanced {
    y: State,
    /// The actuator's state.
    x: f64,
    /// The drive's phase at the step's end.
    end_phase: Phase,
    lift_integral: f64,
    power_integral: f64,
}

/// Fixed-step RK4 for the wing (see the module documentation).
#[derive(Debug, Clone, Copy)]
pub struct WingRk4 {
    h: f64,
    substeps: u32,
    /// [`Self::plain`]: no split, no substeps, libm at every stage (the generic `Rk4`).
    plain: bool,
    /// Boundaries whose sines and cosines were advanced since the last from libm.
    advanced: u32,
    /// The step the cached turns are for, and (cos, sin) of π·it and of 2π·it.
    turns: (f64, (f64, f64), (f64, f64)),
    evaluations: u64,
    splits: u64,
    kept: Option<Boundary>,
}

impl WingRk4 {
    /// The engine's stepper for `model` at step `h` (non-dimensional time).
    pub fn new(h: f64, model: &WingModel) -> Self {
        let mut s = Self {
            h,
            substeps: 1,
            plain: false,
            advanced: 0,
            turns: (0.0, (1.0, 0.0), (1.0, 0.0)),
            evaluations: 0,
            splits: 0,
            kept: None,
        };
        s.retune(model);
        s
    }

    /// Plain classical RK4: no split at the lift switch, one substep (the generic `Rk4`).
    pub fn plain(h: f64) -> Self {
        Self {
            h,
            substeps: 1,
            plain: true,
            advanced: 0,
            turns: (0.0, (1.0, 0.0), (1.0, 0.0)),
            evaluations: 0,
            splits: 0,
            kept: None,
        }
    }

    /// Step size, non-dimensional time.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Substeps per step for the model in force.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The drive's rotation over half a step `h` and over the whole step.
    fn turns(&mut self, h: f64) -> ((f64, f64), (f64, f64)) {
        if h != self.turns.0 {
            self.turns = (h, turn(0.5 * h), turn(h));
        }
        (self.turns.1, self.turns.2)
    }

    /// Right-hand-side evaluations so far (observations included).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Substeps split at the lift switch so far.
    pub fn splits(&self) -> u64 {
        self.splits
    }

    /// Forgets the kept first stage (the state changed).
    pub fn invalidate(&mut self) {
        self.kept = None;
    }

    /// Adapts the substeps to `model`'s springs and forgets the kept first stage (the
    /// coefficients or the model changed).
    pub fn retune(&mut self, model: &WingModel) {
        self.retune_with(model, 0.0);
    }

    /// [`Self::retune`] with a faster mode from elsewhere (an actuator's, rad per unit t̂) taken
    /// into the substeps.
    pub fn retune_with(&mut self, model: &WingModel, mode: f64) {
        self.kept = None;
        if !self.plain {
            self.substeps = substeps_for(self.h, model.stiffest_mode().max(mode));
        }
    }

    /// The evaluation at `y`, time `t`, the end of a step from `from` (at state `y_from`) whose
    /// rotated drive phase is `phase`: the sines and cosines are advanced from `from`'s by
    /// series, and with the phase taken from libm every [`ANCHOR_EVERY`] boundaries so that
    /// rounding cannot accumulate (always in the plain mode).
    #[allow(clippy::too_many_arguments)]
    fn end_of<D: StrokeDrive>(
        &mut self,
        model: &WingModel,
        d: &D,
        from: &Boundary,
        y_from: &State,
        y: &State,
        x: f64,
        t: f64,
        phase: Phase,
        side: LiftSide,
    ) -> Boundary {
        let (trig, phase) = if self.plain || self.advanced >= ANCHOR_EVERY {
            self.advanced = 0;
            (Trig::new(y[1], y[2]), Phase::at(t))
        } else {
            self.advanced += 1;
            let dd = (y[1] - y_from[1], y[2] - y_from[2]);
            (from.trig.advanced(dd.0, dd.1, y[1], y[2]), phase)
        };
        self.evaluate(model, d, t, phase, y, x, trig, side)
    }

    #[allow(clippy::too_many_arguments)]
    fn evaluate<D: StrokeDrive>(
        &mut self,
        model: &WingModel,
        d: &D,
        t: f64,
        phase: Phase,
        y: &State,
        x: f64,
        trig: Trig,
        side: LiftSide,
    ) -> Boundary {
        let mut k1 = [0.0; 6];
        let (observation, kx) = d.boundary(model, t, phase.cos, y, x, &trig, &mut k1, side);
        self.evaluations += 1;
        Boundary {
            k1,
            kx,
            trig,
            phase,
            observation,
        }
    }

    fn kept_or_new<D: StrokeDrive>(
        &mut self,
        model: &WingModel,
        d: &D,
        t: f64,
        y: &State,
        x: f64,
    ) -> Boundary {
        match self.kept {
            Some(b) => b,
            None => {
                self.advanced = 0;
                let trig = Trig::new(y[1], y[2]);
                let side = self.side_at(y);
                let b = self.evaluate(model, d, t, Phase::at(t), y, x, trig, side);
                self.kept = Some(b);
                b
            }
        }
    }

    /// The observation at (t, y), the current boundary.
    pub fn observe(&mut self, model: &WingModel, t: f64, y: &State) -> Observation {
        self.observe_driven(model, &Internal, t, y, 0.0)
    }

    /// [`Self::observe`] under the drive `d` with actuator state `x`.
    pub fn observe_driven<D: StrokeDrive>(
        &mut self,
        model: &WingModel,
        d: &D,
        t: f64,
        y: &State,
        x: f64,
    ) -> Observation {
        self.kept_or_new(model, d, t, y, x).observation
    }

    /// One classical RK4 step of size `h` from (t, y, x) whose first stage is `b`; the later
    /// stages put the lift on `side`.
    #[allow(clippy::too_many_arguments)]
    fn rk4<D: StrokeDrive>(
        &mut self,
        model: &WingModel,
        d: &D,
        t: f64,
        y: &State,
        x: f64,
        h: f64,
        b: &Boundary,
        side: LiftSide,
    ) -> Advanced {
        let k1 = &b.k1;
        let mut k2 = [0.0; 6];
        let mut k3 = [0.0; 6];
        let mut k4 = [0.0; 6];
        let mut yt = [0.0; 6];
        for i in 0..6 {
            yt[i] = y[i] + 0.5 * h * k1[i];
        }
        let fast = !self.plain;
        let stage_trig = |yt: &State| {
            if fast {
                b.trig.advanced(yt[1] - y[1], yt[2] - y[2], yt[1], yt[2])
            } else {
                Trig::new(yt[1], yt[2])
            }
        };
        // The stages' drive: rotated from the boundary's phase, or in the plain mode exactly as
        // `Rk4` computes it (its boundaries take the phase from libm: `end_of`).
        let (mid, end_drive, end_phase) = if fast {
            let (half, full) = self.turns(h);
            let (m, e) = (b.phase.rotated(half), b.phase.rotated(full));
            (m.cos, e.cos, e)
        } else {
            (drive_phase(t + 0.5 * h), drive_phase(t + h), b.phase)
        };
        let (tm, te) = (t + 0.5 * h, t + h);
        let x2 = x + 0.5 * h * b.kx;
        let (l2, p2, kx2) = d.stage(model, tm, mid, &yt, x2, &stage_trig(&yt), &mut k2, side);
        for i in 0..6 {
            yt[i] = y[i] + 0.5 * h * k2[i];
        }
        let x3 = x + 0.5 * h * kx2;
        let (l3, p3, kx3) = d.stage(model, tm, mid, &yt, x3, &stage_trig(&yt), &mut k3, side);
        for i in 0..6 {
            yt[i] = y[i] + h * k3[i];
        }
        let x4 = x + h * kx3;
        let (l4, p4, kx4) = d.stage(
            model,
            te,
            end_drive,
            &yt,
            x4,
            &stage_trig(&yt),
            &mut k4,
            side,
        );
        let mut out = *y;
        for i in 0..6 {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.evaluations += 3;
        let o = &b.observation;
        Advanced {
            y: out,
            x: x + h / 6.0 * (b.kx + 2.0 * kx2 + 2.0 * kx3 + kx4),
            end_phase,
            lift_integral: h / 6.0 * (o.lift + 2.0 * l2 + 2.0 * l3 + l4),
            power_integral: h / 6.0 * (o.input_power + 2.0 * p2 + 2.0 * p3 + p4),
        }
    }

    /// The lift's side at a boundary: sign(ω_z) exactly (the regularised switch of the model,
    /// §7, is for adaptive solvers; a fixed step splits at the switch instead); the plain mode
    /// keeps the model's, as the generic RK4 does.
    fn side_at(&self, y: &State) -> LiftSide {
        if self.plain {
            LiftSide::FromState
        } else {
            LiftSide::of(y[5])
        }
    }

    /// One substep from (t, y, x) with first stage `b`, split at the lift switch if it crosses
    /// one; returns the end state, its evaluation and the integrals.
    ///
    /// The step is taken with the lift on the start's side throughout. If ω_z has changed sign
    /// by its end, its end is evaluated on that side too: the step and that slope are the
    /// continuation of the start's side past the switch, whose cubic Hermite interpolant of ω_z
    /// places the switch (the other side's slope there would carry the jump of the force into
    /// the interpolant, an error of order h in the switch's time). The step is then redone as
    /// two steps, to the switch on the start's side and from it on the other.
    #[allow(clippy::too_many_arguments)]
    fn substep<D: StrokeDrive>(
        &mut self,
        model: &WingModel,
        d: &D,
        t: f64,
        y: &State,
        x: f64,
        h: f64,
        b: &Boundary,
    ) -> (Advanced, Boundary) {
        let before = self.side_at(y);
        let a = self.rk4(model, d, t, y, x, h, b, before);
        let crossed = !self.plain && y[5] * a.y[5] < 0.0;
        if !crossed {
            let side = self.side_at(&a.y);
            let end = self.end_of(model, d, b, y, &a.y, a.x, t + h, a.end_phase, side);
            return (a, end);
        }
        let after = self.side_at(&a.y);
        let continued = self.end_of(model, d, b, y, &a.y, a.x, t + h, a.end_phase, before);
        let unsplit_end =
            |s: &mut Self| s.end_of(model, d, b, y, &a.y, a.x, t + h, a.end_phase, after);
        let Some(r) = hermite::root(y[5], h * b.k1[5], a.y[5], h * continued.k1[5]) else {
            let end = unsplit_end(self);
            return (a, end);
        };
        let h1 = r * h;
        let first = self.rk4(model, d, t, y, x, h1, b, before);
        let te = t + h1;
        let at_switch = self.end_of(
            model,
            d,
            b,
            y,
            &first.y,
            first.x,
            te,
            first.end_phase,
            after,
        );
        let second = self.rk4(model, d, te, &first.y, first.x, h - h1, &at_switch, after);
        if !second.y.iter().all(|v| v.is_finite()) {
            let end = unsplit_end(self);
            return (a, end);
        }
        self.splits += 1;
        let side = self.side_at(&second.y);
        let end = self.end_of(
            model,
            d,
            &at_switch,
            &first.y,
            &second.y,
            second.x,
            t + h,
            second.end_phase,
            side,
        );
        let joined = Advanced {
            y: second.y,
            x: second.x,
            end_phase: second.end_phase,
            lift_integral: first.lift_integral + second.lift_integral,
            power_integral: first.power_integral + second.power_integral,
        };
        (joined, end)
    }

    /// Advances `y` from `t` to `t + h` in place.
    pub fn step(&mut self, model: &WingModel, t: f64, y: &mut State) -> StepReport {
        let mut x = 0.0;
        self.step_driven(model, &Internal, t, y, &mut x)
    }

    /// Advances `y` and the actuator state `x` from `t` to `t + h` in place under the drive `d`.
    pub fn step_driven<D: StrokeDrive>(
        &mut self,
        model: &WingModel,
        d: &D,
        t: f64,
        y: &mut State,
        x: &mut f64,
    ) -> StepReport {
        let mut b = self.kept_or_new(model, d, t, y, *x);
        let n = self.substeps.max(1);
        let hs = self.h / f64::from(n);
        let (mut lift, mut power) = (0.0, 0.0);
        for j in 0..n {
            let ts = t + f64::from(j) * hs;
            let (a, end) = self.substep(model, d, ts, y, *x, hs, &b);
            *y = a.y;
            *x = a.x;
            lift += a.lift_integral;
            power += a.power_integral;
            b = end;
        }
        self.kept = Some(b);
        StepReport {
            end: b.observation,
            lift_integral: lift,
            power_integral: power,
        }
    }
}

/// Substeps per step of `h` for a spring mode of `mode` rad per unit t̂.
pub fn substeps_for(h: f64, mode: f64) -> u32 {
    let n = (h * mode / MAX_STEP_TIMES_MODE).ceil();
    if n.is_finite() && n >= 1.0 {
        n.min(1024.0) as u32
    } else {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substeps_keep_the_step_times_the_mode_at_the_limit() {
        assert_eq!(substeps_for(0.01, 30.0), 1);
        assert_eq!(substeps_for(0.01, 34.9), 1);
        assert_eq!(substeps_for(0.01, 35.1), 2);
        assert_eq!(substeps_for(0.01, 1e4), 286);
        assert_eq!(substeps_for(0.01, f64::NAN), 1);
        assert_eq!(substeps_for(0.01, f64::INFINITY), 1);
        assert_eq!(substeps_for(0.01, 1e12), 1024);
    }
}
