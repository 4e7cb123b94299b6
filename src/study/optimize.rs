//! The hybrid optimisation of thesis chapter 4: a genetic algorithm on the penalised objective
//! f_ga (3.5) over the ranges of Table 4.1, then Nelder-Mead from the GA's best point on
//! f_NM = −PL (3.6) with the lower bounds by x = x_min + x̃² (3.19) and L ≥ 1 and the angle
//! limits as an infinite penalty (3.7-3.8, §4.3).
//!
//! Category A locks the deviation (k̂θ = 50000) and optimises (k̂φ, k̂ψ); category B optimises
//! (k̂φ, k̂ψ, k̂θ). Evaluations of the same point are computed once (the GA's mating pool holds
//! many copies); both counts are reported.

use super::genetic::{self, GaOptions, GaResult, Generation};
use super::neldermead::{self, NmIteration, NmOptions, NmResult};
use super::sweep::run_case;
use crate::analysis::{RunOptions, RunSummary};
use crate::model::{Coefficients, WingParameters};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;

/// The two problem categories of chapter 4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Category {
    /// Deviation locked by k̂θ = 50000; variables (k̂φ, k̂ψ).
    A,
    /// Deviation free; variables (k̂φ, k̂ψ, k̂θ).
    B,
}

/// k̂θ that locks the deviation in category A.
pub const LOCKED_K_THETA: f64 = 50000.0;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimizeOptions {
    pub category: Category,
    pub m_max: f64,
    /// Table 4.1 ranges, (min, max).
    pub k_phi: (f64, f64),
    pub k_psi: (f64, f64),
    pub k_theta: (f64, f64),
    /// χ of eq. 3.5.
    pub chi: f64,
    /// Max of |φ|, |ψ|, |θ| (Table 4.1: π/2).
    pub angle_limit: f64,
    pub ga: GaOptions,
    pub nm: NmOptions,
    pub run: RunOptions,
}

impl OptimizeOptions {
    pub fn new(category: Category, m_max: f64) -> Self {
        Self {
            category,
            m_max,
            k_phi: (20.0, 200.0),
            k_psi: (2.0, 50.0),
            k_theta: (30.0, 7000.0),
            chi: 2000.0,
            angle_limit: FRAC_PI_2,
            ga: GaOptions::default(),
            nm: NmOptions::default(),
            run: RunOptions::default(),
        }
    }

    fn bounds(&self) -> Vec<(f64, f64)> {
        match self.category {
            Category::A => vec![self.k_phi, self.k_psi],
            Category::B => vec![self.k_phi, self.k_psi, self.k_theta],
        }
    }

    /// The coefficients of a point x (k̂φ, k̂ψ[, k̂θ]).
    pub fn coefficients(&self, x: &[f64]) -> Coefficients {
        Coefficients {
            k_phi: x[0],
            k_psi: x[1],
            k_theta: if self.category == Category::B {
                x[2]
            } else {
                LOCKED_K_THETA
            },
            m_max: self.m_max,
        }
    }

    fn max_angle(&self, s: &RunSummary) -> [f64; 3] {
        let m = |a: f64, b: f64| a.abs().max(b.abs()).to_radians();
        [
            m(s.phi_max_deg, s.phi_min_deg),
            m(s.psi_max_deg, s.psi_min_deg),
            m(s.theta_max_deg, s.theta_min_deg),
        ]
    }

    /// f_ga of eq. 3.5: −PL + χΘ(1 − L) + Σ χΘ(ζ − Max_ζ) + Σ χΘ(Min_ζ − ζ), ζ ∈ {|φ|, |ψ|, |θ|}max,
    /// Θ the Heaviside step (1 for a positive argument). A run without a finite PL scores 4χ.
    pub fn f_ga(&self, s: &RunSummary) -> f64 {
        let step = |x: f64| if x > 0.0 { self.chi } else { 0.0 };
        let pl = s.power_loading_s_per_m;
        if !pl.is_finite() || !s.lift_to_weight.is_finite() {
            return 4.0 * self.chi;
        }
        let mut f = -pl + step(1.0 - s.lift_to_weight);
        for z in self.max_angle(s) {
            f += step(z - self.angle_limit) + step(0.0 - z);
        }
        f
    }

    /// f_NM of eq. 3.6 with the constraints 3.7-3.8 as an infinite penalty.
    pub fn f_nm(&self, s: &RunSummary) -> f64 {
        let ok = s.lift_to_weight >= 1.0
            && s.power_loading_s_per_m.is_finite()
            && self.max_angle(s).iter().all(|&z| z <= self.angle_limit);
        if ok {
            -s.power_loading_s_per_m
        } else {
            f64::INFINITY
        }
    }
}

