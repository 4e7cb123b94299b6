//! `flapwing optimize`: the GA + Nelder-Mead hybrid of thesis chapter 4 for one or more M̂max,
//! one or more seeds; the optimal coefficients, L, PL, the Fourier table of the optimum and the
//! evaluation counts.

use super::protocol::ProtocolArgs;
use anyhow::{Context, Result, bail};
use clap::{Args as ClapArgs, ValueEnum};
use flapwing::study::grid::parse_axis;
use flapwing::study::optimize::{self, Category, OptimizeOptions, OptimizeResult, Progress};
use serde_json::json;
use std::io::IsTerminal;
use std::time::Instant;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CategoryArg {
    #[value(name = "A", alias = "a")]
    A,
    #[value(name = "B", alias = "b")]
    B,
}

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// A: deviation locked (k̂θ = 50000), optimise k̂φ, k̂ψ; B: optimise k̂φ, k̂ψ, k̂θ.
    #[arg(long, value_enum)]
    category: CategoryArg,
    /// M̂max: one value, a list or FROM:TO:STEP (the thesis runs 17:27:2).
    #[arg(long, default_value = "21", allow_hyphen_values = true)]
    m_max: String,
    /// Seed of the genetic algorithm.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Several seeds (comma list), to see the spread of the optima; overrides --seed.
    #[arg(long, value_name = "LIST")]
    seeds: Option<String>,
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// GA generations at most (thesis: 50).
    #[arg(long, default_value_t = 50)]
    generations: usize,
    /// GA stall window in generations.
    #[arg(long, default_value_t = 10)]
    stall_generations: usize,
    /// Nelder-Mead evaluation budget.
    #[arg(long, default_value_t = 2000)]
    nm_max_evaluations: usize,
    /// Nelder-Mead stop: simplex diameter (thesis: 1e-8).
    #[arg(long, default_value_t = 1e-8)]
    nm_diameter: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Progress lines on stderr even when it is not a terminal (never with --quiet).
    #[arg(long)]
    progress: bool,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> Result<()> {
    let (params, run) = args.protocol.resolve_with(|_| {})?;
    let m_values = parse_axis("m_max", &args.m_max)?;
    let seeds: Vec<u64> = match &args.seeds {
        Some(list) => list
            .split(',')
            .map(|s| {
                s.trim()
                    .parse::<u64>()
                    .with_context(|| format!("bad seed `{s}`"))
            })
            .collect::<Result<_>>()?,
        None => vec![args.seed],
    };
    if seeds.is_empty() {
        bail!("no seeds");
    }
    if !(args.nm_diameter.is_finite() && args.nm_diameter > 0.0) {
        bail!("--nm-diameter must be > 0");
    }
    let category = match args.category {
        CategoryArg::A => Category::A,
        CategoryArg::B => Category::B,
    };
    let show = !args.quiet && (args.progress || std::io::stderr().is_terminal());
    let mut results: Vec<(OptimizeResult, f64)> = Vec::new();
    for &m in &m_values {
        for &seed in &seeds {
            let mut o = OptimizeOptions::new(category, m);
            o.run = run;
            o.ga.seed = seed;
            o.ga.max_generations = args.generations;
            o.ga.stall_generations = args.stall_generations;
            o.nm.max_evaluations = args.nm_max_evaluations;
            o.nm.diameter_tolerance = args.nm_diameter;
            let start = Instant::now();
            let r = optimize::optimise(&params, &o, &mut |p| {
                if !show {
                    return;
                }
                match p {
                    Progress::Generation(g) => eprintln!(
                        "  m_max {m} seed {seed}  GA generation {:>2}  best f_ga {:+.5}  ({} evaluations)",
                        g.index + 1,
                        g.best_so_far,
                        g.evaluations
                    ),
                    Progress::Iteration(it) if it.index % 10 == 0 => eprintln!(
                        "  m_max {m} seed {seed}  NM iteration {:>4}  best f_NM {:+.6}  diameter {:.1e}",
                        it.index, it.best, it.diameter
                    ),
                    Progress::Iteration(_) => {}
                }
            });
            results.push((r, start.elapsed().as_secs_f64()));
        }
    }
    if args.json {
        let v: Vec<_> = results
            .iter()
            .map(|(r, t)| {
                let mut v = serde_json::to_value(r).unwrap_or_default();
                if let Some(o) = v.as_object_mut() {
                    o.insert("wall_s".into(), json!(t));
                    if let Some(ga) = o.get_mut("ga").and_then(|g| g.as_object_mut()) {
                        ga.remove("history");
                    }
                }
                v
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({ "results": v, "spread": spread(&results) }))?
        );
    } else {
        print!("{}", render(&results, category));
    }
    Ok(())
}

