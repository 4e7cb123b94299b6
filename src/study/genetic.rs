//! The genetic algorithm of thesis §4.2: binary chromosomes of 32 bits per variable, population
//! 10n, rank fitness scaling ∝ 1/√r (3.9), roulette-wheel selection (3.10), scattered crossover
//! with p_c = 2/N (3.11-3.14), bit-flip mutation p_m = 0.01, stop after a number of generations
//! or on a stall of the best-so-far score.
//!
//! Minimises. The objective is evaluated a generation at a time through a batch function, so
//! the caller decides how (in parallel, with caching); the GA itself is sequential and seeded,
//! hence reproducible.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Bits per variable (§4.2: L_ga = 32 n).
pub const BITS: u32 = 32;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaOptions {
    /// Population size; None: 10 n (§4.2).
    pub population: Option<usize>,
    /// Generations at most (§4.2: 50).
    pub max_generations: usize,
    /// Stop when the best-so-far score improved by less than `stall_tolerance` over this many
    /// generations (§4.2: "does not change significantly", tolerance 1e-8).
    pub stall_generations: usize,
    pub stall_tolerance: f64,
    /// Crossover probability per chromosome; None: 2/N (§4.2).
    pub crossover_probability: Option<f64>,
    /// Bit-flip probability (§4.2: 0.01).
    pub mutation_probability: f64,
    pub seed: u64,
}

impl Default for GaOptions {
    fn default() -> Self {
        Self {
            population: None,
            max_generations: 50,
            stall_generations: 10,
            stall_tolerance: 1e-8,
            crossover_probability: None,
            mutation_probability: 0.01,
            seed: 1,
        }
    }
}

/// One generation, for observers (progress) and the record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Generation {
    pub index: usize,
    pub best_score: f64,
    pub best_so_far: f64,
    pub mean_finite_score: f64,
    pub evaluations: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaResult {
    pub best: Vec<f64>,
    pub best_score: f64,
    pub generations: usize,
    pub evaluations: usize,
    pub stopped_by: &'static str,
    pub history: Vec<Generation>,
}

type Chromosome = Vec<u32>;

fn decode(ch: &Chromosome, bounds: &[(f64, f64)]) -> Vec<f64> {
    ch.iter()
        .zip(bounds)
        .map(|(&g, &(lo, hi))| lo + (hi - lo) * f64::from(g) / f64::from(u32::MAX))
        .collect()
}

/// Rank scaling (3.9): the member of rank r (1 = best) gets N (1/√r) / Σ 1/√i.
pub fn rank_scaling(scores: &[f64]) -> Vec<f64> {
    let n = scores.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    let norm: f64 = (1..=n).map(|r| 1.0 / (r as f64).sqrt()).sum();
    let mut scaled = vec![0.0; n];
    for (rank0, &i) in order.iter().enumerate() {
        scaled[i] = n as f64 * (1.0 / ((rank0 + 1) as f64).sqrt()) / norm;
    }
    scaled
}

/// Roulette wheel (3.10): `n` draws with probability ∝ `weights`.
fn roulette(weights: &[f64], n: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let total: f64 = weights.iter().sum();
    (0..n)
        .map(|_| {
            let mut u = rng.random::<f64>() * total;
            for (i, w) in weights.iter().enumerate() {
                if u < *w {
                    return i;
                }
                u -= w;
            }
            weights.len() - 1
        })
        .collect()
}

/// Scattered crossover (3.11-3.14): a random mask; child 1 takes parent 1's bits where the mask
/// is 1 and parent 2's where it is 0, child 2 the rest.
fn scattered(a: &Chromosome, b: &Chromosome, rng: &mut ChaCha8Rng) -> (Chromosome, Chromosome) {
    let mut c1 = a.clone();
    let mut c2 = b.clone();
    for k in 0..a.len() {
        let mask: u32 = rng.random();
        c1[k] = (a[k] & mask) | (b[k] & !mask);
        c2[k] = (b[k] & mask) | (a[k] & !mask);
    }
    (c1, c2)
}

fn mutate(ch: &mut Chromosome, p: f64, rng: &mut ChaCha8Rng) {
    for g in ch.iter_mut() {
        for bit in 0..BITS {
            if rng.random::<f64>() < p {
                *g ^= 1 << bit;
            }
        }
    }
}

