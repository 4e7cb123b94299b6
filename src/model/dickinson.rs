//! Dickinson et al. (1999) translational coefficients (2.46-2.47), and their fast evaluation.
//!
//! The formulas are [`lift_coefficient`] and [`drag_coefficient`] of α. The right-hand side
//! needs them, and α itself, at every evaluation; through `acos`, `sin` and `cos` that was a
//! third of the integrator's time. [`AngleTable`] evaluates the same three functions from the
//! velocity direction without a transcendental call:
//!
//! - x = min(|ω_x|, |ω_z|) / max(|ω_x|, |ω_z|) ∈ [0, 1] is tan γ, with γ = β for |ω_z| ≤ |ω_x|
//!   and γ = π/2 − β otherwise, β = min(α, π − α) ∈ [0, π/2] (α = arccos(ω_x / W), 2.36-2.37);
//!   α = β for ω_x ≥ 0 and π − β otherwise. No square root stands before the look-up (W is
//!   only needed after it), which keeps the evaluation's critical path short;
//! - atan x and the coefficients at the four angles α(x) (two octants, two signs of ω_x) are
//!   analytic on [0, 1] (the nearest singularities of atan are at ±i), so a piecewise polynomial
//!   reproduces them to the last bits: 32 pieces of degree 7, built once by Chebyshev
//!   interpolation from the formulas.
//!
//! The tests bound the difference on dense grids: within 5e-15, the rounding noise of the formulas
//! themselves, where acos is well conditioned, and better than acos(ω_x / W) near α = 0 and π,
//! where that loses half the digits (docs/model.md §3).

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::LazyLock;

/// C_L = 0.225 + 1.58 sin(2.13α − 7.2°) (2.46; α in degrees inside the argument as printed, here
/// converted; the thesis's labels are swapped, docs/model.md §3).
pub fn lift_coefficient(alpha: f64) -> f64 {
    0.225 + 1.58 * (2.13 * alpha - 7.2_f64.to_radians()).sin()
}

/// C_D = 1.92 − 1.55 cos(2.04α − 9.82°) (2.47), see [`lift_coefficient`].
pub fn drag_coefficient(alpha: f64) -> f64 {
    1.92 - 1.55 * (2.04 * alpha - 9.82_f64.to_radians()).cos()
}

const PIECES: usize = 32;
const DEGREE: usize = 7;
const TERMS: usize = DEGREE + 1;
/// γ = atan x, then (C_L, C_D) at the four α of [`Octant`].
const FUNCTIONS: usize = 9;

/// Where (ω_x, ω_z) points: the octant fixes α from γ = atan x.
#[derive(Clone, Copy)]
enum Octant {
    /// |ω_z| ≤ |ω_x|, ω_x ≥ 0: α = γ.
    NearZero = 0,
    /// |ω_z| > |ω_x|, ω_x ≥ 0: α = π/2 − γ.
    BelowRight = 1,
    /// |ω_z| > |ω_x|, ω_x < 0: α = π/2 + γ.
    AboveRight = 2,
    /// |ω_z| ≤ |ω_x|, ω_x < 0: α = π − γ.
    NearPi = 3,
}

impl Octant {
    const ALL: [Octant; 4] = [
        Octant::NearZero,
        Octant::BelowRight,
        Octant::AboveRight,
        Octant::NearPi,
    ];

    fn alpha(self, gamma: f64) -> f64 {
        match self {
            Octant::NearZero => gamma,
            Octant::BelowRight => FRAC_PI_2 - gamma,
            Octant::AboveRight => FRAC_PI_2 + gamma,
            Octant::NearPi => PI - gamma,
        }
    }
}

/// α, C_L(α), C_D(α) from the wing-frame ω_x and ω_z, by piecewise polynomials in the tangent
/// of their smaller angle with an axis.
#[derive(Debug, Clone)]
pub struct AngleTable {
    /// Monomial coefficients in s ∈ [−1, 1] (the piece mapped), lowest first.
    coef: [[[f64; TERMS]; FUNCTIONS]; PIECES],
}

