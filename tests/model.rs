//! The model's pieces against the thesis's equations and their closed forms:
//! morphology (2.15-2.30, Table 2.1), kinematics (2.1-2.9), aerodynamics (2.31-2.64).

use flapwing::model::aero::{
    self, AeroConstants, AeroModel, LiftDirection, angle_of_attack, angle_of_attack_cases,
};
use flapwing::model::kinematics::{
    EulerAngles, JointAxes, body_from_wing, omega_from_rates, rates_from_omega,
};
use flapwing::model::{BetaChord, Morphology, TABLE_2_1_INERTIA};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// A small deterministic generator for test inputs.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

// ---------------------------------------------------------------- morphology

#[test]
fn beta_chord_moments_match_quadrature() {
    let chord = BetaChord { p: 1.639, q: 1.141 };
    let n = 200_000;
    for (a, b) in [
        (1, 0),
        (1, 2),
        (1, 3),
        (2, 1),
        (2, 2),
        (3, 1),
        (4, 0),
        (3, 0),
    ] {
        let mut s = 0.0;
        for i in 0..n {
            let r = (i as f64 + 0.5) / n as f64;
            s += chord.c_hat(r).powi(a) * r.powi(b) / n as f64;
        }
        let m = chord.moment(a as u32, b as u32);
        assert!(
            rel(m, s) < 1e-5,
            "moment ({a},{b}): closed {m}, quadrature {s}"
        );
    }
    assert!(
        rel(chord.moment(1, 0), 1.0) < 1e-12,
        "ĉ integrates to 1 (2.16)"
    );
}

#[test]
fn printed_r1_chord_follows_eqs_2_18_and_2_22() {
    let c = BetaChord::from_r1(0.45);
    assert!(rel(c.radius_of_moment(1), 0.45) < 1e-12);
    assert!(rel(c.radius_of_moment(2), 0.929 * 0.45f64.powf(0.732)) < 1e-12);
    assert!((c.p - 1.2472).abs() < 1e-3 && (c.q - 1.5243).abs() < 1e-3);
}

#[test]
fn table_2_1_inertias_imply_a_chord_with_r1_near_0_59() {
    let m = Morphology::default();
    let c = m.chord_fitting_inertia(&TABLE_2_1_INERTIA);
    assert!(
        (c.p - 1.639).abs() < 0.005 && (c.q - 1.141).abs() < 0.005,
        "{c:?}"
    );
    assert!((c.radius_of_moment(1) - 0.5896).abs() < 0.002);
    let i = m.plate_inertia(&c);
    let t = TABLE_2_1_INERTIA;
    assert!(rel(i.iyy, t.iyy) < 0.005 && rel(i.izz, t.izz) < 0.005 && rel(i.iyz, t.iyz) < 0.005);
    // The printed r̂₁ = 0.45 reproduces none of them.
    let p = m.plate_inertia(&BetaChord::from_r1(0.45));
    assert!(rel(p.izz, t.izz) > 0.3 && rel(p.iyz, t.iyz) > 0.3);
}

#[test]
fn table_2_1_scalars() {
    let m = Morphology::default();
    // m_w = ρ_w h c̄ R = 1.57e-9 kg (printed, shifted a row: 1.6e-6 g).
    assert!(rel(m.wing_mass(), 1.5714e-9) < 1e-4);
    // AR = 2R/c̄ = 6.19 (printed "6.19 mm").
    assert!((m.aspect_ratio() - 6.186).abs() < 1e-3);
    // Eq. 3.4: k̂φ = 4π² I_zz / I_xx = 33.94, the thesis's 33.92.
    let k = 4.0 * PI * PI * TABLE_2_1_INERTIA.izz / TABLE_2_1_INERTIA.ixx;
    assert!((k - 33.92).abs() < 0.05, "{k}");
}

// ---------------------------------------------------------------- kinematics

#[test]
fn rates_and_omega_are_inverse_maps() {
    let mut g = Lcg(1);
    for _ in 0..1000 {
        let (th, ps) = (g.range(-1.4, 1.4), g.range(-3.0, 3.0));
        let r = EulerAngles {
            phi: g.range(-5.0, 5.0),
            theta: g.range(-5.0, 5.0),
            psi: g.range(-5.0, 5.0),
        };
        let w = omega_from_rates(th, ps, &r);
        let back = rates_from_omega(th, ps, &w);
        assert!((back.phi - r.phi).abs() < 1e-9);
        assert!((back.theta - r.theta).abs() < 1e-9);
        assert!((back.psi - r.psi).abs() < 1e-9);
    }
}

