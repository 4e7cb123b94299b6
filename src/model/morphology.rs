//! Wing morphology, thesis §2.3: the Beta-distributed chord (2.15-2.23), the chord moments the
//! blade-element integrals reduce to, and the inertia tensor of a thin uniform plate (2.24-2.30).
//! Everything in SI.

use serde::{Deserialize, Serialize};

/// ln B(a, b).
fn ln_beta(a: f64, b: f64) -> f64 {
    libm::lgamma(a) + libm::lgamma(b) - libm::lgamma(a + b)
}

/// A chord profile ĉ(r̂) = r̂^(p-1) (1-r̂)^(q-1) / B(p, q) (eq. 2.20), normalised so that
/// ∫₀¹ ĉ dr̂ = 1 (ĉ = c / c̄, eq. 2.16).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BetaChord {
    pub p: f64,
    pub q: f64,
}

impl BetaChord {
    /// Eqs. 2.18 and 2.22-2.23: r̂₂ from Ellington's fit r̂₂ = 0.929 r̂₁^0.732, then (p, q) by the
    /// method of moments.
    pub fn from_r1(r1: f64) -> Self {
        let r2 = 0.929 * r1.powf(0.732);
        Self::from_r1_r2(r1, r2)
    }

    /// Eqs. 2.22-2.23 for given r̂₁, r̂₂.
    pub fn from_r1_r2(r1: f64, r2: f64) -> Self {
        let k = r1 * (1.0 - r1) / (r2 * r2 - r1 * r1) - 1.0;
        Self {
            p: r1 * k,
            q: (1.0 - r1) * k,
        }
    }

    /// ĉ(r̂), eq. 2.20.
    pub fn c_hat(&self, r: f64) -> f64 {
        (((self.p - 1.0) * r.ln() + (self.q - 1.0) * (1.0 - r).ln()) - ln_beta(self.p, self.q))
            .exp()
    }

    /// ∫₀¹ ĉ(r̂)ⁿ r̂ᵐ dr̂ in closed form: B(n(p-1)+m+1, n(q-1)+1) / B(p,q)ⁿ.
    /// (n = 1, m = k gives r̂ₖᵏ of eq. 2.17.)
    pub fn moment(&self, n: u32, m: u32) -> f64 {
        let n = f64::from(n);
        let m = f64::from(m);
        (ln_beta(n * (self.p - 1.0) + m + 1.0, n * (self.q - 1.0) + 1.0)
            - n * ln_beta(self.p, self.q))
        .exp()
    }

    /// r̂ₖ = (∫ ĉ r̂ᵏ)^(1/k), eq. 2.17.
    pub fn radius_of_moment(&self, k: u32) -> f64 {
        self.moment(1, k).powf(1.0 / f64::from(k))
    }
}

/// The chord moments that the closed-form blade-element integrals need (see `aero`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChordMoments {
    /// ∫ ĉ r̂² = r̂₂²: translational force.
    pub c1_r2: f64,
    /// ∫ ĉ r̂³ = r̂₃³: translational moment about x and z.
    pub c1_r3: f64,
    /// ∫ ĉ² r̂²: translational moment about y (centre of pressure, 2.50).
    pub c2_r2: f64,
    /// ∫ ĉ² r̂: rotational force (2.60).
    pub c2_r1: f64,
    /// ∫ ĉ⁴: rotational damping moment about y (A.5).
    pub c4_r0: f64,
    /// ∫ ĉ³ r̂: rotational damping moment about z (A.7).
    pub c3_r1: f64,
}

impl ChordMoments {
    pub fn of(chord: &BetaChord) -> Self {
        Self {
            c1_r2: chord.moment(1, 2),
            c1_r3: chord.moment(1, 3),
            c2_r2: chord.moment(2, 2),
            c2_r1: chord.moment(2, 1),
            c4_r0: chord.moment(4, 0),
            c3_r1: chord.moment(3, 1),
        }
    }
}

/// Which chord the aerodynamics integrates over (an open reading of Table 2.1, see docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ChordReading {
    /// The chord whose plate reproduces the printed I_yy, I_zz, I_yz (p, q fitted, r̂₁ ≈ 0.59).
    #[default]
    InertiaImplied,
    /// The printed r̂₁ = 0.45 with eqs. 2.18, 2.22-2.23.
    PrintedR1,
}

impl ChordReading {
    pub fn name(self) -> &'static str {
        match self {
            Self::InertiaImplied => "inertia-implied",
            Self::PrintedR1 => "printed-r1",
        }
    }
}

/// Where the inertia tensor comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum InertiaReading {
    /// Table 2.1 as corrected (value column shifted back down one row).
    #[default]
    Table,
    /// Computed from the aerodynamic chord as a thin uniform plate (2.25-2.30).
    Plate,
}

impl InertiaReading {
    pub fn name(self) -> &'static str {
        match self {
            Self::Table => "table",
            Self::Plate => "plate",
        }
    }
}

/// Inertia tensor in the wing frame oxyz (2.24), kg m². I_xy = I_xz = 0 for a thin plate in
/// the y-z plane (2.28, 2.30); `iyz` is the tensor element, −ρ_w h ∬ y z (2.29), positive
/// because the chord lies at z < 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Inertia {
    pub ixx: f64,
    pub iyy: f64,
    pub izz: f64,
    pub iyz: f64,
}

