//! Adaptive Dormand-Prince 5(4) with FSAL and Hairer's 4th-order dense output.
//!
//! Coefficients: Dormand & Prince (1980); dense output and step-size selection follow Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, §II.4-II.6 (`DOPRI5`). This is the method of MATLAB's
//! `ode45`, which the thesis used (§3.1).
//!
//! On a [`SwitchedSystem`] ([`Dopri5::step_switched`]) every step is taken on one branch. A
//! trial whose switching component changes sign (at its end, or inside it on the dense output)
//! is not judged by its error estimate, which the jump would spoil: the crossing is located on
//! the trial's interpolant of that component, and the step is redone to end there; the end is
//! then placed on the surface on that (smooth) step's own interpolant, and the integration
//! restarts on the other branch with a fresh first stage. Where the other branch points back at
//! the surface (both sides push the state onto it: sliding) the system's own switch takes over
//! until the state leaves the surface's neighbourhood.

use super::OdeSystem;
use super::switch::{Branch, SwitchedSystem};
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
    /// Attempts thrown away: by the error estimate, or because they crossed a switch (then
    /// redone to end at it).
    pub rejected: u64,
    pub evaluations: u64,
    /// Switches located and restarted from ([`Dopri5::step_switched`]).
    pub switches: u64,
    /// Of those, the ones where the motion slides on the surface (the system's own switch
    /// took over).
    pub slides: u64,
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

/// The fraction of the switch's band a step on the system's own switch may cross.
const BAND_STEP: f64 = 0.1;
/// Crossings located per call of [`Dopri5::step_switched`] before the step is taken as it comes.
const MAX_CUTS: u32 = 4;
/// A redone step whose end falls short of the surface by at most this fraction of its length is
/// moved onto it by a first-order Taylor step (its error is the square of that, negligible).
const TAYLOR_REACH: f64 = 1e-6;
/// A crossing inside the last this fraction of a redone step is placed on that step's own
/// interpolant rather than by another redo.
const END_ZONE: f64 = 1e-3;

/// The core of a switch's transition: |g| < this many transition widths (tanh 6 = 1 − 1.2e-5;
/// beyond it the turn is smooth on the scale of a step and the error estimate sees it).
const CORE: f64 = 6.0;
/// How far, in transition widths, a step on the system's own switch may move g inside the core.
const CORE_STRIDE: f64 = 2.0;

/// The stages of one attempted step.
struct Trial<const N: usize> {
    /// k2 … k7 (k1 is the integrator's own).
    k: [[f64; N]; 6],
    y5: [f64; N],
}

/// The right-hand side as the step loop sees it: a plain system ignores the branch and has no
/// anchor.
trait Field<const N: usize> {
    type Anchor: Copy;
    fn anchor(&self, t: f64, y: &[f64; N]) -> Self::Anchor;
    fn eval(&self, branch: Branch, a: &Self::Anchor, t: f64, y: &[f64; N], dy: &mut [f64; N]);
    fn switch(&self) -> Option<usize>;
    fn settled(&self, y: &[f64; N]) -> Option<Branch>;
    fn band(&self, y: &[f64; N]) -> f64;
    fn crosses_cleanly(&self, y: &[f64; N], before: f64, after: f64) -> bool;
    fn transition_width(&self, y: &[f64; N]) -> f64;
}

struct Plain<'a, S>(&'a S);

impl<const N: usize, S: OdeSystem<N>> Field<N> for Plain<'_, S> {
    type Anchor = ();
    fn anchor(&self, _: f64, _: &[f64; N]) {}
    #[inline]
    fn eval(&self, _: Branch, _: &(), t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.0.rhs(t, y, dy)
    }
    fn switch(&self) -> Option<usize> {
        None
    }
    fn settled(&self, _: &[f64; N]) -> Option<Branch> {
        None
    }
    fn band(&self, _: &[f64; N]) -> f64 {
        0.0
    }
    fn crosses_cleanly(&self, _: &[f64; N], _: f64, _: f64) -> bool {
        true
    }
    fn transition_width(&self, _: &[f64; N]) -> f64 {
        0.0
    }
}

struct Switched<'a, S>(&'a S);