/// The wing-frame angular velocity of 2.7-2.9 equals vee(R_bwᵀ Ṙ_bw) of the rotation 2.1-2.4.
#[test]
fn omega_matches_rotation_matrix_derivative() {
    let mut g = Lcg(2);
    for _ in 0..100 {
        let a = EulerAngles {
            phi: g.range(-1.5, 1.5),
            theta: g.range(-1.2, 1.2),
            psi: g.range(-1.5, 1.5),
        };
        let r = EulerAngles {
            phi: g.range(-3.0, 3.0),
            theta: g.range(-3.0, 3.0),
            psi: g.range(-3.0, 3.0),
        };
        let h = 1e-6;
        let at = |s: f64| EulerAngles {
            phi: a.phi + s * r.phi,
            theta: a.theta + s * r.theta,
            psi: a.psi + s * r.psi,
        };
        let rdot: Matrix3<f64> = (body_from_wing(&at(h)) - body_from_wing(&at(-h))) / (2.0 * h);
        let skew = body_from_wing(&a).transpose() * rdot;
        let w = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
        let expect = omega_from_rates(a.theta, a.psi, &r);
        assert!(
            (w - expect).norm() < 1e-6 * (1.0 + expect.norm()),
            "{w} vs {expect}"
        );
    }
}

#[test]
fn joint_axes_are_the_body_axes_seen_from_the_wing() {
    let a = EulerAngles {
        phi: 0.3,
        theta: -0.4,
        psi: 1.1,
    };
    let rbw = body_from_wing(&a);
    let axes = JointAxes::new(a.theta, a.psi);
    assert!(
        (rbw * axes.stroke - Vector3::z()).norm() < 1e-12,
        "e_z'' = e_Z"
    );
    let ex1 = flapwing::model::kinematics::rot_z(a.phi) * Vector3::x();
    assert!(
        (rbw * axes.deviation - ex1).norm() < 1e-12,
        "e_x' = R_Z e_X"
    );
}

// ---------------------------------------------------------------- aerodynamics

fn model(lift: LiftDirection, switch_width: f64) -> AeroModel {
    let m = Morphology::default();
    AeroModel::new(
        AeroConstants::default(),
        m.chord_fitting_inertia(&TABLE_2_1_INERTIA),
        m.wing_length,
        m.mean_chord,
        lift,
        switch_width,
    )
}

#[test]
fn dickinson_coefficients_have_their_published_shape() {
    // With the labels of 2.46/2.47 swapped back: C_L peaks ≈ 1.8 near 45°, C_D ≈ 3.4 at 90°.
    let cl45 = aero::lift_coefficient(45f64.to_radians());
    let cd90 = aero::drag_coefficient(90f64.to_radians());
    assert!((cl45 - 1.8046).abs() < 1e-3, "{cl45}");
    assert!((cd90 - 3.4608).abs() < 1e-3, "{cd90}");
    assert!(aero::drag_coefficient(0.0) < 0.4 && aero::lift_coefficient(0.0).abs() < 0.05);
}

#[test]
fn centre_of_pressure_stays_on_the_chord() {
    for k in 0..=180 {
        let d = aero::cop_fraction((k as f64).to_radians());
        assert!((0.0..=1.0).contains(&d), "α = {k}°: d̂ = {d}");
    }
}

#[test]
fn angle_of_attack_cases_equal_the_closed_form() {
    let mut g = Lcg(3);
    for _ in 0..1000 {
        let w = Vector3::new(g.range(-1.0, 1.0), 0.0, g.range(-1.0, 1.0));
        let (vx, vz) = (-w.z, w.x);
        let a = angle_of_attack_cases(vx, vz);
        assert!((a - angle_of_attack(&w)).abs() < 1e-12);
        assert!((0.0..=PI).contains(&a));
    }
}

/// The closed-form chord-moment integrals equal the strip-by-strip integration of the printed
/// blade-element model (2.33-2.64), in every quadrant of the local velocity.
#[test]
fn closed_form_loads_equal_strip_integration() {
    let am = model(LiftDirection::Physical, 0.0);
    let mut g = Lcg(4);
    for _ in 0..40 {
        let w = Vector3::new(
            g.range(-3000.0, 3000.0),
            g.range(-3000.0, 3000.0),
            g.range(-3000.0, 3000.0),
        );
        let a = am.loads(&w);
        let b = am.loads_by_strips(&w, 4000);
        let fs = a.force().norm();
        let ms = a.moment_tran.norm();
        assert!(
            (a.force_tran - b.force_tran).norm() < 2e-4 * fs,
            "F_tran {w}"
        );
        assert!((a.force_rot - b.force_rot).norm() < 2e-4 * fs, "F_rot {w}");
        assert!(
            (a.moment_tran - b.moment_tran).norm() < 2e-4 * ms,
            "M_tran {w}"
        );
        assert!((a.moment_rd - b.moment_rd).norm() < 2e-4 * a.moment_rd.norm().max(1e-30));
        assert!((a.alpha - b.alpha).abs() < 1e-12);
    }
}

