//! Quasi-steady blade-element aerodynamics, thesis §2.4 (eqs. 2.31-2.64, A.1-A.7).
//!
//! The local velocity of a strip at span r is v(r) = r (−ω_z, 0, ω_x) (2.33-2.35): its direction,
//! and so the angle of attack (2.36-2.37), the force directions (2.39-2.41) and the force
//! coefficients (2.46-2.47), do not depend on r. Every span integral therefore factors into a
//! function of ω times a chord moment ∫ ĉⁿ r̂ᵐ dr̂ ([`ChordMoments`]); [`AeroModel::loads`] uses
//! those closed forms and [`AeroModel::loads_by_strips`] integrates strip by strip, literally
//! as printed, to prove them equal (tests).

use super::morphology::{BetaChord, ChordMoments};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

pub use super::dickinson::{drag_coefficient, lift_coefficient};

/// Chordwise centre of pressure as a fraction of the local chord behind the leading edge,
/// eq. 2.51 with α in radians (in degrees it would leave the chord; docs/model.md §4).
#[inline(always)]
pub fn cop_fraction(alpha: f64) -> f64 {
    0.82 / PI * alpha.abs() + 0.05
}

/// Local angle of attack, eqs. 2.36-2.37, exactly as printed (four quadrants), α ∈ [0, π].
/// On the axes (v_x = 0 or v_z = 0) the limits of the neighbouring cases are used.
pub fn angle_of_attack_cases(vx: f64, vz: f64) -> f64 {
    let beta = vz.atan2(vx);
    if vz >= 0.0 {
        if vx >= 0.0 {
            FRAC_PI_2 - beta
        } else {
            -FRAC_PI_2 + beta
        }
    } else if vx < 0.0 {
        1.5 * PI + beta
    } else {
        FRAC_PI_2 - beta
    }
}

/// The same angle in closed form: α = arccos(v_z / |v|) = arccos(ω_x / √(ω_x² + ω_z²)).
pub fn angle_of_attack(omega: &Vector3<f64>) -> f64 {
    let w = omega.x.hypot(omega.z);
    if w == 0.0 {
        FRAC_PI_2
    } else {
        (omega.x / w).clamp(-1.0, 1.0).acos()
    }
}

/// Which side of the velocity the translational lift is on: sign(ω_z) in (2.41).
///
/// The state decides it (regularised by `switch_width`, §7) except inside a fixed step that the
/// real-time engine has split where ω_z changes sign: there each part keeps the side of the
/// interval it lies in, so that no stage of an RK4 step straddles the switch (docs/model.md §15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LiftSide {
    /// sign(ω_z) of the state, or its regularisation.
    #[default]
    FromState,
    /// As if ω_z > 0.
    Positive,
    /// As if ω_z < 0.
    Negative,
}

impl LiftSide {
    /// The side of an interval on which ω_z has the sign of `wz` (`FromState` for 0).
    pub fn of(wz: f64) -> Self {
        if wz > 0.0 {
            Self::Positive
        } else if wz < 0.0 {
            Self::Negative
        } else {
            Self::FromState
        }
    }
}

/// tanh x = ±1 to double precision beyond |x| = this: the edge of the regularised switch's band.
const SATURATED: f64 = 20.0;

/// Direction convention for the translational lift (eq. 2.40).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LiftDirection {
    /// e_L = R_y(γ) v̂: lift on the leading-edge side of the velocity, upward in hovering
    /// (docs/model.md §2).
    #[default]
    Physical,
    /// e_L = −R_y(γ) v̂ as printed: gives negative mean lift; kept only to show that.
    AsPrinted,
}

/// Constants of the aerodynamic model, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AeroConstants {
    /// ρ_air, kg/m³.
    pub air_density: f64,
    /// C_rd of eq. 2.61 (Whitney & Wood 2010: 5).
    pub rotational_damping_coefficient: f64,
    /// ẑ₀ of eq. 2.58: position of the rotation axis, 0 = leading edge.
    pub rotation_axis_position: f64,
}

impl Default for AeroConstants {
    fn default() -> Self {
        Self {
            air_density: 1.23,
            rotational_damping_coefficient: 5.0,
            rotation_axis_position: 0.0,
        }
    }
}

/// Aerodynamic loads on one wing, wing frame oxyz, SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AeroLoads {
    /// Translational force (2.48), N.
    pub force_tran: Vector3<f64>,
    /// Rotational force (2.60), N. It has no moment (thesis §2.4.2).
    pub force_rot: Vector3<f64>,
    /// Translational moment about the wing root (2.56), N m.
    pub moment_tran: Vector3<f64>,
    /// Rotational damping moment (2.64, A.5, A.7), N m.
    pub moment_rd: Vector3<f64>,
    /// Angle of attack, rad, in [0, π].
    pub alpha: f64,
}