/// Progress of an optimisation, for observers.
#[derive(Debug, Clone)]
pub enum Progress<'a> {
    Generation(&'a Generation),
    Iteration(&'a NmIteration),
}

#[derive(Debug, Clone, Serialize)]
pub struct OptimizeResult {
    pub category: Category,
    pub m_max: f64,
    pub seed: u64,
    pub coefficients: Coefficients,
    pub summary: RunSummary,
    pub ga: GaResult,
    pub ga_best: Coefficients,
    pub nm: NmResult,
    /// Objective evaluations requested (GA + NM) and simulations actually run.
    pub evaluations: usize,
    pub simulations: usize,
}

/// A memo of simulated points (keyed by the exact bits of the coefficients).
struct Memo<'a> {
    base: &'a WingParameters,
    opts: &'a OptimizeOptions,
    cache: HashMap<[u64; 4], RunSummary>,
    simulations: usize,
}

impl<'a> Memo<'a> {
    fn key(c: &Coefficients) -> [u64; 4] {
        [
            c.k_phi.to_bits(),
            c.k_theta.to_bits(),
            c.k_psi.to_bits(),
            c.m_max.to_bits(),
        ]
    }

    fn simulate(&self, c: Coefficients) -> RunSummary {
        run_case(self.base, &self.opts.run, c)
            .unwrap_or_else(|_| crate::analysis::summary::empty_summary())
    }

    /// Summaries of a batch, new points simulated in parallel.
    fn batch(&mut self, cs: &[Coefficients]) -> Vec<RunSummary> {
        let mut todo: Vec<Coefficients> = cs
            .iter()
            .filter(|c| !self.cache.contains_key(&Self::key(c)))
            .copied()
            .collect();
        todo.sort_by(|a, b| Self::key(a).cmp(&Self::key(b)));
        todo.dedup_by(|a, b| Self::key(a) == Self::key(b));
        let done: Vec<(Coefficients, RunSummary)> = todo
            .par_iter()
            .with_max_len(1)
            .map(|&c| (c, self.simulate(c)))
            .collect();
        self.simulations += done.len();
        for (c, s) in done {
            self.cache.insert(Self::key(&c), s);
        }
        cs.iter()
            .map(|c| self.cache[&Self::key(c)].clone())
            .collect()
    }

    fn one(&mut self, c: Coefficients) -> RunSummary {
        self.batch(&[c]).remove(0)
    }
}

/// Runs the hybrid optimisation for one M̂max.
pub fn optimise(
    base: &WingParameters,
    opts: &OptimizeOptions,
    observe: &mut dyn FnMut(Progress),
) -> OptimizeResult {
    let mut memo = Memo {
        base,
        opts,
        cache: HashMap::new(),
        simulations: 0,
    };
    // Genetic algorithm on f_ga over the Table 4.1 box.
    let bounds = opts.bounds();
    let ga = {
        let mut evaluate = |pts: &[Vec<f64>]| -> Vec<f64> {
            let cs: Vec<Coefficients> = pts.iter().map(|x| opts.coefficients(x)).collect();
            memo.batch(&cs).iter().map(|s| opts.f_ga(s)).collect()
        };
        genetic::minimise(&bounds, &opts.ga, &mut evaluate, &mut |g| {
            observe(Progress::Generation(g))
        })
    };
    let ga_best = opts.coefficients(&ga.best);
    // Nelder-Mead in x̃ with x = x_min + x̃² (3.19), from the GA's best point.
    let lower: Vec<f64> = bounds.iter().map(|b| b.0).collect();
    let to_x =
        |xt: &[f64]| -> Vec<f64> { xt.iter().zip(&lower).map(|(t, lo)| lo + t * t).collect() };
    let x0: Vec<f64> = ga
        .best
        .iter()
        .zip(&lower)
        .map(|(x, lo)| (x - lo).max(0.0).sqrt())
        .collect();
    let nm = {
        let mut f = |xt: &[f64]| opts.f_nm(&memo.one(opts.coefficients(&to_x(xt))));
        neldermead::minimise(&mut f, &x0, &opts.nm, &mut |it| {
            observe(Progress::Iteration(it))
        })
    };
    // The better of the two ends (NM never returns a worse point than its start, but the GA's
    // best may violate L ≥ 1, in which case NM's start is infeasible).
    let nm_x = to_x(&nm.x);
    let coefficients = opts.coefficients(&nm_x);
    let summary = memo.one(coefficients);
    OptimizeResult {
        category: opts.category,
        m_max: opts.m_max,
        seed: opts.ga.seed,
        coefficients,
        summary,
        ga_best,
        evaluations: ga.evaluations + nm.evaluations,
        simulations: memo.simulations,
        ga,
        nm,
    }
}
