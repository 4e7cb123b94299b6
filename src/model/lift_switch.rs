//! The wing as a switched system: the translational lift changes side where ω_z changes sign
//! (2.41; docs/model.md §7). Each branch holds the lift on one side whatever the sign of ω_z,
//! so an adaptive integrator can step up to the switch on one branch, place it, and restart on
//! the other ([`crate::solver::Dopri5::step_switched`]); the blended right-hand side is the
//! model's own (regularised) switch, for the start from rest and for motion that slides along
//! ω_z = 0.
//!
//! A step's evaluations share its start's sines and cosines: those of θ and ψ are carried to
//! each stage by the angle-sum formulas with series ([`Trig::advanced`]), and the drive's phase
//! is rotated likewise, as the real-time stepper does; to rounding, the same numbers as
//! computing them afresh, for a fraction of the time.

use super::aero::LiftSide;
use super::dynamics::{State, WingModel, drive_phase};
use super::kinematics::{Trig, small_sin_cosm1};
use crate::solver::{Branch, SwitchedSystem};
use std::f64::consts::TAU;

/// The index of ω̂_z in the state (eq. 3.2).
pub(crate) const OMEGA_Z: usize = 5;

/// The wing on its own regularised switch throughout (the protocol's default): an integrator
/// never leaves [`Branch::Blended`] on it (its band is unbounded), and holds its steps near
/// ω_z = 0 to the switch's width δW ([`SwitchedSystem::transition_width`]), so that none jumps
/// the turn of the lift unseen (docs/model.md §7).
#[derive(Debug, Clone, Copy)]
pub struct Regularised<'a>(pub &'a WingModel);

impl SwitchedSystem<6> for Regularised<'_> {
    const SWITCH: usize = OMEGA_Z;
    type Anchor = StepStart;

    fn anchor(&self, t: f64, y: &State) -> StepStart {
        StepStart::at(t, y)
    }

    #[inline]
    fn rhs_on(&self, _: Branch, a: &StepStart, t: f64, y: &State, dy: &mut State) {
        a.evaluate(self.0, t, y, dy, LiftSide::FromState);
    }

    fn band(&self, _: &State) -> f64 {
        f64::INFINITY
    }

    fn transition_width(&self, y: &State) -> f64 {
        transition_width(self.0, y)
    }
}

/// The regularised switch's width in ω̂_z at the wing's state `y` (its first six components):
/// δW · |(ω̂_x, ω̂_z)|, shared by every system stepped on the regularised switch; 0 (no switch
/// to resolve) without aerodynamics, where nothing depends on ω_z's sign.
pub(crate) fn transition_width(model: &WingModel, y: &[f64]) -> f64 {
    if !model.params().options.aerodynamics {
        return 0.0;
    }
    model.aero().switch_width * (y[3] * y[3] + y[OMEGA_Z] * y[OMEGA_Z]).sqrt()
}

/// The largest shift of a crossing, relative to W, taken as an exact switch (see
/// `crosses_cleanly`): far below what the 1e-6 tolerance of the protocol resolves.
const CLEAN_SHIFT: f64 = 1e-8;

/// A step's start: its time, angles, their sines and cosines, and the drive's phase.
#[derive(Debug, Clone, Copy)]
pub struct StepStart {
    t: f64,
    theta: f64,
    psi: f64,
    trig: Trig,
    /// cos 2πt̂, sin 2πt̂.
    phase: (f64, f64),
}

impl StepStart {
    fn at(t: f64, y: &State) -> Self {
        let (s, c) = (TAU * t).sin_cos();
        Self {
            t,
            theta: y[1],
            psi: y[2],
            trig: Trig::new(y[1], y[2]),
            phase: (c, s),
        }
    }

    /// The wing's derivative at (t, y), a stage of the step starting here.
    #[inline]
    fn evaluate(&self, model: &WingModel, t: f64, y: &State, dy: &mut State, side: LiftSide) {
        let trig = self
            .trig
            .advanced(y[1] - self.theta, y[2] - self.psi, y[1], y[2]);
        let drive = match small_sin_cosm1(TAU * (t - self.t)) {
            Some((s, cm1)) => self.phase.0 + (self.phase.0 * cm1 - self.phase.1 * s),
            None => drive_phase(t),
        };
        model.rhs_on(drive, y, &trig, dy, side);
    }
}

impl SwitchedSystem<6> for WingModel {
    const SWITCH: usize = OMEGA_Z;
    type Anchor = StepStart;

    fn anchor(&self, t: f64, y: &State) -> StepStart {
        StepStart::at(t, y)
    }

    #[inline]
    fn rhs_on(&self, branch: Branch, a: &StepStart, t: f64, y: &State, dy: &mut State) {
        let side = match branch {
            Branch::Blended => LiftSide::FromState,
            Branch::Above => LiftSide::Positive,
            Branch::Below => LiftSide::Negative,
        };
        a.evaluate(self, t, y, dy, side);
    }

    /// Through the band the regularised switch moves the crossing by about ½ ln 2 · δW ·
    /// (Δω̇_z)² / |ω̇_z,before ω̇_z,after| (ω_z taken linear on either side: the time the blend
    /// gains on one side and loses on the other); exact where that is below 1e-8 of W.
    fn crosses_cleanly(&self, _y: &State, before: f64, after: f64) -> bool {
        let r = (before - after).powi(2) / (before * after).abs();
        0.5 * std::f64::consts::LN_2 * self.aero().switch_width * r <= CLEAN_SHIFT
    }

    fn band(&self, y: &State) -> f64 {
        self.aero().switch_band(y[3], y[OMEGA_Z])
    }
}