/// Minimises over the box `bounds` (one (min, max) per variable). `evaluate` scores a batch of
/// points (non-finite scores rank last); `observe` sees every generation.
pub fn minimise(
    bounds: &[(f64, f64)],
    opts: &GaOptions,
    evaluate: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>,
    observe: &mut dyn FnMut(&Generation),
) -> GaResult {
    let n_var = bounds.len();
    let n = opts.population.unwrap_or(10 * n_var).max(2);
    let pc = opts.crossover_probability.unwrap_or(2.0 / n as f64);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut pop: Vec<Chromosome> = (0..n)
        .map(|_| (0..n_var).map(|_| rng.random()).collect())
        .collect();
    let mut best: (Vec<f64>, f64) = (decode(&pop[0], bounds), f64::INFINITY);
    let mut evaluations = 0;
    let mut history: Vec<Generation> = Vec::new();
    let mut stopped_by = "max-generations";
    for generation in 0..opts.max_generations {
        let points: Vec<Vec<f64>> = pop.iter().map(|c| decode(c, bounds)).collect();
        let raw = evaluate(&points);
        evaluations += points.len();
        let scores: Vec<f64> = raw
            .iter()
            .map(|s| if s.is_finite() { *s } else { f64::INFINITY })
            .collect();
        let (ib, sb) =
            scores.iter().enumerate().fold(
                (0, f64::INFINITY),
                |m, (i, &s)| if s < m.1 { (i, s) } else { m },
            );
        if sb < best.1 {
            best = (points[ib].clone(), sb);
        }
        let finite: Vec<f64> = scores.iter().copied().filter(|s| s.is_finite()).collect();
        let g = Generation {
            index: generation,
            best_score: sb,
            best_so_far: best.1,
            mean_finite_score: finite.iter().sum::<f64>() / finite.len().max(1) as f64,
            evaluations,
        };
        observe(&g);
        history.push(g);
        // Stall: the best-so-far has not improved by the tolerance over the window.
        if history.len() > opts.stall_generations {
            let then = history[history.len() - 1 - opts.stall_generations].best_so_far;
            if then - best.1 < opts.stall_tolerance {
                stopped_by = "stall";
                break;
            }
        }
        if generation + 1 == opts.max_generations {
            break;
        }
        // Selection into the mating pool, then crossover and mutation.
        let scaled = rank_scaling(&scores);
        let picks = roulette(&scaled, n, &mut rng);
        let mut pool: Vec<Chromosome> = picks.iter().map(|&i| pop[i].clone()).collect();
        let chosen: Vec<usize> = (0..n).filter(|_| rng.random::<f64>() < pc).collect();
        for pair in chosen.chunks_exact(2) {
            let (c1, c2) = scattered(&pool[pair[0]], &pool[pair[1]], &mut rng);
            pool[pair[0]] = c1;
            pool[pair[1]] = c2;
        }
        for ch in pool.iter_mut() {
            mutate(ch, opts.mutation_probability, &mut rng);
        }
        pop = pool;
    }
    GaResult {
        best: best.0,
        best_score: best.1,
        generations: history.len(),
        evaluations,
        stopped_by,
        history,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch(f: impl Fn(&[f64]) -> f64) -> impl FnMut(&[Vec<f64>]) -> Vec<f64> {
        move |pts: &[Vec<f64>]| pts.iter().map(|p| f(p)).collect()
    }

    #[test]
    fn rank_scaling_sums_to_population_and_favours_the_best() {
        let s = rank_scaling(&[3.0, 1.0, 2.0, f64::INFINITY]);
        assert!((s.iter().sum::<f64>() - 4.0).abs() < 1e-12);
        assert!(s[1] > s[2] && s[2] > s[0] && s[0] > s[3]);
        assert!(
            (s[1] / s[2] - 2f64.sqrt()).abs() < 1e-12,
            "ranks 1 and 2: ratio √2"
        );
    }

    #[test]
    fn scattered_crossover_exchanges_complementary_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (a, b) = (vec![0u32, u32::MAX], vec![u32::MAX, 0u32]);
        let (c1, c2) = scattered(&a, &b, &mut rng);
        for k in 0..2 {
            assert_eq!(c1[k] ^ c2[k], a[k] ^ b[k]);
            assert_eq!(c1[k] & c2[k], a[k] & b[k]);
        }
    }

    #[test]
    fn reaches_the_basin_of_a_shifted_sphere() {
        let f = |x: &[f64]| (x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2);
        let opts = GaOptions {
            max_generations: 200,
            stall_generations: 200,
            ..Default::default()
        };
        let r = minimise(
            &[(-10.0, 10.0), (-10.0, 10.0)],
            &opts,
            &mut batch(f),
            &mut |_| {},
        );
        // A binary GA gets near the optimum quickly but Hamming cliffs (2.5 → 3.0 flips many
        // bits) slow the last step: the reason for the hybrid with Nelder-Mead (§4.1).
        assert!(
            r.best_score < 0.5,
            "best {:?} score {}",
            r.best,
            r.best_score
        );
        assert_eq!(
            r.evaluations,
            200 * 20,
            "population 10 n, every generation evaluated"
        );
        assert!(
            r.history
                .windows(2)
                .all(|w| w[1].best_so_far <= w[0].best_so_far)
        );
    }

    #[test]
    fn penalised_region_is_avoided() {
        // Minimum of x² at 0, but x < 1 is forbidden by a χ = 2000 penalty: optimum at x = 1.
        let f = |x: &[f64]| x[0] * x[0] + if x[0] < 1.0 { 2000.0 } else { 0.0 };
        let opts = GaOptions {
            max_generations: 150,
            stall_generations: 150,
            ..Default::default()
        };
        let r = minimise(&[(-5.0, 5.0)], &opts, &mut batch(f), &mut |_| {});
        assert!(r.best[0] >= 1.0 && r.best[0] < 1.3, "{:?}", r.best);
    }

    #[test]
    fn same_seed_same_result_and_stall_stops_early() {
        let f = |x: &[f64]| (x[0] - 0.5).abs();
        let opts = GaOptions::default();
        let a = minimise(&[(0.0, 1.0)], &opts, &mut batch(f), &mut |_| {});
        let b = minimise(&[(0.0, 1.0)], &opts, &mut batch(f), &mut |_| {});
        assert_eq!(a, b);
        let c = minimise(
            &[(0.0, 1.0)],
            &GaOptions { seed: 2, ..opts },
            &mut batch(f),
            &mut |_| {},
        );
        assert_ne!(a.best, c.best);
        let flat = minimise(
            &[(0.0, 1.0)],
            &GaOptions::default(),
            &mut batch(|_| 1.0),
            &mut |_| {},
        );
        assert_eq!(flat.stopped_by, "stall");
        assert_eq!(flat.generations, 11);
    }
}
