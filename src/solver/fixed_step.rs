//! Classical 4th-order Runge-Kutta at a fixed step: the real-time loop's integrator.
//! Four right-hand-side evaluations per step, no allocation, no error control.

use super::OdeSystem;

/// Fixed-step RK4. Holds only its step size and scratch space, so one value can be kept on the
/// real-time thread and reused for every step.
#[derive(Debug, Clone, Copy)]
pub struct Rk4<const N: usize> {
    h: f64,
    evaluations: u64,
}

impl<const N: usize> Rk4<N> {
    pub fn new(h: f64) -> Self {
        Self { h, evaluations: 0 }
    }

    pub fn h(&self) -> f64 {
        self.h
    }

    /// Right-hand-side evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Advances `y` from `t` to `t + h` in place.
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: &mut [f64; N]) {
        let h = self.h;
        let mut k1 = [0.0; N];
        let mut k2 = [0.0; N];
        let mut k3 = [0.0; N];
        let mut k4 = [0.0; N];
        let mut yt = [0.0; N];
        sys.rhs(t, y, &mut k1);
        for i in 0..N {
            yt[i] = y[i] + 0.5 * h * k1[i];
        }
        sys.rhs(t + 0.5 * h, &yt, &mut k2);
        for i in 0..N {
            yt[i] = y[i] + 0.5 * h * k2[i];
        }
        sys.rhs(t + 0.5 * h, &yt, &mut k3);
        for i in 0..N {
            yt[i] = y[i] + h * k3[i];
        }
        sys.rhs(t + h, &yt, &mut k4);
        for i in 0..N {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.evaluations += 4;
    }
}
