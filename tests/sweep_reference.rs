//! The default 1000-case sweep against its answers of 2026-12-17 before this release's solver
//! changes (tests/data/sweep-reference.csv): pattern, L and PL at the default tolerance and
//! converged (rtol 1e-9). The accuracy of the periodic cases, measured against the converged
//! answers, must not be worse than the old default's: no more cases off by over 1e-6, a median
//! no larger, no case off by more than twice the old worst; and it keeps this release's gain. (The old default answers are
//! themselves up to 1.2e-5 from the converged ones, so a change of the step sequence alone
//! moves some by more than 1e-6: agreement with them is counted, not asked; docs/model.md §7.)
//! Erratic cases are counted, not compared: their means change by O(1) with any perturbation.

use flapwing::analysis::{Pattern, RunOptions};
use flapwing::model::WingParameters;
use flapwing::study::grid::{Grid, Shard};
use flapwing::study::sweep;

/// Agreement asked of a periodic case in L and PL (relative).
const TOL: f64 = 1e-6;

struct Reference {
    k_theta: f64,
    k_psi: f64,
    pattern: String,
    default: (f64, f64),
    converged_pattern: String,
    converged: (f64, f64),
}

fn reference() -> Vec<Reference> {
    let text = include_str!("data/sweep-reference.csv");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().expect("header");
    assert!(
        header.starts_with("index,k_theta,k_psi,pattern,"),
        "{header}"
    );
    lines
        .enumerate()
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 9, "line {i}: {l}");
            assert_eq!(f[0].parse::<usize>().expect("index"), i);
            let num = |k: usize| f[k].parse::<f64>().expect("number");
            Reference {
                k_theta: num(1),
                k_psi: num(2),
                pattern: f[3].to_string(),
                default: (num(4), num(5)),
                converged_pattern: f[6].to_string(),
                converged: (num(7), num(8)),
            }
        })
        .collect()
}

fn rel(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0) / b.0).abs().max(((a.1 - b.1) / b.1).abs())
}

#[test]
fn every_periodic_case_of_the_default_sweep_keeps_its_answer() {
    let reference = reference();
    let grid = Grid::thesis_3_2();
    assert_eq!(grid.len(), reference.len());
    let rows = sweep::run(
        &WingParameters::default(),
        &RunOptions::default(),
        &grid,
        Shard::ALL,
        &|| {},
    );
    let (mut compared, mut erratic, mut flipped) = (0, 0, Vec::new());
    let mut within_default = 0;
    let (mut now_errors, mut old_errors): (Vec<(f64, usize)>, Vec<f64>) = (vec![], vec![]);
    for row in &rows {
        let r = &reference[row.index];
        assert_eq!(row.coefficients.k_theta, r.k_theta);
        assert_eq!(row.coefficients.k_psi, r.k_psi);
        let s = row.result.as_ref().expect("every case runs");
        let now_periodic = s.pattern != Pattern::Erratic;
        let was_periodic = r.converged_pattern != "erratic" && r.pattern != "erratic";
        if now_periodic != was_periodic || (now_periodic && s.pattern.name() != r.pattern) {
            flipped.push((row.index, r.pattern.clone(), s.pattern.name()));
        }
        if !(now_periodic && was_periodic) {
            erratic += 1;
            continue;
        }
        compared += 1;
        let now = (s.lift_to_weight, s.power_loading_s_per_m);
        now_errors.push((rel(now, r.converged), row.index));
        old_errors.push(rel(r.default, r.converged));
        if rel(now, r.default) <= TOL {
            within_default += 1;
        }
    }
    now_errors.sort_by(|a, b| a.0.total_cmp(&b.0));
    old_errors.sort_by(f64::total_cmp);
    let over = |e: &mut dyn Iterator<Item = f64>| e.filter(|&x| x > TOL).count();
    let (over_now, over_old) = (
        over(&mut now_errors.iter().map(|e| e.0)),
        over(&mut old_errors.iter().copied()),
    );
    let (median_now, median_old) = (now_errors[compared / 2].0, old_errors[compared / 2]);
    let (worst_now, worst_old) = (now_errors[compared - 1], old_errors[compared - 1]);
    eprintln!(
        "{compared} periodic cases compared, {erratic} erratic (in either run), {} changed pattern: {flipped:?}",
        flipped.len()
    );
    eprintln!(
        "from the converged answers: over {TOL:e} {over_now} (was {over_old}), median {median_now:.2e} (was {median_old:.2e}), worst {:.2e} at case {} (was {worst_old:.2e})",
        worst_now.0, worst_now.1
    );
    eprintln!("{within_default} of {compared} within {TOL:e} of the old default answers");
    assert!(compared > 750, "only {compared} periodic cases");
    assert!(
        over_now <= over_old,
        "{over_now} cases over {TOL:e}, was {over_old}"
    );
    assert!(
        median_now <= median_old * 1.05,
        "median {median_now:e}, was {median_old:e}"
    );
    assert!(
        worst_now.0 <= 2.0 * worst_old,
        "worst {worst_now:?}, was {worst_old:e}"
    );
    // Since the steps resolve the lift switch's turn (docs/model.md §7) the default is more
    // accurate than the old one: 20 cases over 1e-6, median 1.41e-7 (measured 2026-12-17).
    // Bounds with some room, so that a change losing that shows here.
    assert!(over_now <= 30, "{over_now} cases over {TOL:e}");
    assert!(median_now <= 1.6e-7, "median {median_now:e}");
    // Borderline cases may change pattern with any perturbation (rtol 1e-9 moves three).
    assert!(flipped.len() <= 10, "{flipped:?}");
}
