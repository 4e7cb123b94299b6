//! Right-hand sides with a switch: f is smooth on either side of a surface g(y) = 0 and jumps
//! across it (a sign in the physics, as the wing's lift direction at ω_z = 0). An integrator that
//! meets the jump blind takes a first-order step over it and rejects steps until one is small
//! enough; one that knows the surface locates the crossing, ends the step there and restarts on
//! the new branch ([`crate::solver::Dopri5::step_switched`]).

/// Which branch of a [`SwitchedSystem`]'s right-hand side a step is taken on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branch {
    /// The system's own switch, decided at each evaluation from the state (regularised or
    /// exact): for the start, and for motion that slides along the surface.
    Blended,
    /// As if g < 0, continued past g = 0.
    Below,
    /// As if g > 0, continued past g = 0.
    Above,
}

impl Branch {
    /// +1 above, −1 below, 0 blended: g's sign on this branch.
    pub fn sign(self) -> f64 {
        match self {
            Self::Above => 1.0,
            Self::Below => -1.0,
            Self::Blended => 0.0,
        }
    }

    /// The branch across the surface.
    pub fn other(self) -> Self {
        match self {
            Self::Above => Self::Below,
            Self::Below => Self::Above,
            Self::Blended => Self::Blended,
        }
    }
}

/// A system whose right-hand side switches branch where one state component, g = y[`SWITCH`],
/// changes sign.
pub trait SwitchedSystem<const N: usize> {
    /// The index of the component whose sign selects the branch.
    const SWITCH: usize;

    /// What the evaluations of one step may share, computed once at its start (e.g. sines and
    /// cosines there, carried to each stage by series).
    type Anchor: Copy;

    /// The anchor at a step's start (t, y).
    fn anchor(&self, t: f64, y: &[f64; N]) -> Self::Anchor;

    /// Writes f(t, y) on `branch` into `dy`, for (t, y) within one step of `anchor`'s point;
    /// the result must not depend on the anchor beyond rounding. `Above` and `Below` must be
    /// smooth continuations of their side past g = 0 (a step that crosses is located on them);
    /// `Blended` is the system's own switch.
    fn rhs_on(
        &self,
        branch: Branch,
        anchor: &Self::Anchor,
        t: f64,
        y: &[f64; N],
        dy: &mut [f64; N],
    );

    /// The half-width of the band around g = 0 inside which `Blended` differs from the
    /// branches (0 for an exact switch).
    fn band(&self, y: &[f64; N]) -> f64;

    /// Whether a crossing at `y` (on the surface), reached at rate `before` = ġ on the old
    /// branch and left at `after` on the new one (both moving away from the old side), may be
    /// taken as an exact switch: whether the band would change the crossing by less than the
    /// system cares about. Where it would not, the integrator goes back to where the step
    /// entered the band and crosses it on `Blended`.
    fn crosses_cleanly(&self, y: &[f64; N], before: f64, after: f64) -> bool {
        let _ = (y, before, after);
        true
    }

    /// The width, in g, over which `Blended` turns from one branch to the other at `y` (δW for a
    /// switch regularised as tanh(g / δW)); 0 for an exact switch. Steps on `Blended` are held
    /// to a fraction of it near g = 0 ([`crate::solver::Dopri5`]'s transition core), so that no
    /// step jumps the turn with its stages on either side of it, where the error estimate does
    /// not see the jump.
    fn transition_width(&self, y: &[f64; N]) -> f64 {
        let _ = y;
        0.0
    }

    /// The branch that `Blended` equals exactly at `y` (outside the band), or None.
    fn settled(&self, y: &[f64; N]) -> Option<Branch> {
        let g = y[Self::SWITCH];
        let b = self.band(y);
        if g > b {
            Some(Branch::Above)
        } else if g < -b {
            Some(Branch::Below)
        } else {
            None
        }
    }
}