static TABLE: LazyLock<AngleTable> = LazyLock::new(AngleTable::build);

/// The shared table (built on first use, no allocation).
pub fn table() -> &'static AngleTable {
    &TABLE
}

impl AngleTable {
    fn exact(x: f64) -> [f64; FUNCTIONS] {
        let gamma = x.atan();
        let mut out = [gamma; FUNCTIONS];
        for o in Octant::ALL {
            let a = o.alpha(gamma);
            out[1 + 2 * o as usize] = lift_coefficient(a);
            out[2 + 2 * o as usize] = drag_coefficient(a);
        }
        out
    }

    fn build() -> Self {
        let mut coef = [[[0.0; TERMS]; FUNCTIONS]; PIECES];
        let half = 0.5 / PIECES as f64;
        for (i, piece) in coef.iter_mut().enumerate() {
            let centre = (2 * i + 1) as f64 * half;
            // Values at the Chebyshev points of the first kind, s_j = cos(π (j + ½) / n), less
            // the value at the centre: the sums of the transform then round on the variation
            // over the piece (~0.2), not on the values (up to 3.5).
            let at_centre = Self::exact(centre);
            let mut values = [[0.0; TERMS]; FUNCTIONS];
            for j in 0..TERMS {
                let s = (PI * (j as f64 + 0.5) / TERMS as f64).cos();
                let at = Self::exact(centre + half * s);
                for ((row, v), c) in values.iter_mut().zip(at).zip(at_centre) {
                    row[j] = v - c;
                }
            }
            for (f, out) in piece.iter_mut().enumerate() {
                *out = monomial(&chebyshev(&values[f]));
                out[0] += at_centre[f];
            }
        }
        Self { coef }
    }

    /// (α, C_L, C_D) for the wing-frame angular velocity components ω_x, ω_z, not both zero.
    #[inline]
    pub fn at(&self, wx: f64, wz: f64) -> (f64, f64, f64) {
        let (ax, az) = (wx.abs(), wz.abs());
        let octant = match (az <= ax, wx >= 0.0) {
            (true, true) => Octant::NearZero,
            (false, true) => Octant::BelowRight,
            (false, false) => Octant::AboveRight,
            (true, false) => Octant::NearPi,
        };
        let x = ax.min(az) / ax.max(az);
        let scaled = x * PIECES as f64;
        let i = (scaled as usize).min(PIECES - 1);
        let s = 2.0 * scaled - (2 * i + 1) as f64;
        let p = &self.coef[i];
        let gamma = horner(&p[0], s);
        let cl = horner(&p[1 + 2 * octant as usize], s);
        let cd = horner(&p[2 + 2 * octant as usize], s);
        (octant.alpha(gamma), cl, cd)
    }
}

/// The degree-7 polynomial by Estrin's scheme (a dependency chain of three multiply-adds instead
/// of Horner's seven: this runs at every evaluation of the right-hand side).
#[inline(always)]
fn horner(c: &[f64; TERMS], s: f64) -> f64 {
    let s2 = s * s;
    let s4 = s2 * s2;
    (c[0] + c[1] * s) + s2 * (c[2] + c[3] * s) + s4 * ((c[4] + c[5] * s) + s2 * (c[6] + c[7] * s))
}

/// Chebyshev coefficients of the interpolant through values at the first-kind points.
fn chebyshev(values: &[f64; TERMS]) -> [f64; TERMS] {
    let n = TERMS as f64;
    let mut c = [0.0; TERMS];
    for (k, ck) in c.iter_mut().enumerate() {
        let mut sum = 0.0;
        for (j, v) in values.iter().enumerate() {
            sum += v * (PI * k as f64 * (j as f64 + 0.5) / n).cos();
        }
        *ck = sum * if k == 0 { 1.0 / n } else { 2.0 / n };
    }
    c
}

