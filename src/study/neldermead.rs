//! The Nelder-Mead simplex method as thesis §4.3 specifies it (Lagarias et al. 1998): initial
//! simplex x̃ᵢ = x̃₀ + λ eᵢ (3.22), reflection (3.25), expansion (3.26), outside and inside
//! contraction (3.27-3.28), shrink toward the best vertex (3.29), stop when the simplex diameter
//! falls below a tolerance (§4.3: 1e-8). Constraints are the caller's: it returns +∞ outside.
//!
//! argmin's `NelderMead` stops on the standard deviation of the vertex values only; the
//! thesis's criterion is the simplex diameter, hence this small implementation.

use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NmOptions {
    /// λ of eq. 3.22 (§4.3: 0.05).
    pub step: f64,
    /// Stop when max ‖xᵢ − xⱼ‖ < this (§4.3: 1e-8).
    pub diameter_tolerance: f64,
    /// Evaluation budget.
    pub max_evaluations: usize,
}

impl Default for NmOptions {
    fn default() -> Self {
        Self {
            step: 0.05,
            diameter_tolerance: 1e-8,
            max_evaluations: 2000,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NmIteration {
    pub index: usize,
    pub best: f64,
    pub diameter: f64,
    pub evaluations: usize,
    pub operation: &'static str,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NmResult {
    pub x: Vec<f64>,
    pub f: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub diameter: f64,
    pub stopped_by: &'static str,
}

fn diameter(s: &[(Vec<f64>, f64)]) -> f64 {
    let mut d: f64 = 0.0;
    for i in 0..s.len() {
        for j in i + 1..s.len() {
            let dij = s[i]
                .0
                .iter()
                .zip(&s[j].0)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            d = d.max(dij);
        }
    }
    d
}

fn sort(s: &mut [(Vec<f64>, f64)]) {
    s.sort_by(|a, b| a.1.total_cmp(&b.1));
}

/// Minimises `f` from `x0`. Non-finite values count as +∞.
pub fn minimise(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    opts: &NmOptions,
    observe: &mut dyn FnMut(&NmIteration),
) -> NmResult {
    let n = x0.len();
    let mut evaluations = 0;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        let v = f(x);
        if v.is_nan() { f64::INFINITY } else { v }
    };
    let mut s: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    s.push((x0.to_vec(), eval(x0, &mut evaluations)));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += opts.step;
        let v = eval(&x, &mut evaluations);
        s.push((x, v));
    }
    sort(&mut s);
    let mut iterations = 0;
    let stopped_by;
    let lin = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(p, q)| p + t * (q - p)).collect()
    };
    loop {
        let d = diameter(&s);
        if d < opts.diameter_tolerance {
            stopped_by = "diameter";
            break;
        }
        if evaluations >= opts.max_evaluations {
            stopped_by = "evaluation-budget";
            break;
        }
        iterations += 1;
        // Centroid of the best n vertices (3.24).
        let mut g = vec![0.0; n];
        for (x, _) in &s[..n] {
            for k in 0..n {
                g[k] += x[k] / n as f64;
            }
        }
        let (worst, f_worst) = (s[n].0.clone(), s[n].1);
        let (f_best, f_second_worst) = (s[0].1, s[n - 1].1);
        // Reflection (3.25): p_r = p_g + (p_g − p_n).
        let r = lin(&g, &worst, -1.0);
        let fr = eval(&r, &mut evaluations);
        let op;
        if f_best <= fr && fr < f_second_worst {
            s[n] = (r, fr);
            op = "reflect";
        } else if fr < f_best {
            // Expansion (3.26): p_e = p_g + 2 (p_r − p_g).
            let e = lin(&g, &r, 2.0);
            let fe = eval(&e, &mut evaluations);
            if fe < fr {
                s[n] = (e, fe);
                op = "expand";
            } else {
                s[n] = (r, fr);
                op = "reflect";
            }
        } else {
            // Contraction: outside (3.27) when the reflection beat the worst, else inside (3.28).
            let (c, fc, accept) = if fr < f_worst {
                let c = lin(&g, &r, 0.5);
                let fc = eval(&c, &mut evaluations);
                (c, fc, fc <= fr)
            } else {
                let c = lin(&g, &worst, 0.5);
                let fc = eval(&c, &mut evaluations);
                (c, fc, fc < f_worst)
            };
            if accept {
                s[n] = (c, fc);
                op = "contract";
            } else {
                // Shrink toward the best vertex (3.29).
                let best = s[0].0.clone();
                for v in s.iter_mut().skip(1) {
                    let x = lin(&best, &v.0, 0.5);
                    let fx = eval(&x, &mut evaluations);
                    *v = (x, fx);
                }
                op = "shrink";
            }
        }
        sort(&mut s);
        observe(&NmIteration {
            index: iterations,
            best: s[0].1,
            diameter: diameter(&s),
            evaluations,
            operation: op,
        });
    }
    NmResult {
        x: s[0].0.clone(),
        f: s[0].1,
        iterations,
        evaluations,
        diameter: diameter(&s),
        stopped_by,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosenbrock_converges_to_its_minimum() {
        let mut f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let opts = NmOptions {
            step: 0.1,
            diameter_tolerance: 1e-10,
            max_evaluations: 5000,
        };
        let r = minimise(&mut f, &[-1.2, 1.0], &opts, &mut |_| {});
        assert_eq!(r.stopped_by, "diameter");
        assert!(
            (r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6,
            "{r:?}"
        );
        // Reference count for this implementation (Lagarias variant, λ = 0.1): a change in the
        // algorithm shows here.
        assert!(
            r.evaluations > 100 && r.evaluations < 600,
            "evaluations {}",
            r.evaluations
        );
    }

    #[test]
    fn quadratic_in_three_dimensions() {
        let mut f =
            |x: &[f64]| (x[0] - 1.0).powi(2) + 2.0 * (x[1] + 2.0).powi(2) + 3.0 * x[2].powi(2);
        let r = minimise(&mut f, &[0.0, 0.0, 0.0], &NmOptions::default(), &mut |_| {});
        assert!(r.f < 1e-14 && r.diameter < 1e-8);
    }

    #[test]
    fn infinite_outside_the_constraint_keeps_the_search_inside() {
        // Minimise x + y subject to x² + y² ≤ 1: optimum (−1/√2, −1/√2).
        let mut f = |x: &[f64]| {
            if x[0] * x[0] + x[1] * x[1] > 1.0 {
                f64::INFINITY
            } else {
                x[0] + x[1]
            }
        };
        let r = minimise(
            &mut f,
            &[0.0, 0.0],
            &NmOptions {
                step: 0.2,
                ..Default::default()
            },
            &mut |_| {},
        );
        assert!((r.f + 2f64.sqrt()).abs() < 1e-4, "{r:?}");
    }

    #[test]
    fn budget_is_respected() {
        let mut f = |x: &[f64]| x[0].sin() * 1e-3 + x[1].abs();
        let r = minimise(
            &mut f,
            &[5.0, 5.0],
            &NmOptions {
                max_evaluations: 30,
                ..Default::default()
            },
            &mut |_| {},
        );
        assert_eq!(r.stopped_by, "evaluation-budget");
        assert!(
            r.evaluations <= 30 + 3,
            "one iteration may overshoot by at most n + 1"
        );
    }
}
