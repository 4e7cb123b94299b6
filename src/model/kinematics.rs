//! Kinematics, thesis §2.1: the Euler angles (φ stroke, θ deviation, ψ rotation), the rotation
//! from the wing frame oxyz to the body frame OXYZ (2.1-2.4), and the wing-frame angular velocity
//! (2.5-2.9) with its inverse.

use nalgebra::{Matrix3, Vector3};

/// Stroke φ, deviation θ, rotation ψ, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EulerAngles {
    pub phi: f64,
    pub theta: f64,
    pub psi: f64,
}

/// R_Z(φ), eq. 2.2.
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// R_X(θ), eq. 2.3.
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// R_Y(ψ), eq. 2.4.
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// R_bw = R_Z(φ) R_X(θ) R_Y(ψ), eq. 2.1: maps wing-frame components to body-frame components.
pub fn body_from_wing(a: &EulerAngles) -> Matrix3<f64> {
    rot_z(a.phi) * rot_x(a.theta) * rot_y(a.psi)
}

/// R_bw from φ and precomputed sines and cosines of θ, ψ (the product 2.1 multiplied out).
#[inline]
pub fn body_from_wing_trig(phi: f64, t: &Trig) -> Matrix3<f64> {
    let (sf, cf) = phi.sin_cos();
    let (st, ct, sp, cp) = (t.st, t.ct, t.sp, t.cp);
    Matrix3::new(
        cf * cp - sf * st * sp,
        -sf * ct,
        cf * sp + sf * st * cp,
        sf * cp + cf * st * sp,
        cf * ct,
        sf * sp - cf * st * cp,
        -ct * sp,
        st,
        ct * cp,
    )
}

/// The joint axes expressed in the wing frame: e_Z (= e_z'', stroke axis), e_x' (deviation
/// axis) and e_y (rotation axis). They carry the input torque, the springs and gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAxes {
    /// e_Z in oxyz: R_bwᵀ e_Z = (−sinψ cosθ, sinθ, cosψ cosθ).
    pub stroke: Vector3<f64>,
    /// e_x' in oxyz: R_Y(ψ)ᵀ e_X = (cosψ, 0, sinψ).
    pub deviation: Vector3<f64>,
    /// e_y = (0, 1, 0).
    pub rotation: Vector3<f64>,
}

impl JointAxes {
    /// Axes for deviation θ and rotation ψ (they do not depend on φ).
    pub fn new(theta: f64, psi: f64) -> Self {
        Self::from_trig(&Trig::new(theta, psi))
    }

    /// Axes from precomputed sines and cosines.
    #[inline]
    pub fn from_trig(t: &Trig) -> Self {
        let (st, ct, sp, cp) = (t.st, t.ct, t.sp, t.cp);
        Self {
            stroke: Vector3::new(-sp * ct, st, cp * ct),
            deviation: Vector3::new(cp, 0.0, sp),
            rotation: Vector3::new(0.0, 1.0, 0.0),
        }
    }
}

/// sin/cos of θ and ψ, computed once per evaluation and shared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    pub st: f64,
    pub ct: f64,
    pub sp: f64,
    pub cp: f64,
}

impl Trig {
    #[inline]
    pub fn new(theta: f64, psi: f64) -> Self {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = psi.sin_cos();
        Self { st, ct, sp, cp }
    }

    /// The sines and cosines at (θ + dθ, ψ + dψ) from these at (θ, ψ), by the angle-sum formulas
    /// with sin d and cos d − 1 from their Taylor series (exact to rounding for |d| ≤
    /// [`SMALL_ANGLE`]); `theta`, `psi` are the new angles, used as they are beyond that. An
    /// integrator's stages move the angles by much less than that from the step's start.
    #[inline]
    pub fn advanced(&self, d_theta: f64, d_psi: f64, theta: f64, psi: f64) -> Self {
        let (st, ct) = match small_sin_cosm1(d_theta) {
            Some((s, cm1)) => (
                self.st + (self.st * cm1 + self.ct * s),
                self.ct + (self.ct * cm1 - self.st * s),
            ),
            None => theta.sin_cos(),
        };
        let (sp, cp) = match small_sin_cosm1(d_psi) {
            Some((s, cm1)) => (
                self.sp + (self.sp * cm1 + self.cp * s),
                self.cp + (self.cp * cm1 - self.sp * s),
            ),
            None => psi.sin_cos(),
        };
        Self { st, ct, sp, cp }
    }
}

