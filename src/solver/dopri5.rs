//! Adaptive Dormand-Prince 5(4) with FSAL and Hairer's 4th-order dense output.
//!
//! Coefficients: Dormand & Prince (1980); dense output and step-size selection follow Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, §II.4-II.6 (`DOPRI5`). This is the method of MATLAB's
//! `ode45`, which the thesis used (§3.1).

use super::OdeSystem;
use thiserror::Error;

/// Why an integration stopped before its end time.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    #[error("step size {h:e} fell below the minimum {h_min:e} at t = {t}")]
    StepSizeTooSmall { t: f64, h: f64, h_min: f64 },
    #[error("step budget of {max_steps} steps used up at t = {t}")]
    TooManySteps { t: f64, max_steps: u64 },
    #[error("state became non-finite at t = {t}")]
    NonFinite { t: f64 },
}

/// Tolerances and limits of the adaptive solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step (0 or infinity: no limit).
    pub h_max: f64,
    /// Smallest step relative to |t| + 1 before giving up.
    pub h_min_rel: f64,
    /// Step budget (accepted + rejected) for one integration.
    pub max_steps: u64,
    /// First step; 0 lets the solver choose (Hairer's `hinit`).
    pub h_init: f64,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_max: 0.0,
            h_min_rel: 1e-12,
            max_steps: 1_000_000,
            h_init: 0.0,
        }
    }
}

/// Work done so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The integrator's state between steps. Advance with [`Dopri5::step`]; after each accepted step
/// [`Dopri5::interpolate`] evaluates the dense output anywhere in `[t_prev, t]`.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    opts: Dopri5Options,
    t: f64,
    y: [f64; N],
    /// f(t, y): first stage of the next step (FSAL).
    k1: [f64; N],
    h: f64,
    t_prev: f64,
    h_prev: f64,
    cont: [[f64; N]; 5],
    stats: SolverStats,
    reject_last: bool,
}

impl<const N: usize> Dopri5<N> {
    /// Starts at `(t0, y0)`, evaluating the right-hand side once (twice more if it chooses `h0`).
    pub fn new<S: OdeSystem<N>>(sys: &S, t0: f64, y0: [f64; N], opts: Dopri5Options) -> Self {
        let mut k1 = [0.0; N];
        sys.rhs(t0, &y0, &mut k1);
        let mut s = Self {
            opts,
            t: t0,
            y: y0,
            k1,
            h: opts.h_init,
            t_prev: t0,
            h_prev: 0.0,
            cont: [y0; 5],
            stats: SolverStats {
                evaluations: 1,
                ..Default::default()
            },
            reject_last: false,
        };
        if s.h <= 0.0 {
            s.h = s.initial_step(sys);
        }
        s
    }

    fn h_max(&self) -> f64 {
        if self.opts.h_max > 0.0 {
            self.opts.h_max
        } else {
            f64::INFINITY
        }
    }

    fn scale(&self, a: f64, b: f64) -> f64 {
        self.opts.atol + self.opts.rtol * a.abs().max(b.abs())
    }