impl AeroLoads {
    /// F_aero = F_tran + F_rot (2.32).
    #[inline]
    pub fn force(&self) -> Vector3<f64> {
        self.force_tran + self.force_rot
    }
    /// M_aero = M_tran + M_rd (2.66).
    #[inline(always)]
    pub fn moment(&self) -> Vector3<f64> {
        self.moment_tran + self.moment_rd
    }
}

/// The aerodynamic model of one wing with its chord integrals precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroModel {
    pub constants: AeroConstants,
    pub lift_direction: LiftDirection,
    /// Width δ of the regularised switch of the lift direction at ω_z = 0 (docs/model.md §7):
    /// sign(ω_z) is replaced by tanh(ω_z / (δ √(ω_x² + ω_z²))). 0 keeps the exact switch.
    pub switch_width: f64,
    /// ½ ρ c̄ R³ ∫ĉ r̂²: translational force per (rad/s)².
    k_force: f64,
    /// ½ ρ c̄ R⁴ ∫ĉ r̂³: translational moment about x, z.
    k_moment_xz: f64,
    /// ½ ρ c̄² R³ ∫ĉ² r̂²: translational moment about y (times d̂_cop).
    k_moment_y: f64,
    /// C_rot ρ c̄² R² ∫ĉ² r̂: rotational force.
    k_rot: f64,
    /// ⅛ C_rd ρ c̄⁴ R ∫ĉ⁴.
    k_rd_y: f64,
    /// ⅙ C_rd ρ c̄³ R² ∫ĉ³ r̂.
    k_rd_z: f64,
    chord: BetaChord,
    wing_length: f64,
    mean_chord: f64,
}

impl AeroModel {
    pub fn new(
        constants: AeroConstants,
        chord: BetaChord,
        wing_length: f64,
        mean_chord: f64,
        lift_direction: LiftDirection,
        switch_width: f64,
    ) -> Self {
        let m = ChordMoments::of(&chord);
        let rho = constants.air_density;
        let (r, c) = (wing_length, mean_chord);
        let c_rot = PI * (0.75 - constants.rotation_axis_position); // eq. 2.58
        let c_rd = constants.rotational_damping_coefficient;
        Self {
            constants,
            lift_direction,
            switch_width,
            k_force: 0.5 * rho * c * r.powi(3) * m.c1_r2,
            k_moment_xz: 0.5 * rho * c * r.powi(4) * m.c1_r3,
            k_moment_y: 0.5 * rho * c * c * r.powi(3) * m.c2_r2,
            k_rot: c_rot * rho * c * c * r * r * m.c2_r1,
            k_rd_y: c_rd * rho * c.powi(4) * r * m.c4_r0 / 8.0,
            k_rd_z: c_rd * rho * c.powi(3) * r * r * m.c3_r1 / 6.0,
            chord,
            wing_length,
            mean_chord,
        }
    }

    pub fn chord(&self) -> &BetaChord {
        &self.chord
    }

    /// sign(ω_z), exact or regularised; it selects the lift side (2.41: v_x = −r ω_z).
    #[inline(always)]
    fn lift_side(&self, wz: f64, w: f64, side: LiftSide) -> f64 {
        let s = if side == LiftSide::Positive {
            1.0
        } else if side == LiftSide::Negative {
            -1.0
        } else if self.switch_width > 0.0 {
            // tanh(±20) = ±1 to double precision: skip the division and the call where it is
            // saturated (x > 20 ⇔ |ω_z| > 20 δ W).
            let band = SATURATED * self.switch_width * w;
            if wz > band {
                1.0
            } else if wz < -band {
                -1.0
            } else {
                (wz / (self.switch_width * w)).tanh()
            }
        } else if wz > 0.0 {
            1.0
        } else if wz < 0.0 {
            -1.0
        } else {
            0.0
        };
        match self.lift_direction {
            LiftDirection::Physical => s,
            LiftDirection::AsPrinted => -s,
        }
    }

    /// The half-width in ω_z of the band around ω_z = 0 (any units, as ω_x, ω_z) outside which
    /// the regularised switch is exact: tanh(ω_z / (δ W)) = ±1 to double precision.
    pub fn switch_band(&self, wx: f64, wz: f64) -> f64 {
        SATURATED * self.switch_width * wx.hypot(wz)
    }

    /// Loads for wing-frame angular velocity `omega` (rad/s), closed form.
    ///
    /// With W = √(ω_x² + ω_z²): e_D = (ω_z, 0, −ω_x)/W (2.39), e_L = s (ω_x, 0, ω_z)/W (2.40-2.41
    /// with the sign of docs/model.md §2, s = sign ω_z), f = C_D e_D + C_L e_L, and
    /// F_tran = ½ρ c̄R³ ∫ĉr̂² W² f; M_tran = ½ρW² (c̄R⁴∫ĉr̂³ f_z, −d̂_cop c̄²R³∫ĉ²r̂² f_x,
    /// −c̄R⁴∫ĉr̂³ f_x) (2.49-2.56); F_rot = C_rot ρ c̄²R² ∫ĉ²r̂ W ω_y e_x (2.57-2.60, with
    /// |ω_y| sign ω_y = ω_y); M_rd = −|ω_y|ω_y (0, ⅛C_rd ρ c̄⁴R∫ĉ⁴, ⅙C_rd ρ c̄³R²∫ĉ³r̂) (A.5, A.7).
    #[inline]
    pub fn loads(&self, omega: &Vector3<f64>) -> AeroLoads {
        self.loads_on(omega, LiftSide::FromState)
    }

