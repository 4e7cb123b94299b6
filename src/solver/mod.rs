//! ODE integrators. They know only "a state and its derivative": nothing here is about wings.
//!
//! - [`Dopri5`]: adaptive Dormand-Prince 5(4) with dense output (the method of MATLAB's `ode45`),
//!   used by the offline studies; with [`Dopri5::step_switched`] it also locates where a
//!   [`SwitchedSystem`]'s right-hand side switches branch and restarts there;
//! - [`Rk4`]: classical fixed-step Runge-Kutta 4, allocation-free, for the real-time loop.
//!
//! Both work on fixed-size arrays `[f64; N]`, so a step never allocates and never copies the state
//! into a container of the solver's own.

mod dopri5;
mod fixed_step;
mod switch;

pub use dopri5::{Dopri5, Dopri5Options, SolverError, SolverStats};
pub use fixed_step::Rk4;
pub use switch::{Branch, SwitchedSystem};

/// A first-order system `dy/dt = f(t, y)` with `N` states.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);
}

impl<const N: usize, F> OdeSystem<N> for F
where
    F: Fn(f64, &[f64; N], &mut [f64; N]),
{
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self(t, y, dy)
    }
}