impl<const N: usize, S: SwitchedSystem<N>> Field<N> for Switched<'_, S> {
    type Anchor = S::Anchor;
    #[inline]
    fn anchor(&self, t: f64, y: &[f64; N]) -> S::Anchor {
        self.0.anchor(t, y)
    }
    #[inline]
    fn eval(&self, branch: Branch, a: &S::Anchor, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.0.rhs_on(branch, a, t, y, dy)
    }
    fn switch(&self) -> Option<usize> {
        Some(S::SWITCH)
    }
    fn settled(&self, y: &[f64; N]) -> Option<Branch> {
        self.0.settled(y)
    }
    fn band(&self, y: &[f64; N]) -> f64 {
        self.0.band(y)
    }
    fn crosses_cleanly(&self, y: &[f64; N], before: f64, after: f64) -> bool {
        self.0.crosses_cleanly(y, before, after)
    }
    fn transition_width(&self, y: &[f64; N]) -> f64 {
        self.0.transition_width(y)
    }
}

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
    /// The branch the steps are taken on ([`Self::step_switched`]; `Blended` otherwise).
    branch: Branch,
    /// The controller's step when the steps entered a transition's core, to resume with on
    /// leaving it (the core's small steps say nothing about the steps outside).
    before_core: Option<f64>,
}

impl<const N: usize> Dopri5<N> {
    /// Starts at `(t0, y0)`, evaluating the right-hand side once (twice more if it chooses `h0`).
    pub fn new<S: OdeSystem<N>>(sys: &S, t0: f64, y0: [f64; N], opts: Dopri5Options) -> Self {
        Self::start(&Plain(sys), t0, y0, opts)
    }

    /// [`Self::new`] for a switched system: the first branch is the one the system's own switch
    /// has settled on at `y0` (`Blended` if none yet); advance with [`Self::step_switched`].
    pub fn new_switched<S: SwitchedSystem<N>>(
        sys: &S,
        t0: f64,
        y0: [f64; N],
        opts: Dopri5Options,
    ) -> Self {
        Self::start(&Switched(sys), t0, y0, opts)
    }