/// Spread of the optima over seeds, per M̂max: (m_max, [min, max] of k̂φ, k̂ψ, k̂θ, PL).
fn spread(results: &[(OptimizeResult, f64)]) -> Vec<serde_json::Value> {
    let mut ms: Vec<f64> = results.iter().map(|(r, _)| r.m_max).collect();
    ms.dedup();
    ms.iter()
        .map(|&m| {
            let rs: Vec<&OptimizeResult> = results.iter().map(|(r, _)| r).filter(|r| r.m_max == m).collect();
            let range = |f: &dyn Fn(&OptimizeResult) -> f64| {
                let v: Vec<f64> = rs.iter().map(|r| f(r)).collect();
                let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
                json!({ "min": lo, "max": hi, "relative_spread": (hi - lo) / ((hi + lo) / 2.0).abs().max(1e-300) })
            };
            json!({
                "m_max": m,
                "seeds": rs.len(),
                "k_phi": range(&|r| r.coefficients.k_phi),
                "k_psi": range(&|r| r.coefficients.k_psi),
                "k_theta": range(&|r| r.coefficients.k_theta),
                "power_loading": range(&|r| r.summary.power_loading_s_per_m),
                "lift_to_weight": range(&|r| r.summary.lift_to_weight),
            })
        })
        .collect()
}

fn render(results: &[(OptimizeResult, f64)], category: Category) -> String {
    let mut s = format!("category {category:?}: GA (thesis §4.2) then Nelder-Mead (§4.3)\n");
    s += "  m_max seed    k_phi    k_psi    k_theta       L      PL s/m   phi1   psi1  theta0  theta1  beta_psi  pattern          GA gens/evals  NM its/evals  sims   wall\n";
    for (r, t) in results {
        let c = r.coefficients;
        let f = &r.summary.fourier;
        s += &format!(
            "  {:>5} {:>4} {:>8.3} {:>8.3} {:>10.1} {:>7.4} {:>10.4} {:>6.2} {:>6.2} {:>7.2} {:>7.2} {:>9.2}  {:<16} {:>5}/{:<6} {:>6}/{:<6} {:>5} {:>5.1}s\n",
            r.m_max,
            r.seed,
            c.k_phi,
            c.k_psi,
            c.k_theta,
            r.summary.lift_to_weight,
            r.summary.power_loading_s_per_m,
            f.phi.amplitude_deg[0],
            f.psi.amplitude_deg[0],
            f.theta.a0_deg,
            f.theta.amplitude_deg[0],
            r.summary.beta_psi_deg,
            r.summary.pattern.name(),
            r.ga.generations,
            r.ga.evaluations,
            r.nm.iterations,
            r.nm.evaluations,
            r.simulations,
            t
        );
    }
    s += "  Fourier series of the optima (deg; q = q0 + sum q_i sin(w i t + a_i)):\n";
    for (r, _) in results {
        for (name, fs) in [
            ("phi", &r.summary.fourier.phi),
            ("psi", &r.summary.fourier.psi),
            ("theta", &r.summary.fourier.theta),
        ] {
            s += &format!(
                "    m_max {:>4} seed {:>2} {:<5} w {:>7.4}  {}0 {:+8.4}  1: {:7.3} @ {:+8.2}  2: {:7.4} @ {:+8.2}  3: {:7.4} @ {:+8.2}\n",
                r.m_max,
                r.seed,
                name,
                fs.frequency,
                name,
                fs.a0_deg,
                fs.amplitude_deg[0],
                fs.phase_deg[0],
                fs.amplitude_deg[1],
                fs.phase_deg[1],
                fs.amplitude_deg[2],
                fs.phase_deg[2]
            );
        }
    }
    s
}
