//! The four regions of thesis Fig. 3.3 (§3.2) and the behaviour the thesis describes in each,
//! so that a sweep can say which cells agree.
//!
//! - region 1: k̂θ < 200 and k̂ψ < 4: "lift-to-weight ratios larger than 1.0, mean power loadings
//!   about 0.15", "erratic wing trajectory";
//! - region 2: 200 ≤ k̂θ ≤ 600: "almost no lifts", "mean power loadings almost zero";
//! - region 3: 600 < k̂θ ≤ 2010 and k̂ψ > 6: "mean power loadings about 0.25 s/m and lift-to-weight
//!   ratios about 1.4" (and a regular trajectory: R3);
//! - region 4: 1000 ≤ k̂θ ≤ 2010 and k̂ψ < 6: "low lift-to-weight ratios and low mean power
//!   loadings".
//!
//! Cells outside all four (e.g. k̂θ < 200 with k̂ψ ≥ 4, or k̂ψ = 6) are unassigned.

use crate::analysis::{Pattern, RunSummary};
use serde::Serialize;

/// The thesis region of a (k̂θ, k̂ψ) cell, if any.
pub fn thesis_region(k_theta: f64, k_psi: f64) -> Option<u8> {
    if k_theta < 200.0 && k_psi < 4.0 {
        Some(1)
    } else if (200.0..=600.0).contains(&k_theta) {
        Some(2)
    } else if k_theta > 600.0 && k_psi > 6.0 {
        Some(3)
    } else if k_theta >= 1000.0 && k_psi < 6.0 {
        Some(4)
    } else {
        None
    }
}

/// Whether a result shows the behaviour the thesis describes for its region, and if not why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionCheck {
    pub region: u8,
    pub agrees: bool,
    pub reason: String,
}

/// Quantitative reading of the thesis's words: "larger than 1.0" → L > 1; "almost no lift" →
/// L < 0.5; "about 1.4" → L > 1 (lifting) with a regular trajectory; "low" → L < 1.
pub fn check(region: u8, s: &RunSummary) -> RegionCheck {
    let l = s.lift_to_weight;
    let regular = s.pattern != Pattern::Erratic;
    let (agrees, reason) = match region {
        1 => (
            l > 1.0 && !regular,
            format!(
                "expected erratic with L > 1; got {} with L = {l:.2}",
                s.pattern.name()
            ),
        ),
        2 => (
            l < 0.5,
            format!("expected almost no lift (L < 0.5); got L = {l:.2}"),
        ),
        3 => (
            l > 1.0 && regular,
            format!(
                "expected regular with L > 1; got {} with L = {l:.2}",
                s.pattern.name()
            ),
        ),
        _ => (
            l < 1.0,
            format!("expected low lift (L < 1); got L = {l:.2}"),
        ),
    };
    RegionCheck {
        region,
        agrees,
        reason: if agrees { String::new() } else { reason },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_3_1_cases_sit_in_their_regions() {
        assert_eq!(thesis_region(70.0, 2.0), Some(1));
        assert_eq!(thesis_region(210.0, 14.0), Some(2));
        assert_eq!(thesis_region(1410.0, 8.0), Some(3));
        assert_eq!(thesis_region(1800.0, 4.0), Some(4));
        assert_eq!(thesis_region(100.0, 10.0), None);
    }
}