/// Table 2.1 with the value column moved back down by one row from r̂₂ on (docs/model.md §1).
pub const TABLE_2_1_INERTIA: Inertia = Inertia {
    ixx: 6.77e-15,
    iyy: 6.53e-16,
    izz: 5.82e-15,
    iyz: 1.64e-15,
};

/// The planform and mass data of Table 2.1, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Morphology {
    /// R, m.
    pub wing_length: f64,
    /// c̄, m.
    pub mean_chord: f64,
    /// h, m.
    pub wing_thickness: f64,
    /// ρ_w, kg/m³.
    pub wing_density: f64,
    /// r̂₁ as printed.
    pub r1_hat: f64,
    /// r_com (2.68), m.
    pub com_span: f64,
    /// c_com (2.68), m: distance of the centre of mass behind the leading edge.
    pub com_chord: f64,
}

impl Default for Morphology {
    fn default() -> Self {
        Self {
            wing_length: 3.0e-3,
            mean_chord: 0.97e-3,
            wing_thickness: 4.5e-7,
            wing_density: 1200.0,
            r1_hat: 0.45,
            com_span: 1.5e-3,
            com_chord: 0.485e-3,
        }
    }
}

impl Morphology {
    /// m_w = ρ_w h c̄ R (thin uniform plate of area c̄ R).
    pub fn wing_mass(&self) -> f64 {
        self.wing_density * self.wing_thickness * self.mean_chord * self.wing_length
    }

    /// Aspect ratio AR = 2R / c̄ (Table 2.1 prints 6.19 "mm"; it is dimensionless).
    pub fn aspect_ratio(&self) -> f64 {
        2.0 * self.wing_length / self.mean_chord
    }

    /// Inertia of a thin uniform plate with chord `chord`, eqs. 2.25-2.30.
    pub fn plate_inertia(&self, chord: &BetaChord) -> Inertia {
        let m = self.wing_mass();
        let (r, c) = (self.wing_length, self.mean_chord);
        // I_zz ≈ ρh ∬ y² = m R² ∫ĉ r̂²; I_yy ≈ ρh ∬ z² = m c̄²/3 ∫ĉ³;
        // I_yz = −ρh ∬ y z = m c̄ R / 2 ∫ r̂ ĉ² (z from −c to 0); I_xx = I_yy + I_zz exactly.
        let izz = m * r * r * chord.moment(1, 2);
        let iyy = m * c * c / 3.0 * chord.moment(3, 0);
        let iyz = m * c * r / 2.0 * chord.moment(2, 1);
        Inertia {
            ixx: iyy + izz,
            iyy,
            izz,
            iyz,
        }
    }

    /// The Beta chord whose plate inertia best reproduces `target` (least squares on the
    /// relative errors of I_yy, I_zz and I_yz), found by Gauss-Newton from r̂₁ = 0.5.
    pub fn chord_fitting_inertia(&self, target: &Inertia) -> BetaChord {
        let resid = |p: f64, q: f64| -> [f64; 3] {
            let i = self.plate_inertia(&BetaChord { p, q });
            [
                i.iyy / target.iyy - 1.0,
                i.izz / target.izz - 1.0,
                i.iyz / target.iyz - 1.0,
            ]
        };
        let (mut p, mut q) = (1.5_f64, 1.5_f64);
        for _ in 0..50 {
            let r0 = resid(p, q);
            let d = 1e-7;
            let rp = resid(p + d, q);
            let rq = resid(p, q + d);
            let mut jtj = [[0.0; 2]; 2];
            let mut jtr = [0.0; 2];
            for k in 0..3 {
                let jp = (rp[k] - r0[k]) / d;
                let jq = (rq[k] - r0[k]) / d;
                jtj[0][0] += jp * jp;
                jtj[0][1] += jp * jq;
                jtj[1][1] += jq * jq;
                jtr[0] += jp * r0[k];
                jtr[1] += jq * r0[k];
            }
            jtj[1][0] = jtj[0][1];
            let det = jtj[0][0] * jtj[1][1] - jtj[0][1] * jtj[1][0];
            if det.abs() < 1e-300 {
                break;
            }
            let dp = -(jtj[1][1] * jtr[0] - jtj[0][1] * jtr[1]) / det;
            let dq = -(-jtj[1][0] * jtr[0] + jtj[0][0] * jtr[1]) / det;
            // Keep p, q > 1 (chord zero at root and tip) with a damped step.
            let mut lam = 1.0;
            while (p + lam * dp <= 1.0 || q + lam * dq <= 1.0) && lam > 1e-6 {
                lam *= 0.5;
            }
            p += lam * dp;
            q += lam * dq;
            if dp.abs() + dq.abs() < 1e-13 {
                break;
            }
        }
        BetaChord { p, q }
    }

    /// The chord of the given reading; `inertia` is the tensor the implied chord must reproduce.
    pub fn chord(&self, reading: ChordReading, inertia: &Inertia) -> BetaChord {
        match reading {
            ChordReading::PrintedR1 => BetaChord::from_r1(self.r1_hat),
            ChordReading::InertiaImplied => self.chord_fitting_inertia(inertia),
        }
    }
}