/// The largest angle step [`Trig::advanced`] takes by series, rad.
pub const SMALL_ANGLE: f64 = 0.5;

/// (sin d, cos d − 1) for |d| ≤ [`SMALL_ANGLE`]: Taylor series to d¹³ and d¹⁴, whose next terms
/// are below 3e-17 and 1e-18 there (half an ulp of sin d and of 1 − cos d).
#[inline]
pub fn small_sin_cosm1(d: f64) -> Option<(f64, f64)> {
    if d.is_nan() || d.abs() > SMALL_ANGLE {
        return None;
    }
    const S: [f64; 7] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
    ];
    const C: [f64; 7] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
    ];
    let z = d * d;
    // Estrin's scheme: a shorter dependency chain than Horner's (this runs at every stage).
    let z2 = z * z;
    let z4 = z2 * z2;
    let s = (S[0] + S[1] * z) + z2 * (S[2] + S[3] * z) + z4 * ((S[4] + S[5] * z) + z2 * S[6]);
    let c = (C[0] + C[1] * z) + z2 * (C[2] + C[3] * z) + z4 * ((C[4] + C[5] * z) + z2 * C[6]);
    Some((d * s, z * c))
}

/// Wing-frame angular velocity from the Euler-angle rates, eqs. 2.7-2.9.
pub fn omega_from_rates(theta: f64, psi: f64, rates: &EulerAngles) -> Vector3<f64> {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Vector3::new(
        -rates.phi * ct * sp + rates.theta * cp,
        rates.phi * st + rates.psi,
        rates.phi * ct * cp + rates.theta * sp,
    )
}

/// Euler-angle rates from the wing-frame angular velocity: the inverse of eqs. 2.7-2.9, which the
/// state equations (state vector 3.2 holds ω, not the rates) need:
/// φ̇ = (ω_z cosψ − ω_x sinψ) / cosθ, θ̇ = ω_x cosψ + ω_z sinψ, ψ̇ = ω_y − φ̇ sinθ.
/// Singular at θ = ±π/2 (gimbal lock), which the physical range |θ| < π/2 excludes.
pub fn rates_from_omega(theta: f64, psi: f64, omega: &Vector3<f64>) -> EulerAngles {
    rates_from_omega_trig(&Trig::new(theta, psi), omega)
}

/// [`rates_from_omega`] with precomputed sines and cosines.
#[inline]
pub fn rates_from_omega_trig(t: &Trig, omega: &Vector3<f64>) -> EulerAngles {
    let (st, ct, sp, cp) = (t.st, t.ct, t.sp, t.cp);
    let phi = (omega.z * cp - omega.x * sp) / ct;
    EulerAngles {
        phi,
        theta: omega.x * cp + omega.z * sp,
        psi: omega.y - phi * st,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advanced_trig_is_libm_to_a_few_ulps() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let theta = -1.4 + 2.8 * (i as f64 / 2000.0);
            let psi = 3.0 * ((i * 7919 % 2000) as f64 / 2000.0 - 0.5);
            let from = Trig::new(theta, psi);
            for k in 0..=40 {
                let d = SMALL_ANGLE * (k as f64 / 20.0 - 1.0);
                let (dt, dp) = (d, -0.7 * d);
                let got = from.advanced(dt, dp, theta + dt, psi + dp);
                let want = Trig::new(theta + dt, psi + dp);
                for (g, w) in [
                    (got.st, want.st),
                    (got.ct, want.ct),
                    (got.sp, want.sp),
                    (got.cp, want.cp),
                ] {
                    worst = worst.max((g - w).abs());
                }
            }
        }
        assert!(worst < 1e-15, "{worst:e}");
    }

    #[test]
    fn beyond_the_small_angle_libm_is_used() {
        let from = Trig::new(0.2, -0.3);
        let got = from.advanced(0.9, -1.2, 1.1, -1.5);
        assert_eq!(got, Trig::new(1.1, -1.5));
        assert!(small_sin_cosm1(SMALL_ANGLE * 1.01).is_none());
        assert!(small_sin_cosm1(f64::NAN).is_none());
        let (s, cm1) = small_sin_cosm1(0.3).expect("series");
        assert!((s - 0.3_f64.sin()).abs() < 1e-16);
        assert!((cm1 - (0.3_f64.cos() - 1.0)).abs() < 1e-16);
    }
}
