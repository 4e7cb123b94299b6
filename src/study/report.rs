//! `report.md` of `flapwing reproduce`: every reproduced number beside the published one with
//! its deviation. Pure formatting: results and the published tables in, markdown out.
//!
//! The published numbers are `data/thesis-published.toml`, compiled in ([`published`]).

use super::optimize::{Category, OptimizeResult};
use crate::analysis::RunSummary;
use toml::{Table, Value};

/// The thesis's tables, as transcribed (see the file's notes on OCR damage).
pub fn published() -> Table {
    include_str!("../../data/thesis-published.toml")
        .parse::<Table>()
        .unwrap_or_default()
}

/// A number of `table.case.key`, if printed.
pub fn number(t: &Table, table: &str, case: &str, key: &str) -> Option<f64> {
    match t.get(table)?.get(case)?.get(key)? {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn fmt(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".into()
    }
}

/// One comparison row: `| what | thesis | flapwing | deviation |`.
pub fn row(what: &str, thesis: Option<f64>, ours: f64, digits: usize) -> String {
    let (t, d) = match thesis {
        Some(t) if t != 0.0 && ours.is_finite() => (
            fmt(t, digits),
            format!("{:+.1} %", 100.0 * (ours - t) / t.abs()),
        ),
        Some(t) => (fmt(t, digits), format!("{:+.3}", ours - t)),
        None => ("—".into(), String::new()),
    };
    format!("| {what} | {t} | {} | {d} |\n", fmt(ours, digits))
}

/// One comparison row with the deviation as a difference in degrees (for angles near zero,
/// offsets and phases, where a relative deviation means nothing).
pub fn row_deg(what: &str, thesis: Option<f64>, ours: f64, digits: usize) -> String {
    let (t, d) = match thesis {
        Some(t) if ours.is_finite() => (fmt(t, digits), format!("{:+.2}°", ours - t)),
        Some(t) => (fmt(t, digits), String::new()),
        None => ("—".into(), String::new()),
    };
    format!("| {what} | {t} | {} | {d} |\n", fmt(ours, digits))
}

const HEAD: &str = "| quantity | thesis | flapwing | deviation |\n|---|---|---|---|\n";

/// Table 3.1 (and R3's amplitudes from the text of §3.2).
pub fn table_3_1(p: &Table, cases: &[(&str, RunSummary)]) -> String {
    let mut s = String::from(HEAD);
    for (case, r) in cases {
        let n = |k: &str| number(p, "table_3_1", case, k);
        s += &row(&format!("{case} L"), n("L"), r.lift_to_weight, 3);
        s += &row(
            &format!("{case} PL (s/m)"),
            n("PL"),
            r.power_loading_s_per_m,
            4,
        );
        s += &format!(
            "| {case} pattern | {} | {} | |\n",
            if *case == "R3" { "regular" } else { "erratic" },
            r.pattern.name()
        );
        if *case == "R3" {
            s += &row(
                "R3 stroke amplitude (°)",
                n("stroke_amplitude_deg"),
                r.stroke_amplitude_deg,
                1,
            );
            s += &row(
                "R3 rotation amplitude (°)",
                n("rotation_amplitude_deg"),
                r.rotation_amplitude_deg,
                1,
            );
            s += &row(
                "R3 maximum deviation (°)",
                n("max_deviation_deg"),
                r.theta_max_deg,
                1,
            );
        }
    }
    s
}

/// (coefficient table, Fourier table, appendix table, case prefix) of a category.
fn case_names(category: Category) -> (&'static str, &'static str, &'static str, &'static str) {
    match category {
        Category::A => ("table_4_2", "table_4_4", "table_b_1", "A"),
        Category::B => ("table_4_3", "table_4_5", "table_b_2", "B"),
    }
}

/// The published case name for an M̂max (17 → A1/B1 … 27 → A6/B6).
pub fn case_name(category: Category, m_max: f64) -> Option<String> {
    let k = ((m_max - 17.0) / 2.0).round();
    if (m_max - (17.0 + 2.0 * k)).abs() < 1e-9 && (0.0..=5.0).contains(&k) {
        Some(format!("{}{}", case_names(category).3, k as i64 + 1))
    } else {
        None
    }
}

/// Tables 4.2/4.3 (optimal coefficients) and 4.4/4.5 (Fourier) for one category.
pub fn tables_4(p: &Table, category: Category, results: &[&OptimizeResult]) -> String {
    let (t_coef, t_four, t_app, _) = case_names(category);
    let mut s = String::new();
    for r in results {
        let name = case_name(category, r.m_max).unwrap_or_else(|| format!("M̂max {}", r.m_max));
        let c = |k: &str| number(p, t_coef, &name, k);
        let f = |k: &str| number(p, t_four, &name, k).or_else(|| number(p, t_app, &name, k));
        let sm = &r.summary;
        let fo = &sm.fourier;
        s += &format!(
            "\n#### {name} (M̂max = {}, seed {})\n\n{HEAD}",
            r.m_max, r.seed
        );
        s += &row("k̂φ", c("k_phi"), r.coefficients.k_phi, 2);
        s += &row("k̂ψ", c("k_psi"), r.coefficients.k_psi, 2);
        s += &row("k̂θ", c("k_theta"), r.coefficients.k_theta, 1);
        s += &row("PL (s/m)", c("PL"), sm.power_loading_s_per_m, 4);
        s += &row("L", c("L"), sm.lift_to_weight, 4);
        s += &row("ω_φ", f("omega_phi"), fo.phi.frequency, 4);
        s += &row("ω_ψ", f("omega_psi"), fo.psi.frequency, 4);
        if category == Category::B {
            s += &row("ω_θ", f("omega_theta"), fo.theta.frequency, 3);
        }
        s += &row_deg("φ₀ (°)", f("phi0_deg"), fo.phi.a0_deg, 4);
        s += &row_deg("ψ₀ (°)", f("psi0_deg"), fo.psi.a0_deg, 4);
        s += &row("φ₁ (°)", f("phi1_deg"), fo.phi.amplitude_deg[0], 2);
        s += &row("ψ₁ (°)", f("psi1_deg"), fo.psi.amplitude_deg[0], 2);
        s += &row_deg("α_φ1 (°)", f("alpha_phi1_deg"), fo.phi.phase_deg[0], 2);
        let shifted = f("alpha_phi1_deg").map(|a| (a + 360.0).rem_euclid(360.0) - 180.0);
        s += &row_deg("α_φ1, thesis + 180° (°)", shifted, fo.phi.phase_deg[0], 2);
        s += &row_deg("β_ψ (°)", f("beta_psi_deg"), sm.beta_psi_deg, 2);
        if category == Category::B {
            s += &row_deg("θ₀ (°)", f("theta0_deg"), fo.theta.a0_deg, 2);
            s += &row("θ₁ (°)", f("theta1_deg"), fo.theta.amplitude_deg[0], 2);
            s += &row_deg("β_θ (°)", f("beta_theta_deg"), sm.beta_theta_deg, 2);
        }
        s += &row_deg("θ_max (°)", f("theta_max_deg"), sm.theta_max_deg, 3);
        s += &row_deg("θ_min (°)", f("theta_min_deg"), sm.theta_min_deg, 3);
        s += &format!(
            "| pattern | figure-of-eight | {} | |\n| work | | GA {} generations / {} evaluations, NM {} iterations / {} evaluations ({}), {} simulations | |\n",
            sm.pattern.name(),
            r.ga.generations,
            r.ga.evaluations,
            r.nm.iterations,
            r.nm.evaluations,
            r.nm.stopped_by,
            r.simulations
        );
    }
    s
}

/// Mean of the power loadings of a category's optima.
pub fn mean_power_loading(results: &[&OptimizeResult]) -> f64 {
    results
        .iter()
        .map(|r| r.summary.power_loading_s_per_m)
        .sum::<f64>()
        / results.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn published_tables_are_compiled_in() {
        let p = published();
        assert_eq!(number(&p, "table_3_1", "R3", "L"), Some(1.56));
        assert!(number(&p, "table_4_3", "B3", "k_phi").is_some());
    }

    #[test]
    fn case_names_follow_m_max() {
        assert_eq!(case_name(Category::A, 17.0).as_deref(), Some("A1"));
        assert_eq!(case_name(Category::B, 21.0).as_deref(), Some("B3"));
        assert_eq!(case_name(Category::B, 27.0).as_deref(), Some("B6"));
        assert_eq!(case_name(Category::B, 22.0), None);
        assert_eq!(case_name(Category::B, 29.0), None);
    }

    #[test]
    fn rows_show_the_deviation() {
        assert_eq!(
            row("L", Some(1.0), 1.1, 2),
            "| L | 1.00 | 1.10 | +10.0 % |\n"
        );
        assert_eq!(
            row("φ₀", Some(0.0), 0.01, 2),
            "| φ₀ | 0.00 | 0.01 | +0.010 |\n"
        );
        assert_eq!(row("x", None, 2.0, 1), "| x | — | 2.0 |  |\n");
    }
}