/// A wing translating leading edge first at a positive angle of attack gets lift upward
/// (eq. 2.40 with the sign of docs/model.md §2); as printed, downward.
#[test]
fn lift_points_up_for_a_wing_at_positive_angle_of_attack() {
    for phi_dot in [2000.0, -2000.0] {
        let alpha: f64 = 30f64.to_radians();
        // Stroke rate φ̇ with the chord pitched so the leading edge leads at α (θ = 0).
        let psi = if phi_dot > 0.0 {
            alpha - PI / 2.0
        } else {
            PI / 2.0 - alpha
        };
        let w = omega_from_rates(
            0.0,
            psi,
            &EulerAngles {
                phi: phi_dot,
                theta: 0.0,
                psi: 0.0,
            },
        );
        let axes = JointAxes::new(0.0, psi);
        let up = model(LiftDirection::Physical, 0.0).loads(&w);
        assert!((up.alpha - alpha).abs() < 1e-12);
        assert!(up.force_tran.dot(&axes.stroke) > 0.0, "φ̇ = {phi_dot}");
        let printed = model(LiftDirection::AsPrinted, 0.0).loads(&w);
        assert!(printed.force_tran.dot(&axes.stroke) < 0.0);
        // Drag opposes the motion: F · v < 0 along the stroke.
        let v_tip = Vector3::new(-w.z, 0.0, w.x);
        assert!(up.force_tran.dot(&v_tip) < 0.0);
        // The pitching moment about the leading edge turns the wing toward feathering.
        assert!(up.moment_tran.y * psi.signum() > 0.0);
    }
}

#[test]
fn rotational_damping_opposes_rotation() {
    let am = model(LiftDirection::Physical, 1e-3);
    for wy in [-500.0, 500.0] {
        let l = am.loads(&Vector3::new(0.0, wy, 0.0));
        assert!(l.moment_rd.y * wy < 0.0);
        assert_eq!(l.force_tran, Vector3::zeros());
    }
}

#[test]
fn regularised_switch_converges_to_the_exact_one() {
    let exact = model(LiftDirection::Physical, 0.0);
    let w = Vector3::new(1500.0, 300.0, 40.0);
    for (width, tol) in [(1e-2, 2e-2), (1e-3, 1e-12), (1e-4, 1e-12)] {
        let a = model(LiftDirection::Physical, width).loads(&w);
        let e = exact.loads(&w);
        assert!((a.force_tran - e.force_tran).norm() <= tol * e.force_tran.norm());
    }
}

#[test]
fn multiplied_out_rotation_equals_the_product() {
    let mut g = Lcg(5);
    for _ in 0..100 {
        let a = EulerAngles {
            phi: g.range(-3.0, 3.0),
            theta: g.range(-1.5, 1.5),
            psi: g.range(-3.0, 3.0),
        };
        let trig = flapwing::model::kinematics::Trig::new(a.theta, a.psi);
        let m = flapwing::model::kinematics::body_from_wing_trig(a.phi, &trig);
        assert!((m - body_from_wing(&a)).norm() < 1e-14);
    }
}

/// A given lift side is the state's own away from the switch, and holds the lift on that side
/// across it: the force on the other side of ω_z = 0 is the mirror of the state's (the split
/// steps of the real-time engine, docs/model.md §15).
#[test]
fn a_given_lift_side_is_the_states_away_from_the_switch() {
    use flapwing::model::aero::LiftSide;
    let a = model(LiftDirection::Physical, 1e-3);
    for (wx, wz) in [
        (300.0, 800.0),
        (-500.0, 200.0),
        (40.0, -900.0),
        (-700.0, -30.0),
    ] {
        let w = Vector3::new(wx, 120.0, wz);
        let own = if wz > 0.0 {
            LiftSide::Positive
        } else {
            LiftSide::Negative
        };
        let other = if wz > 0.0 {
            LiftSide::Negative
        } else {
            LiftSide::Positive
        };
        assert_eq!(LiftSide::of(wz), own);
        assert_eq!(a.loads_on(&w, own), a.loads(&w));
        assert_eq!(a.loads_on(&w, LiftSide::FromState), a.loads(&w));
        // On the other side only the lift term changes sign: drag and the rotational parts stay.
        let (l0, l1) = (a.loads_on(&w, own), a.loads_on(&w, other));
        assert_eq!(l0.force_rot, l1.force_rot);
        assert_eq!(l0.moment_rd, l1.moment_rd);
        assert!((l0.force_tran - l1.force_tran).norm() > 1e-3 * l0.force_tran.norm());
    }
    // Inside the regularised band the state's side is partial; a given side is not.
    let w = Vector3::new(500.0, 0.0, 1e-4);
    let inside = a.loads(&w).force_tran;
    let pos = a.loads_on(&w, LiftSide::Positive).force_tran;
    let neg = a.loads_on(&w, LiftSide::Negative).force_tran;
    assert!((inside - 0.5 * (pos + neg)).norm() < (pos - neg).norm());
    assert_eq!(LiftSide::of(0.0), LiftSide::FromState);
}
