//! The default 1000-case sweep in-process, for judging a solver change: its work (evaluations,
//! steps, rejections), where the work goes (the dearest cases, by k̂ψ, the erratic ones), how
//! evenly the workers finish, and the periodic cases' L and PL against the converged answers of
//! tests/data/sweep-reference.csv (as `tests/sweep_reference.rs` asks).
//! `cargo run --release --example sweep_check -- [RTOL] [--locate-switch] [--transient RTOL]
//! [--settle BEATS] [--all-beats] [--dump FILE.csv]` (`--transient 1e-6`: one tolerance
//! throughout, as before the tolerance schedule; `--all-beats`: every wingbeat integrated, as
//! before settled motions' repeats were skipped)

use anyhow::{Context, Result, bail};
use flapwing::analysis::{Pattern, RunOptions};
use flapwing::model::WingParameters;
use flapwing::study::grid::{Grid, Shard};
use flapwing::study::sweep;
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::time::Instant;

const REFERENCE: &str = include_str!("../tests/data/sweep-reference.csv");

/// (pattern at the default tolerance, converged pattern, converged L, converged PL) per case.
fn reference() -> Result<Vec<(String, String, f64, f64)>> {
    let mut out = Vec::new();
    for line in REFERENCE.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 9 {
            bail!("reference line {line:?}: {} fields, not 9", f.len());
        }
        let num = |k: usize| -> Result<f64> {
            f[k].parse()
                .with_context(|| format!("reference field {k} of {line:?}"))
        };
        out.push((f[3].to_string(), f[6].to_string(), num(7)?, num(8)?));
    }
    Ok(out)
}

fn rel(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0) / b.0).abs().max(((a.1 - b.1) / b.1).abs())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut opts = RunOptions::default();
    let mut dump = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--locate-switch" => opts.locate_switch = true,
            "--all-beats" => opts.all_beats = true,
            "--transient" => {
                opts.transient_rtol = Some(
                    it.next()
                        .context("--transient needs a tolerance")?
                        .parse()?,
                )
            }
            "--settle" => opts.settle_beats = it.next().context("--settle needs beats")?.parse()?,
            "--dump" => dump = Some(it.next().context("--dump needs a file")?.clone()),
            r => {
                opts.rtol = r.parse().with_context(|| format!("rtol {r:?}"))?;
                opts.atol = 1e-9 * opts.rtol / 1e-6;
            }
        }
    }
    let reference = reference()?;
    let grid = Grid::thesis_3_2();
    // Each worker's last finish, seconds from the start: how evenly the pool runs out of work.
    let finishes: Mutex<BTreeMap<usize, f64>> = Mutex::new(BTreeMap::new());
    let t0 = Instant::now();
    let progress = || {
        let at = t0.elapsed().as_secs_f64();
        let worker = rayon::current_thread_index().unwrap_or(usize::MAX);
        if let Ok(mut f) = finishes.lock() {
            f.insert(worker, at);
        }
    };
    let rows = sweep::run(
        &WingParameters::default(),
        &opts,
        &grid,
        Shard::ALL,
        &progress,
    );
    let wall = t0.elapsed().as_secs_f64();

    let (mut evals, mut steps, mut rejected, mut repeated) = (0u64, 0u64, 0u64, 0u64);
    let (mut erratic_evals, mut erratic) = (0u64, 0);
    let mut by_k_psi: BTreeMap<i64, u64> = BTreeMap::new();
    let mut cost = Vec::new();
    let mut errors = Vec::new();
    let (mut over, mut flips) = (0, 0);
    let mut csv = String::from("index,k_theta,k_psi,pattern,L,PL,evaluations,steps,rejected\n");
    for row in &rows {
        let s = match &row.result {
            Ok(s) => s,
            Err(e) => bail!("case {} did not run: {e}", row.index),
        };
        let w = &s.solver;
        evals += w.evaluations;
        steps += w.steps;
        rejected += w.rejected;
        repeated += u64::from(w.repeated_beats);
        *by_k_psi
            .entry(row.coefficients.k_psi.round() as i64)
            .or_default() += w.evaluations;
        cost.push((w.evaluations, row.index));
        csv += &format!(
            "{},{},{},{},{:.12e},{:.12e},{},{},{}\n",
            row.index,
            row.coefficients.k_theta,
            row.coefficients.k_psi,
            s.pattern.name(),
            s.lift_to_weight,
            s.power_loading_s_per_m,
            w.evaluations,
            w.steps,
            w.rejected
        );
        if s.pattern == Pattern::Erratic {
            erratic += 1;
            erratic_evals += w.evaluations;
        }
        let Some((pattern, converged_pattern, l, pl)) = reference.get(row.index) else {
            bail!("case {} is not in the reference", row.index);
        };
        let was = pattern != "erratic" && converged_pattern != "erratic";
        let now = s.pattern != Pattern::Erratic;
        if was != now {
            flips += 1;
        }
        if was && now {
            let e = rel((s.lift_to_weight, s.power_loading_s_per_m), (*l, *pl));
            over += usize::from(e > 1e-6);
            errors.push(e);
        }
    }
    if let Some(path) = dump {
        std::fs::write(&path, csv).with_context(|| format!("writing {path}"))?;
    }
    errors.sort_by(f64::total_cmp);
    cost.sort_unstable_by(|a, b| b.cmp(a));
    let share = |e: u64| 100.0 * e as f64 / evals.max(1) as f64;
    let dearest: u64 = cost.iter().take(100).map(|c| c.0).sum();

    println!(
        "rtol {:e}{}: {} cases, wall {wall:.2} s",
        opts.rtol,
        if opts.locate_switch {
            ", switch located"
        } else {
            ""
        },
        rows.len()
    );
    println!(
        "work: {evals} evaluations, {steps} steps, {rejected} rejected ({:.1} %), {repeated} \
         wingbeats repeated, not integrated ({:.1} %)",
        100.0 * rejected as f64 / steps.max(1) as f64,
        100.0 * repeated as f64 / (rows.len() as f64 * f64::from(opts.beats)).max(1.0)
    );
    println!(
        "where: the 100 dearest cases {:.1} % (dearest {} evaluations, case {}), median case {}, \
         {erratic} erratic cases {:.1} %",
        share(dearest),
        cost.first().map_or(0, |c| c.0),
        cost.first().map_or(0, |c| c.1),
        cost.get(cost.len() / 2).map_or(0, |c| c.0),
        share(erratic_evals)
    );
    let per_k: Vec<String> = by_k_psi
        .iter()
        .map(|(k, e)| format!("{k}: {:.1}", share(*e)))
        .collect();
    println!("by k_psi (% of evaluations): {}", per_k.join(", "));
    if let Ok(f) = finishes.lock() {
        let last: Vec<String> = f
            .iter()
            .map(|(w, t)| format!("worker {w} {t:.2} s"))
            .collect();
        let idle: f64 = f.values().map(|t| wall - t).sum();
        println!(
            "balance: last finish {}; idle at the end {:.1} % of the workers' time",
            last.join(", "),
            100.0 * idle / (wall * f.len().max(1) as f64)
        );
    }
    println!(
        "accuracy: {} periodic cases, {flips} change pattern; against the converged answers \
         {over} over 1e-6, median {:.2e}, worst {:.2e}",
        errors.len(),
        errors.get(errors.len() / 2).copied().unwrap_or(f64::NAN),
        errors.last().copied().unwrap_or(f64::NAN)
    );
    Ok(())
}