/// Σ c_k T_k(s) as monomial coefficients in s.
fn monomial(c: &[f64; TERMS]) -> [f64; TERMS] {
    // T_0 = 1, T_1 = s, T_{k+1} = 2 s T_k − T_{k−1}, as coefficient rows.
    let mut out = [0.0; TERMS];
    let mut prev = [0.0; TERMS];
    let mut cur = [0.0; TERMS];
    prev[0] = 1.0;
    cur[1] = 1.0;
    for (k, ck) in c.iter().enumerate() {
        let t = match k {
            0 => prev,
            1 => cur,
            _ => {
                let mut next = [0.0; TERMS];
                for m in 1..TERMS {
                    next[m] = 2.0 * cur[m - 1];
                }
                for m in 0..TERMS {
                    next[m] -= prev[m];
                }
                prev = cur;
                cur = next;
                next
            }
        };
        for m in 0..TERMS {
            out[m] += ck * t[m];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact(wx: f64, wz: f64) -> (f64, f64, f64) {
        let w = wx.hypot(wz);
        let alpha = (wx / w).clamp(-1.0, 1.0).acos();
        (alpha, lift_coefficient(alpha), drag_coefficient(alpha))
    }

    #[test]
    fn the_angle_table_is_the_formulas_to_rounding() {
        let t = table();
        let mut worst = [0.0_f64; 3];
        let n = 200_000;
        for k in 0..=n {
            // All directions of (ω_x, ω_z), both half-planes, the axes included.
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            for r in [1e-3, 1.0, 37.0] {
                let (wx, wz) = (r * a.cos(), r * a.sin());
                let got = t.at(wx, wz);
                let want = exact(wx, wz);
                worst[0] = worst[0].max((got.0 - want.0).abs());
                worst[1] = worst[1].max((got.1 - want.1).abs());
                worst[2] = worst[2].max((got.2 - want.2).abs());
            }
        }
        eprintln!(
            "largest differences: α {:.1e}, C_L {:.1e}, C_D {:.1e}",
            worst[0], worst[1], worst[2]
        );
        // acos near ±1 is itself only as good as ω_x / W (≈ 1e-8 rad there): the table is the
        // better of the two; elsewhere both are within a few units in the last place.
        assert!(worst.iter().all(|w| *w < 2e-8), "{worst:?}");
    }

    #[test]
    fn the_table_is_exact_where_acos_is_well_conditioned() {
        let t = table();
        let mut worst = 0.0_f64;
        for k in 1..100_000 {
            let alpha = 0.05 + (PI - 0.1) * k as f64 / 100_000.0;
            let (wx, wz) = (alpha.cos(), alpha.sin());
            let (a, cl, cd) = t.at(wx, wz);
            worst = worst
                .max((a - alpha).abs())
                .max((cl - lift_coefficient(alpha)).abs())
                .max((cd - drag_coefficient(alpha)).abs());
        }
        // The formulas themselves round at a few 1e-16 (2.13 α and 2.04 α reach 6.7 rad, where
        // an ulp of the argument is 9e-16): the table is within that noise.
        assert!(worst < 5e-15, "{worst:e}");
    }

    #[test]
    fn the_table_agrees_with_the_formulas_at_the_ends() {
        let t = table();
        let (a, cl, cd) = t.at(1.0, 0.0);
        assert!(a.abs() < 5e-15);
        assert!((cl - lift_coefficient(0.0)).abs() < 5e-15);
        assert!((cd - drag_coefficient(0.0)).abs() < 5e-15);
        let (a, cl, _) = t.at(-1.0, 0.0);
        assert!((a - PI).abs() < 5e-15);
        assert!((cl - lift_coefficient(PI)).abs() < 5e-15);
        let (a, _, cd) = t.at(0.0, 1.0);
        assert!((a - PI / 2.0).abs() < 5e-15);
        assert!((cd - drag_coefficient(PI / 2.0)).abs() < 5e-15);
    }
}
