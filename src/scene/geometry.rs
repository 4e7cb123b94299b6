//! The geometry the scene draws, pure: the planform as triangles, the wing tip in the body frame
//! and the centre of pressure of the translational force. Wing frame oxyz (y along the span, z
//! along the chord, x normal to the wing), body frame OXYZ, SI.

use crate::model::WingParameters;
use crate::model::aero::AeroLoads;
use crate::model::kinematics::{self, EulerAngles};
use nalgebra::Vector3;

/// Spanwise strips of the planform mesh (two triangles each).
pub const PLANFORM_STRIPS: usize = 24;

/// The planform c(r) = c̄ ĉ(r/R) (eq. 2.20) as a triangle list in the wing plane x = 0: strip i
/// spans r̂ ∈ [i/n, (i+1)/n], leading edge at z = ẑ₀ c, trailing edge at (ẑ₀ − 1) c (as the
/// marker's outline, [`crate::msgs::convert::planform`]). 6 n points, counter-clockwise seen
/// from +x.
pub fn planform_mesh(p: &WingParameters, strips: usize) -> Vec<Vector3<f64>> {
    let n = strips.max(1);
    let chord = p.chord();
    let (r_len, c_mean) = (p.morphology.wing_length, p.morphology.mean_chord);
    let z0 = p.aero.rotation_axis_position;
    let c_at = |r_hat: f64| {
        let c = c_mean * chord.c_hat(r_hat);
        if c.is_finite() { c } else { 0.0 }
    };
    let edge = |i: usize| {
        let r_hat = i as f64 / n as f64;
        let c = c_at(r_hat);
        let y = r_hat * r_len;
        (
            Vector3::new(0.0, y, z0 * c),
            Vector3::new(0.0, y, (z0 - 1.0) * c),
        )
    };
    let mut out = Vec::with_capacity(6 * n);
    for i in 0..n {
        let ((le0, te0), (le1, te1)) = (edge(i), edge(i + 1));
        out.extend([te0, te1, le1, te0, le1, le0]);
    }
    out
}

/// Area of a triangle list (sum of its triangles), m².
pub fn mesh_area(points: &[Vector3<f64>]) -> f64 {
    points
        .chunks_exact(3)
        .map(|t| 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm())
        .sum()
}

/// The wing tip (0, R, 0) of the wing frame in the body frame: R_bw (eq. 2.1) applied to it.
pub fn tip(wing_length: f64, a: &EulerAngles) -> Vector3<f64> {
    kinematics::body_from_wing(a) * Vector3::new(0.0, wing_length, 0.0)
}

/// The point of the wing plane (x = 0) at which the translational force F_tran acting alone
/// has the model's translational moment M_tran about the root (2.56): with r = (0, y, z),
/// r × F = (y F_z, z F_x, −y F_x), so y = (M_x F_z − M_z F_x) / (F_x² + F_z²) and z = M_y / F_x.
/// For the closed-form loads y is R ∫ĉr̂³/∫ĉr̂² and z is −d̂_cop (2.51) times the chord-weighted
/// mean chord. None without translational force; z = 0 when F_x vanishes (any z then
/// gives the same moment).
pub fn centre_of_pressure(loads: &AeroLoads) -> Option<Vector3<f64>> {
    let (f, m) = (loads.force_tran, loads.moment_tran);
    let f2 = f.x * f.x + f.z * f.z;
    if !(f2 > 0.0 && f2.is_finite()) {
        return None;
    }
    let y = (m.x * f.z - m.z * f.x) / f2;
    let z = if f.x.abs() > 1e-9 * f2.sqrt() {
        m.y / f.x
    } else {
        0.0
    };
    Some(Vector3::new(0.0, y, z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::WingModel;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn the_mesh_covers_the_planform_area() {
        // ∫ c dr = c̄ R ∫ ĉ dr̂ = c̄ R for the Beta chord (ĉ has mean 1, eq. 2.20).
        let p = WingParameters::default();
        let exact = p.morphology.mean_chord * p.morphology.wing_length;
        let coarse = mesh_area(&planform_mesh(&p, PLANFORM_STRIPS));
        let fine = mesh_area(&planform_mesh(&p, 4000));
        assert!((fine - exact).abs() < 2e-3 * exact, "{fine} vs {exact}");
        assert!((coarse - exact).abs() < 3e-2 * exact, "{coarse} vs {exact}");
        assert!(
            planform_mesh(&p, 7)
                .iter()
                .all(|q| q.x == 0.0 && q.y >= 0.0)
        );
    }

    #[test]
    fn tip_at_rest_is_on_the_body_y_axis_and_stroke_turns_it() {
        let r = 2.0;
        let rest = tip(r, &EulerAngles::default());
        assert!((rest - Vector3::new(0.0, r, 0.0)).norm() < 1e-15);
        // φ turns about Z: a quarter stroke moves the tip to −X. ψ turns about the span: no move.
        let a = EulerAngles {
            phi: FRAC_PI_2,
            theta: 0.0,
            psi: 1.0,
        };
        assert!((tip(r, &a) - Vector3::new(-r, 0.0, 0.0)).norm() < 1e-12);
        // θ lifts it out of the stroke plane; the length never changes.
        let b = EulerAngles {
            phi: 0.3,
            theta: 0.2,
            psi: -0.7,
        };
        assert!((tip(r, &b).norm() - r).abs() < 1e-12);
        assert!(tip(r, &b).z > 0.0);
    }

    #[test]
    fn centre_of_pressure_gives_the_translational_moment() {
        let model = WingModel::new(WingParameters::default()).expect("model");
        let aero = model.aero();
        let (r_len, c_mean) = (
            model.params().morphology.wing_length,
            model.params().morphology.mean_chord,
        );
        for omega in [
            Vector3::new(300.0, 50.0, -900.0),
            Vector3::new(-1200.0, 0.0, 400.0),
            Vector3::new(10.0, -80.0, 2000.0),
        ] {
            let loads = aero.loads(&omega);
            let cp = centre_of_pressure(&loads).expect("a force");
            let m = cp.cross(&loads.force_tran);
            assert!(
                (m - loads.moment_tran).norm() <= 1e-12 * loads.moment_tran.norm(),
                "{m} vs {}",
                loads.moment_tran
            );
            // On the wing: along the span inside (0, R), behind the leading edge within a chord.
            assert!(cp.y > 0.3 * r_len && cp.y < r_len, "{}", cp.y);
            assert!(cp.z < 0.0 && cp.z > -2.0 * c_mean, "{}", cp.z);
        }
        assert_eq!(centre_of_pressure(&AeroLoads::default()), None);
    }
}