    /// Hairer's `hinit`: a first step from the size of y, f and an estimate of y''.
    fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S) -> f64 {
        let (mut d0, mut d1) = (0.0, 0.0);
        for i in 0..N {
            let sk = self.scale(self.y[i], self.y[i]);
            d0 += (self.y[i] / sk).powi(2);
            d1 += (self.k1[i] / sk).powi(2);
        }
        let (d0, d1) = ((d0 / N as f64).sqrt(), (d1 / N as f64).sqrt());
        let h0 = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(self.h_max());
        let mut y1 = [0.0; N];
        for ((y1, y), k1) in y1.iter_mut().zip(&self.y).zip(&self.k1) {
            *y1 = y + h0 * k1;
        }
        let mut f1 = [0.0; N];
        sys.rhs(self.t + h0, &y1, &mut f1);
        self.stats.evaluations += 1;
        let mut d2 = 0.0;
        for ((f1, y), k1) in f1.iter().zip(&self.y).zip(&self.k1) {
            let sk = self.scale(*y, *y);
            d2 += ((f1 - k1) / sk).powi(2);
        }
        let d2 = (d2 / N as f64).sqrt() / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(0.2)
        };
        (100.0 * h0).min(h1).min(self.h_max())
    }

    /// Takes one accepted step, never past `t_end`. Rejected attempts are retried inside.
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> Result<(), SolverError> {
        let mut k2 = [0.0; N];
        let mut k3 = [0.0; N];
        let mut k4 = [0.0; N];
        let mut k5 = [0.0; N];
        let mut k6 = [0.0; N];
        let mut k7 = [0.0; N];
        let mut yt = [0.0; N];
        let mut y5 = [0.0; N];
        loop {
            let steps = self.stats.accepted + self.stats.rejected;
            if steps >= self.opts.max_steps {
                return Err(SolverError::TooManySteps {
                    t: self.t,
                    max_steps: self.opts.max_steps,
                });
            }
            let h_min = self.opts.h_min_rel * (self.t.abs() + 1.0);
            let mut h = self.h.min(self.h_max());
            let remaining = t_end - self.t;
            let last = h >= remaining * (1.0 - 1e-12);
            if last {
                h = remaining;
            } else if h < h_min {
                return Err(SolverError::StepSizeTooSmall {
                    t: self.t,
                    h,
                    h_min,
                });
            }
            let (t, y, k1) = (self.t, &self.y, &self.k1);
            for i in 0..N {
                yt[i] = y[i] + h * A21 * k1[i];
            }
            sys.rhs(t + C2 * h, &yt, &mut k2);
            for i in 0..N {
                yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            sys.rhs(t + C3 * h, &yt, &mut k3);
            for i in 0..N {
                yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            sys.rhs(t + C4 * h, &yt, &mut k4);
            for i in 0..N {
                yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            sys.rhs(t + C5 * h, &yt, &mut k5);
            for i in 0..N {
                yt[i] = y[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let t_new = if last { t_end } else { t + h };
            sys.rhs(t_new, &yt, &mut k6);
            for i in 0..N {
                y5[i] = y[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            sys.rhs(t_new, &y5, &mut k7);
            self.stats.evaluations += 6;

            let mut err = 0.0;
            let mut finite = true;
            for i in 0..N {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sk = self.scale(y[i], y5[i]);
                err += (e / sk).powi(2);
                finite &= y5[i].is_finite() && k7[i].is_finite();
            }
            let err = (err / N as f64).sqrt();
            if !finite || !err.is_finite() {
                // Shrink hard and retry; a state that stays non-finite ends in StepSizeTooSmall.
                self.stats.rejected += 1;
                if h <= h_min {
                    return Err(SolverError::NonFinite { t });
                }
                self.h = h * 0.1;
                self.reject_last = true;
                continue;
            }
            if err <= 1.0 {
                // Dense output coefficients for [t, t_new].
                for i in 0..N {
                    let ydiff = y5[i] - y[i];
                    let bspl = h * k1[i] - ydiff;
                    self.cont[0][i] = y[i];
                    self.cont[1][i] = ydiff;
                    self.cont[2][i] = bspl;
                    self.cont[3][i] = ydiff - h * k7[i] - bspl;
                    self.cont[4][i] = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                }
                self.t_prev = t;
                self.h_prev = t_new - t;
                self.t = t_new;
                self.y = y5;
                self.k1 = k7;
                self.stats.accepted += 1;
                let mut fac = 0.9 * err.max(1e-10).powf(-0.2);
                fac = fac.clamp(0.2, 10.0);
                if self.reject_last {
                    fac = fac.min(1.0);
                }
                self.reject_last = false;
                // Keep the proposed step for the next call even if this one was cut at t_end.
                let base = if last { self.h.max(h) } else { h };
                self.h = (base * fac).min(self.h_max());
                return Ok(());
            }
            self.stats.rejected += 1;
            self.reject_last = true;
            self.h = h * (0.9 * err.powf(-0.2)).max(0.2);
        }
    }

    /// Changes the tolerances from the next step on (the step-size controller adapts).
    pub fn set_tolerances(&mut self, rtol: f64, atol: f64) {
        self.opts.rtol = rtol;
        self.opts.atol = atol;
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Start of the last accepted step.
    pub fn t_prev(&self) -> f64 {
        self.t_prev
    }
    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }
    /// f(t, y) at the current point.
    pub fn dy(&self) -> &[f64; N] {
        &self.k1
    }
    /// Work counters.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// Dense output at `t` in `[t_prev, t]` (4th order, continuous across steps).
    pub fn interpolate(&self, t: f64, out: &mut [f64; N]) {
        if self.h_prev == 0.0 {
            *out = self.y;
            return;
        }
        let s = (t - self.t_prev) / self.h_prev;
        let s1 = 1.0 - s;
        let c = &self.cont;
        for i in 0..N {
            out[i] = c[0][i] + s * (c[1][i] + s1 * (c[2][i] + s * (c[3][i] + s1 * c[4][i])));
        }
    }
}