    /// [`Self::loads`] with the lift side given (see [`LiftSide`]).
    #[inline(always)]
    pub fn loads_on(&self, omega: &Vector3<f64>, side: LiftSide) -> AeroLoads {
        let (wx, wy, wz) = (omega.x, omega.y, omega.z);
        let rd = -wy.abs() * wy;
        let moment_rd = Vector3::new(0.0, self.k_rd_y * rd, self.k_rd_z * rd);
        let w2 = wx * wx + wz * wz;
        if w2 <= 0.0 {
            return AeroLoads {
                moment_rd,
                alpha: FRAC_PI_2,
                ..Default::default()
            };
        }
        let w = w2.sqrt();
        // α = arccos(ω_x / W) and Dickinson's C_L(α), C_D(α), without acos, sin or cos.
        let (alpha, cl, cd) = super::dickinson::table().at(wx, wz);
        let s = self.lift_side(wz, w, side);
        // W² f = W (C_D ω_z + s C_L ω_x, 0, −C_D ω_x + s C_L ω_z)
        let fx = w * (cd * wz + s * cl * wx);
        let fz = w * (-cd * wx + s * cl * wz);
        let d_cop = cop_fraction(alpha);
        AeroLoads {
            force_tran: Vector3::new(self.k_force * fx, 0.0, self.k_force * fz),
            force_rot: Vector3::new(self.k_rot * w * wy, 0.0, 0.0),
            moment_tran: Vector3::new(
                self.k_moment_xz * fz,
                -self.k_moment_y * d_cop * fx,
                -self.k_moment_xz * fx,
            ),
            moment_rd,
            alpha,
        }
    }

    /// Reference implementation: the strip-by-strip integrals of eqs. 2.33-2.64 as printed
    /// (four-case α, e_L = ±R_y(γ) v̂, r_cop, the double integral of the damping force over
    /// span and chord), by the midpoint rule with `n` strips (and `n` chordwise cells).
    pub fn loads_by_strips(&self, omega: &Vector3<f64>, n: usize) -> AeroLoads {
        let (rr, cbar) = (self.wing_length, self.mean_chord);
        let rho = self.constants.air_density;
        let c_rot = PI * (0.75 - self.constants.rotation_axis_position);
        let c_rd = self.constants.rotational_damping_coefficient;
        let mut out = AeroLoads::default();
        let dr = rr / n as f64;
        for i in 0..n {
            let r = (i as f64 + 0.5) * dr;
            let c = cbar * self.chord.c_hat(r / rr);
            // 2.33-2.35
            let v = Vector3::new(-r * omega.z, 0.0, r * omega.x);
            let speed = v.norm();
            if speed > 0.0 {
                let alpha = angle_of_attack_cases(v.x, v.z);
                out.alpha = alpha;
                let vhat = v / speed;
                let e_d = -vhat; // 2.39
                let gamma = if v.x > 0.0 { -FRAC_PI_2 } else { FRAC_PI_2 }; // 2.41
                let ry = super::kinematics::rot_y(gamma);
                let mut e_l = ry * vhat; // 2.40 without its leading minus (docs/model.md §2)
                if self.lift_direction == LiftDirection::AsPrinted {
                    e_l = -e_l;
                }
                let q = 0.5 * rho * c * speed * speed * dr;
                let df = q * (drag_coefficient(alpha) * e_d + lift_coefficient(alpha) * e_l); // 2.42-2.45
                let r_cop = Vector3::new(0.0, r, -c * cop_fraction(alpha)); // 2.49-2.51
                out.force_tran += df;
                out.moment_tran += r_cop.cross(&df); // 2.52-2.56
                // 2.57-2.59
                let sgn = if omega.y > 0.0 {
                    1.0
                } else if omega.y < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                out.force_rot += Vector3::new(
                    c_rot * rho * speed * omega.y.abs() * c * c * dr * sgn,
                    0.0,
                    0.0,
                );
            }
            // 2.61-2.64: z from −c to 0.
            let dz = c / n as f64;
            for j in 0..n {
                let z = -(j as f64 + 0.5) * dz;
                let df = Vector3::new(
                    -0.5 * c_rd * rho * omega.y.abs() * omega.y * dr * z.abs() * z * dz,
                    0.0,
                    0.0,
                );
                out.moment_rd += Vector3::new(0.0, r, z).cross(&df);
            }
        }
        out
    }
}