    fn start<F: Field<N>>(f: &F, t0: f64, y0: [f64; N], opts: Dopri5Options) -> Self {
        let mut k1 = [0.0; N];
        let branch = f.settled(&y0).unwrap_or(Branch::Blended);
        f.eval(branch, &f.anchor(t0, &y0), t0, &y0, &mut k1);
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
            branch,
            before_core: None,
        };
        if s.h <= 0.0 {
            s.h = s.initial_step(f);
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
    fn initial_step<F: Field<N>>(&mut self, f: &F) -> f64 {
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
        f.eval(
            self.branch,
            &f.anchor(self.t, &self.y),
            self.t + h0,
            &y1,
            &mut f1,
        );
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

    /// The six stages of a step of `h` from the current point ending at `t_new`, on the
    /// current branch.
    fn attempt<F: Field<N>>(
        &mut self,
        f: &F,
        a: &F::Anchor,
        h: f64,
        t_new: f64,
        tr: &mut Trial<N>,
    ) {
        let (t, y, k1, b) = (self.t, &self.y, &self.k1, self.branch);
        let mut yt = [0.0; N];
        let [k2, k3, k4, k5, k6, k7] = &mut tr.k;
        for i in 0..N {
            yt[i] = y[i] + h * A21 * k1[i];
        }
        f.eval(b, a, t + C2 * h, &yt, k2);
        for i in 0..N {
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        f.eval(b, a, t + C3 * h, &yt, k3);
        for i in 0..N {
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        f.eval(b, a, t + C4 * h, &yt, k4);
        for i in 0..N {
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        f.eval(b, a, t + C5 * h, &yt, k5);
        for i in 0..N {
            yt[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        f.eval(b, a, t_new, &yt, k6);
        for i in 0..N {
            tr.y5[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        f.eval(b, a, t_new, &tr.y5, k7);
        self.stats.evaluations += 6;
    }

    /// The error estimate of a trial (scaled RMS), None if the trial is not finite.
    fn error(&self, h: f64, tr: &Trial<N>) -> Option<f64> {
        let (y, k1) = (&self.y, &self.k1);
        let [_, k3, k4, k5, k6, k7] = &tr.k;
        let mut err = 0.0;
        let mut finite = true;
        for i in 0..N {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = self.scale(y[i], tr.y5[i]);
            err += (e / sk).powi(2);
            finite &= tr.y5[i].is_finite() && k7[i].is_finite();
        }
        let err = (err / N as f64).sqrt();
        (finite && err.is_finite()).then_some(err)
    }

    /// The dense-output coefficients of component `i` of a trial of `h`.
    fn dense(&self, h: f64, tr: &Trial<N>, i: usize) -> [f64; 5] {
        let (y, k1) = (&self.y, &self.k1);
        let [_, k3, k4, k5, k6, k7] = &tr.k;
        let ydiff = tr.y5[i] - y[i];
        let bspl = h * k1[i] - ydiff;
        [
            y[i],
            ydiff,
            bspl,
            ydiff - h * k7[i] - bspl,
            h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]),
        ]
    }

    /// Makes a trial the current step.
    fn accept(&mut self, h: f64, t_new: f64, tr: &Trial<N>) {
        for i in 0..N {
            let c = self.dense(h, tr, i);
            for (j, cj) in c.into_iter().enumerate() {
                self.cont[j][i] = cj;
            }
        }
        self.t_prev = self.t;
        self.h_prev = t_new - self.t;
        self.t = t_new;
        self.y = tr.y5;
        self.k1 = tr.k[5];
        self.stats.accepted += 1;
    }

    /// Takes one accepted step, never past `t_end`. Rejected attempts are retried inside.
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> Result<(), SolverError> {
        self.advance(&Plain(sys), t_end)
    }

    /// [`Self::step`] on a switched system: the step ends early where it meets the switching
    /// surface, and the next starts on the other branch (see the module documentation).
    pub fn step_switched<S: SwitchedSystem<N>>(
        &mut self,
        sys: &S,
        t_end: f64,
    ) -> Result<(), SolverError> {
        self.advance(&Switched(sys), t_end)
    }

    fn advance<F: Field<N>>(&mut self, f: &F, t_end: f64) -> Result<(), SolverError> {
        let mut tr = Trial {
            k: [[0.0; N]; 6],
            y5: [0.0; N],
        };
        // A located crossing: the step to retry, and how many were located in this call.
        let mut cut: Option<f64> = None;
        let mut cuts = 0u32;
        // The controller's step when a crossing was found (the redone step's own is no guide).
        let mut resume = self.h;
        let anchor = f.anchor(self.t, &self.y);
        if let (Some(k), Branch::Above | Branch::Below) = (f.switch(), self.branch)
            && self.branch.sign() * self.y[k] < 0.0
        {
            // A crossing that could not be located (see MAX_CUTS) was stepped over.
            self.switch_branch(f, &anchor, false);
        }
        loop {
            let steps = self.stats.accepted + self.stats.rejected;
            if steps >= self.opts.max_steps {
                return Err(SolverError::TooManySteps {
                    t: self.t,
                    max_steps: self.opts.max_steps,
                });
            }
            let h_min = self.opts.h_min_rel * (self.t.abs() + 1.0);
            let remaining = t_end - self.t;
            let (h, last) = match cut {
                Some(hc) => (hc, false),
                None => {
                    let core = self.core_step(f);
                    if core < self.h && self.before_core.is_none() {
                        self.before_core = Some(self.h);
                    }
                    let h = self.h.min(self.h_max()).min(self.band_step(f)).min(core);
                    let last = h >= remaining * (1.0 - 1e-12);
                    if !last && h < h_min {
                        return Err(SolverError::StepSizeTooSmall {
                            t: self.t,
                            h,
                            h_min,
                        });
                    }
                    if last { (remaining, true) } else { (h, false) }
                }
            };
            let t = self.t;
            let t_new = if last { t_end } else { t + h };
            self.attempt(f, &anchor, h, t_new, &mut tr);
            let Some(err) = self.error(h, &tr) else {
                // Shrink hard and retry; a state that stays non-finite ends in StepSizeTooSmall.
                self.stats.rejected += 1;
                if h <= h_min {
                    return Err(SolverError::NonFinite { t });
                }
                cut = None;
                self.h = h * 0.1;
                self.reject_last = true;
                continue;
            };
            if cut.is_none()
                && let Some(s) = self.core_overrun(f, h, &tr)
            {
                // Redone to end where it met the core, or in a shorter stride through it.
                self.stats.rejected += 1;
                self.h = s * h;
                continue;
            }
            if let (Some(k), Branch::Above | Branch::Below) = (f.switch(), self.branch) {
                let sigma = self.branch.sign();
                let p = self.dense(h, &tr, k);
                if let Some(s) = first_crossing(&p, sigma) {
                    let placeable = cut.is_some() && s > 1.0 - END_ZONE;
                    if !placeable && cuts < MAX_CUTS {
                        if cut.is_none() {
                            resume = self.h.min(self.h_max());
                        }
                        self.stats.rejected += 1;
                        cuts += 1;
                        if s * h < h_min {
                            // The surface is where the step starts (the last step, already
                            // handed out, is not gone back on): switch here.
                            self.switch_branch(f, &anchor, false);
                            cut = None;
                        } else {
                            cut = Some(s * h);
                        }
                        continue;
                    }
                }
            }
            if err <= 1.0 {
                self.accept(h, t_new, &tr);
                if cut.is_some() {
                    self.h = resume;
                    self.reject_last = false;
                    self.place_on_surface(f);
                    return Ok(());
                }
                let mut fac = 0.9 * inverse_fifth_root(err.max(1e-10));
                fac = fac.clamp(0.2, 10.0);
                if self.reject_last {
                    fac = fac.min(1.0);
                }
                self.reject_last = false;
                // Keep the proposed step for the next call even if this one was cut at t_end.
                let base = if last { self.h.max(h) } else { h };
                self.h = (base * fac).min(self.h_max());
                if let Some(before) = self.before_core
                    && self.core_step(f).is_infinite()
                {
                    self.h = self.h.max(before);
                    self.before_core = None;
                }
                if self.branch == Branch::Blended
                    && let Some(b) = f.settled(&self.y)
                {
                    // The system's switch equals this branch here: the first stage stands.
                    self.branch = b;
                }
                return Ok(());
            }
            self.stats.rejected += 1;
            self.reject_last = true;
            cut = None;
            self.h = h * (0.9 * inverse_fifth_root(err)).max(0.2);
        }
    }

    /// Inside the switch's band on the system's own switch, a step may cross at most
    /// [`BAND_STEP`] of the band at the present rate, so that no step jumps the band's
    /// transition unseen.
    fn band_step<F: Field<N>>(&self, f: &F) -> f64 {
        let Some(k) = f.switch() else {
            return f64::INFINITY;
        };
        if self.branch != Branch::Blended {
            return f64::INFINITY;
        }
        let b = f.band(&self.y);
        let rate = self.k1[k].abs();
        let inside = b > 0.0 && self.y[k].abs() <= b && rate > 0.0;
        if inside {
            BAND_STEP * b / rate
        } else {
            f64::INFINITY
        }
    }

    /// On the system's own switch, near its transition (see [`SwitchedSystem::transition_width`]):
    /// the longest step that moves g, at its present rate, no further than [`CORE_STRIDE`]
    /// widths into the core |g| < [`CORE`] widths (or, inside it, [`CORE_STRIDE`] widths);
    /// infinite outside the core and moving away from it, or anywhere on a branch.
    fn core_step<F: Field<N>>(&self, f: &F) -> f64 {
        let Some(k) = f.switch() else {
            return f64::INFINITY;
        };
        let w = f.transition_width(&self.y);
        if self.branch != Branch::Blended || w.is_nan() || w <= 0.0 {
            return f64::INFINITY;
        }
        let (x, rate) = (self.y[k] / w, self.k1[k] / w);
        let inward = x * rate < 0.0;
        if rate == 0.0 || (x.abs() >= CORE && !inward) {
            return f64::INFINITY;
        }
        let approach = if inward {
            (x.abs() - CORE).max(0.0)
        } else {
            0.0
        };
        (approach + CORE_STRIDE) / rate.abs()
    }

    /// Whether a trial on the system's own switch strode through the transition's core further
    /// than [`CORE_STRIDE`] allows (by half again: the rate is taken at the start), judged on
    /// its interpolant of g at quarter steps: then the fraction of the trial to redo, ending
    /// where it entered the core if it started outside it.
    fn core_overrun<F: Field<N>>(&self, f: &F, h: f64, tr: &Trial<N>) -> Option<f64> {
        let k = f.switch()?;
        let w = f.transition_width(&self.y);
        if self.branch != Branch::Blended || w.is_nan() || w <= 0.0 {
            return None;
        }
        let p = self.dense(h, tr, k);
        let x0 = self.y[k] / w;
        let (mut lo, mut hi) = (x0, x0);
        let mut deep_at = None;
        for s in [0.25, 0.5, 0.75, 1.0] {
            let x = quartic(p, s) / w;
            lo = lo.min(x);
            hi = hi.max(x);
            let stride = hi.min(CORE) - lo.max(-CORE);
            if stride > 1.5 * CORE_STRIDE {
                deep_at = Some(s);
                break;
            }
        }
        let s_deep = deep_at?;
        if x0.abs() < CORE {
            return Some((CORE_STRIDE / (hi - lo)).clamp(0.05, 0.5) * s_deep);
        }
        // From outside: the entry, |g| = CORE w on the side it started.
        let sigma = x0.signum();
        let edge = [p[0] - sigma * CORE * w, p[1], p[2], p[3], p[4]];
        let s = root_in(&edge, sigma, 0.0, s_deep).unwrap_or(0.5 * s_deep);
        Some(s.max(1e-3))
    }

    /// After a redone step that ends at or next to the switching surface: moves its end onto
    /// the surface and switches branch; an end that is still short of it is left as it is (the
    /// next step crosses and is redone again).
    fn place_on_surface<F: Field<N>>(&mut self, f: &F) {
        let Some(k) = f.switch() else { return };
        let sigma = self.branch.sign();
        let g = self.y[k];
        if sigma * g <= 0.0 {
            // At or past the surface: the root on this step's own interpolant.
            let p: [f64; 5] = std::array::from_fn(|j| self.cont[j][k]);
            let s = root_in(&p, sigma, 0.0, 1.0).unwrap_or(1.0);
            let t_star = self.t_prev + s * self.h_prev;
            let mut y = [0.0; N];
            self.interpolate(t_star, &mut y);
            self.t = t_star;
            self.y = y;
        } else {
            let dt = -g / self.k1[k];
            if !(dt > 0.0 && dt <= TAYLOR_REACH * self.h_prev) {
                return;
            }
            for i in 0..N {
                self.y[i] += dt * self.k1[i];
            }
            self.t += dt;
        }
        self.y[k] = 0.0;
        let anchor = f.anchor(self.t, &self.y);
        self.switch_branch(f, &anchor, true);
    }

    /// Restarts on the other branch at the current point (on the surface). Where the other
    /// branch points back at the surface (sliding), or the system's band would move this
    /// crossing ([`SwitchedSystem::crosses_cleanly`]), it goes back instead to where the last
    /// step entered the band, and goes on from there on the system's own switch.
    fn switch_branch<F: Field<N>>(&mut self, f: &F, a: &F::Anchor, may_go_back: bool) {
        let Some(k) = f.switch() else { return };
        let next = self.branch.other();
        let mut dy = [0.0; N];
        f.eval(next, a, self.t, &self.y, &mut dy);
        self.stats.evaluations += 1;
        self.stats.switches += 1;
        let (before, after) = (self.k1[k], dy[k]);
        if after * next.sign() > 0.0 && f.crosses_cleanly(&self.y, before, after) {
            self.branch = next;
            self.k1 = dy;
            return;
        }
        self.stats.slides += 1;
        if may_go_back {
            self.back_to_band_edge(f, k);
        }
        self.branch = Branch::Blended;
        let a = f.anchor(self.t, &self.y);
        f.eval(Branch::Blended, &a, self.t, &self.y, &mut self.k1);
        self.stats.evaluations += 1;
    }

    /// Moves the current point back along the last step's dense output to where it entered
    /// the switch's band, σg = band (to the step's start if it began inside it).
    fn back_to_band_edge<F: Field<N>>(&mut self, f: &F, k: usize) {
        if self.h_prev == 0.0 || self.branch == Branch::Blended {
            return;
        }
        let sigma = self.branch.sign();
        let mut y = [0.0; N];
        let outside = |me: &Self, t: f64, y: &mut [f64; N]| {
            me.interpolate(t, y);
            sigma * y[k] - f.band(y)
        };
        let (mut a, mut b) = (self.t_prev, self.t);
        if outside(self, a, &mut y) <= 0.0 {
            b = a;
        } else {
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if !(m > a && m < b) {
                    break;
                }
                if outside(self, m, &mut y) > 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
        }
        self.interpolate(b, &mut y);
        self.t = b;
        self.y = y;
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
    /// The branch the next step is taken on.
    pub fn branch(&self) -> Branch {
        self.branch
    }

    /// Dense output at `t` in `[t_prev, t]` (4th order, continuous across steps).
    pub fn interpolate(&self, t: f64, out: &mut [f64; N]) {
        if self.h_prev == 0.0 {
            *out = self.y;
            return;
        }
        let s = (t - self.t_prev) / self.h_prev;
        let c = &self.cont;
        for i in 0..N {
            out[i] = quartic([c[0][i], c[1][i], c[2][i], c[3][i], c[4][i]], s);
        }
    }
}

/// x^(−1/5) for x > 0 (the step-size controller's factor) to 1e-14: an estimate from the
/// bits (within 8 %) refined by Newton's iteration for y⁻⁵ = x; `powf` cost a twentieth of
/// the wing's integration.
#[inline]
fn inverse_fifth_root(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x.powf(-0.2);
    }
    // bits(y) ≈ (6/5) bits(1) − bits(x) / 5: within 10 % of the root.
    let one = 1.0f64.to_bits();
    let mut y = f64::from_bits(one + (one / 5) - x.to_bits() / 5);
    for _ in 0..5 {
        let y2 = y * y;
        y *= 1.2 - 0.2 * x * (y2 * y2 * y);
    }
    y
}

/// Hairer's dense-output polynomial at s ∈ [0, 1].
#[inline]
fn quartic(c: [f64; 5], s: f64) -> f64 {
    let s1 = 1.0 - s;
    c[0] + s * (c[1] + s1 * (c[2] + s * (c[3] + s1 * c[4])))
}

/// Where the interpolant `p` of the switching component first leaves the side of sign `sigma`
/// inside the step (s ∈ (0, 1]), or None. It is looked at on a grid of quarters, so a dip
/// across and back within a quarter of a step goes unseen.
fn first_crossing(p: &[f64; 5], sigma: f64) -> Option<f64> {
    if sigma * p[0] < 0.0 {
        return None;
    }
    let mut a = 0.0;
    for s in [0.25, 0.5, 0.75, 1.0] {
        if sigma * quartic(*p, s) < 0.0 {
            return root_in(p, sigma, a, s);
        }
        a = s;
    }
    None
}

/// The root of `p` in [a, b], where σp(a) ≥ 0 > σp(b) (or ≤ 0 at b), by the Illinois variant of
/// regula falsi.
fn root_in(p: &[f64; 5], sigma: f64, mut a: f64, mut b: f64) -> Option<f64> {
    let (mut fa, mut fb) = (sigma * quartic(*p, a), sigma * quartic(*p, b));
    if fa < 0.0 || fb > 0.0 {
        return None;
    }
    if fb == 0.0 {
        return Some(b);
    }
    let mut side = 0;
    for _ in 0..60 {
        let m = if fa - fb != 0.0 {
            (a * fb - b * fa) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        if !(m > a && m < b) || b - a < 1e-15 {
            break;
        }
        let fm = sigma * quartic(*p, m);
        if fm < 0.0 {
            b = m;
            fb = fm;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else if fm > 0.0 {
            a = m;
            fa = fm;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            return Some(m);
        }
    }
    // The end on the far side: a step to it has crossed, or just reached, the surface.
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fifth_root_is_powf_to_1e_14() {
        let mut x: f64 = 1e-300;
        while x < 1e300 {
            for m in [1.0, 1.37, 2.9, 7.77] {
                let v = x * m;
                let want = v.powf(-0.2);
                assert!((inverse_fifth_root(v) / want - 1.0).abs() < 1e-14, "{v:e}");
            }
            x *= 10.0;
        }
        assert!(inverse_fifth_root(f64::INFINITY) == 0.0);
        assert!(inverse_fifth_root(0.0).is_infinite());
    }
}
