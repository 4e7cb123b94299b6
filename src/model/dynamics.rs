//! Equations of motion, thesis §2.2 and §2.5-2.8: springs and input torque (2.10-2.14), gravity
//! (2.67-2.69), Euler's equations in the wing frame (2.65, 2.70-2.72) in the non-dimensional form
//! of §2.6 (2.73-2.84), the lift (2.85-2.89) and the power (2.92-2.93).
//!
//! Internal units: time t̂ = f t (one wingbeat of the drive = 1), angles in rad, ω̂ = ω / f, torques
//! divided by I_xx f². Everything leaving through [`WingModel::outputs`] is SI.

use super::aero::{AeroLoads, AeroModel, LiftSide};
use super::coefficients::Coefficients;
use super::kinematics::{self, EulerAngles, JointAxes, Trig};
use super::{ModelError, WingParameters};
use crate::solver::OdeSystem;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::TAU;

/// Number of states: φ, θ, ψ, ω̂_x, ω̂_y, ω̂_z (eq. 3.2).
pub const STATE_LEN: usize = 6;
/// The integrated state (eq. 3.2), non-dimensional: angles in rad, ω̂ = ω/f.
pub type State = [f64; STATE_LEN];

/// Everything observable about the wing at one instant, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WingOutputs {
    /// Time, s.
    pub time: f64,
    pub angles: EulerAngles,
    /// Euler-angle rates, rad/s.
    pub rates: EulerAngles,
    /// Wing-frame angular velocity, rad/s.
    pub omega: Vector3<f64>,
    /// Aerodynamic loads, wing frame.
    pub aero: AeroLoads,
    /// F_aero in the body frame OXYZ, N.
    pub force_body: Vector3<f64>,
    /// F_tran and F_rot in the body frame, N.
    pub force_tran_body: Vector3<f64>,
    pub force_rot_body: Vector3<f64>,
    /// F_Z = F_aero · e_Z (2.85), N, one wing.
    pub lift: f64,
    /// C_F,aero = 2 F_Z / (m g) (2.87).
    pub force_coefficient: f64,
    /// C_F,tran and C_F,rot (2.88-2.89).
    pub force_coefficient_tran: f64,
    pub force_coefficient_rot: f64,
    /// M_max cos(2π f t), N m: the actuator torque about the stroke axis.
    pub input_torque: f64,
    /// Input power as the thesis defines it, M_max cos(2πft) φ̇ (2.92), W.
    pub input_power: f64,
    /// Power of the input torque vector M e_z'' on the wing, M ω·e_Z, W (= 2.92 when θ = 0).
    pub input_power_mech: f64,
    /// ω·M_aero, ω·M_spring, ω·M_gravity, W.
    pub aero_power: f64,
    pub spring_power: f64,
    pub gravity_power: f64,
    /// ½ ωᵀ I ω, J.
    pub kinetic_energy: f64,
}

/// The wing: parameters turned into the constants of the state equations. A pure value:
/// cloning it is cheap and it can be shared between threads.
#[derive(Debug, Clone, Copy)]
pub struct WingModel {
    params: WingParameters,
    aero: AeroModel,
    /// I / I_xx.
    j: Matrix3<f64>,
    /// Inverse of the y-z block of J.
    jyz_inv: [[f64; 2]; 2],
    /// 1 / (I_xx f²): converts SI torques to internal ones.
    torque_scale: f64,
    /// m_w g, N.
    wing_weight: f64,
    /// m g / 2: the weight one wing must carry, N.
    half_weight: f64,
    /// The inertia tensor of the chosen reading (computed once: the plate reading fits a chord).
    inertia: super::Inertia,
}

impl WingModel {
    pub fn new(params: WingParameters) -> Result<Self, ModelError> {
        params.validate()?;
        let inertia = params.inertia();
        let chord = params.chord();
        let aero = AeroModel::new(
            params.aero,
            chord,
            params.morphology.wing_length,
            params.morphology.mean_chord,
            params.options.lift_direction,
            params.options.switch_width,
        );
        let ixx = inertia.ixx;
        let j = Matrix3::new(
            1.0,
            0.0,
            0.0,
            0.0,
            inertia.iyy / ixx,
            inertia.iyz / ixx,
            0.0,
            inertia.iyz / ixx,
            inertia.izz / ixx,
        );
        let (a, b, d) = (j[(1, 1)], j[(1, 2)], j[(2, 2)]);
        let det = a * d - b * b;
        if det.is_nan() || det <= 0.0 {
            // The table's tensor was checked; a plate's is positive definite but for a degenerate
            // chord.
            let singular = ModelError::Inconsistent {
                fields: "inertia_model",
                reason: "inertia: the tensor's y-z block is singular".into(),
            };
            return Err(super::validation::check_inertia(&inertia)
                .err()
                .unwrap_or(singular));
        }
        let f = params.insect.flap_frequency;
        Ok(Self {
            params,
            aero,
            j,
            jyz_inv: [[d / det, -b / det], [-b / det, a / det]],
            torque_scale: 1.0 / (ixx * f * f),
            wing_weight: params.morphology.wing_mass() * params.insect.gravity,
            half_weight: 0.5 * params.insect.insect_mass * params.insect.gravity,
            inertia,
        })
    }

    pub fn params(&self) -> &WingParameters {
        &self.params
    }

    pub fn aero(&self) -> &AeroModel {
        &self.aero
    }

    pub fn coefficients(&self) -> Coefficients {
        self.params.coefficients
    }

    /// Replaces the four coefficients (a `Copy` swap, nothing recomputed but validation).
    pub fn set_coefficients(&mut self, c: Coefficients) -> Result<(), ModelError> {
        c.validate()?;
        self.params.coefficients = c;
        Ok(())
    }

    /// 1 / (I_xx f²): SI torques to internal units.
    pub fn torque_scale(&self) -> f64 {
        self.torque_scale
    }

    /// The inertia tensor in force (computed once, at construction).
    pub fn inertia(&self) -> super::Inertia {
        self.inertia
    }

    /// M_max cos 2πft for `drive` = cos 2πt̂, N m: the internal drive's torque.
    pub fn drive_torque(&self, drive: f64) -> f64 {
        let f = self.frequency();
        self.params.coefficients.m_max * TAU * self.inertia.ixx * f * f * drive
    }

    /// Drive frequency f, Hz.
    pub fn frequency(&self) -> f64 {
        self.params.insect.flap_frequency
    }

    /// The state at rest (thesis §3.1: all six states zero).
    pub fn rest_state(&self) -> State {
        [0.0; STATE_LEN]
    }

    /// Converts non-dimensional time to seconds.
    pub fn seconds(&self, t_hat: f64) -> f64 {
        t_hat / self.frequency()
    }

    /// Spring torque in the wing frame, internal units: −(k̂φ φ e_z'' + k̂θ θ e_x' + k̂ψ ψ e_y)
    /// (2.11-2.14 with the restoring sign, docs/model.md §5).
    pub(super) fn spring_torque(&self, y: &State, axes: &JointAxes) -> Vector3<f64> {
        let c = &self.params.coefficients;
        -(c.k_phi * y[0] * axes.stroke
            + c.k_theta * y[1] * axes.deviation
            + c.k_psi * y[2] * axes.rotation)
    }

    /// Input torque 2π M̂ cos(2π t̂) e_z'' (2.10, 2.84), internal units.
    fn input_torque(&self, t_hat: f64, axes: &JointAxes) -> Vector3<f64> {
        self.input_torque_at(drive_phase(t_hat), axes)
    }

    /// [`Self::input_torque`] for a precomputed `drive` = cos(2π t̂).
    #[inline]
    fn input_torque_at(&self, drive: f64, axes: &JointAxes) -> Vector3<f64> {
        TAU * self.params.coefficients.m_max * drive * axes.stroke
    }

    /// Gravity torque r_g × F_g with F_g = −m_w g e_Z (2.67-2.69, docs/model.md §6), SI.
    pub(super) fn gravity_torque_si(&self, axes: &JointAxes) -> Vector3<f64> {
        if !self.params.options.gravity {
            return Vector3::zeros();
        }
        let m = &self.params.morphology;
        let r_g = Vector3::new(0.0, m.com_span, -m.com_chord);
        r_g.cross(&(-self.wing_weight * axes.stroke))
    }

    pub(super) fn aero_loads_si(&self, omega_si: &Vector3<f64>, side: LiftSide) -> AeroLoads {
        if self.params.options.aerodynamics {
            self.aero.loads_on(omega_si, side)
        } else {
            AeroLoads::default()
        }
    }

    /// ω̂' from J ω̂' = M̂ − ω̂ × J ω̂ (2.78-2.80).
    pub(super) fn angular_acceleration(&self, w: &Vector3<f64>, m: &Vector3<f64>) -> Vector3<f64> {
        let rhs = m - w.cross(&(self.j * w));
        let inv = &self.jyz_inv;
        Vector3::new(
            rhs.x,
            inv[0][0] * rhs.y + inv[0][1] * rhs.z,
            inv[1][0] * rhs.y + inv[1][1] * rhs.z,
        )
    }

    /// The state derivative for `drive` = cos(2π t̂), `trig` = the sines and cosines of
    /// θ = y[1], ψ = y[2] and the lift on `side`, with the pieces it was built from: the joint
    /// axes and the aerodynamic loads (SI).
    #[inline]
    fn evaluate(
        &self,
        drive: f64,
        y: &State,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (JointAxes, AeroLoads) {
        let axes = JointAxes::from_trig(trig);
        let f = self.frequency();
        let w = Vector3::new(y[3], y[4], y[5]);
        let loads = self.aero_loads_si(&(w * f), side);
        let m = (loads.moment() + self.gravity_torque_si(&axes)) * self.torque_scale
            + self.spring_torque(y, &axes)
            + self.input_torque_at(drive, &axes);
        let rates = kinematics::rates_from_omega_trig(trig, &w);
        let acc = self.angular_acceleration(&w, &m);
        *dy = [rates.phi, rates.theta, rates.psi, acc.x, acc.y, acc.z];
        (axes, loads)
    }

    /// The state derivative (as [`OdeSystem::rhs`]'s) and (F_Z in N, input power 2.92 in W) in
    /// one evaluation, for `drive` = cos(2π t̂), `trig` = the sines and cosines of θ = `y[1]` and
    /// ψ = `y[2]` (from [`Trig::new`] or [`Trig::advanced`]) and the lift on `side` (see
    /// [`LiftSide`]): the real-time stepper's evaluation. The stroke rate φ̇ is `dy[0]`
    /// (internal units).
    #[inline]
    pub fn rhs_observed(
        &self,
        drive: f64,
        y: &State,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (f64, f64) {
        let (axes, aero) = self.evaluate(drive, y, trig, dy, side);
        let (lift, torque) = self.lift_and_torque_at(drive, &axes, &aero);
        (lift, torque * (dy[0] * self.frequency()))
    }

    /// F_Z (2.85, N) and the actuator torque M_max cos 2πft (N m): the two figures the wingbeat
    /// means need, shared by [`Self::outputs`] and [`Self::lift_and_input_power`].
    fn lift_and_input_torque(&self, t_hat: f64, axes: &JointAxes, aero: &AeroLoads) -> (f64, f64) {
        self.lift_and_torque_at(drive_phase(t_hat), axes, aero)
    }

    #[inline]
    fn lift_and_torque_at(&self, drive: f64, axes: &JointAxes, aero: &AeroLoads) -> (f64, f64) {
        let f = self.frequency();
        let m_max_si = self.params.coefficients.m_max * TAU * self.inertia.ixx * f * f;
        (aero.force().dot(&axes.stroke), m_max_si * drive)
    }

    /// (F_Z in N, input power 2.92 in W) at (t̂, y): the same numbers as [`Self::outputs`]'s
    /// `lift` and `input_power`, without the rest (for wingbeat means).
    pub fn lift_and_input_power(&self, t_hat: f64, y: &State) -> (f64, f64) {
        let mut dy = [0.0; STATE_LEN];
        let trig = Trig::new(y[1], y[2]);
        self.rhs_observed(drive_phase(t_hat), y, &trig, &mut dy, LiftSide::FromState)
    }

    /// Observables at (t̂, y), SI.
    pub fn outputs(&self, t_hat: f64, y: &State) -> WingOutputs {
        let f = self.frequency();
        let trig = Trig::new(y[1], y[2]);
        let axes = JointAxes::from_trig(&trig);
        let w_hat = Vector3::new(y[3], y[4], y[5]);
        let omega = w_hat * f;
        let aero = self.aero_loads_si(&omega, LiftSide::FromState);
        let angles = EulerAngles {
            phi: y[0],
            theta: y[1],
            psi: y[2],
        };
        let r = kinematics::rates_from_omega_trig(&trig, &w_hat);
        let rates = EulerAngles {
            phi: r.phi * f,
            theta: r.theta * f,
            psi: r.psi * f,
        };
        let to_si = 1.0 / self.torque_scale;
        let spring = self.spring_torque(y, &axes) * to_si;
        let input = self.input_torque(t_hat, &axes) * to_si;
        let gravity = self.gravity_torque_si(&axes);
        let rbw = kinematics::body_from_wing_trig(y[0], &trig);
        let force = aero.force();
        let (lift, input_torque) = self.lift_and_input_torque(t_hat, &axes, &aero);
        let inertia = &self.inertia;
        let i_omega = Vector3::new(
            inertia.ixx * omega.x,
            inertia.iyy * omega.y + inertia.iyz * omega.z,
            inertia.iyz * omega.y + inertia.izz * omega.z,
        );
        WingOutputs {
            time: t_hat / f,
            angles,
            rates,
            omega,
            aero,
            force_body: rbw * force,
            force_tran_body: rbw * aero.force_tran,
            force_rot_body: rbw * aero.force_rot,
            lift,
            force_coefficient: lift / self.half_weight,
            force_coefficient_tran: aero.force_tran.dot(&axes.stroke) / self.half_weight,
            force_coefficient_rot: aero.force_rot.dot(&axes.stroke) / self.half_weight,
            input_torque,
            input_power: input_torque * rates.phi,
            input_power_mech: input.dot(&omega),
            aero_power: aero.moment().dot(&omega),
            spring_power: spring.dot(&omega),
            gravity_power: gravity.dot(&omega),
            kinetic_energy: 0.5 * omega.dot(&i_omega),
        }
    }

    /// The highest natural frequency of the springs, rad per unit t̂: max over the three joints
    /// of √(k̂ / Ĵ), Ĵ the inertia about that joint's axis at rest with the other two free
    /// (1 / (J⁻¹)ᵢᵢ: e_x for θ, e_y for ψ, e_z for φ). A fixed-step integrator keeps its step
    /// well below 1 / this (docs/model.md §15).
    pub fn stiffest_mode(&self) -> f64 {
        self.spring_modes().iter().fold(0.0_f64, |a, &b| a.max(b))
    }

    /// The natural frequencies of [`stiffest_mode`](Self::stiffest_mode) joint by joint:
    /// deviation θ, rotation ψ, stroke φ (rad per unit t̂).
    pub fn spring_modes(&self) -> [f64; 3] {
        let c = &self.params.coefficients;
        let inv = &self.jyz_inv;
        // J = diag(1, [yz block]): (J⁻¹)_xx = 1, (J⁻¹)_yy = inv[0][0], (J⁻¹)_zz = inv[1][1].
        let w2 = [c.k_theta * 1.0, c.k_psi * inv[0][0], c.k_phi * inv[1][1]];
        w2.map(|v| v.max(0.0).sqrt())
    }

    /// The inertia about the stroke axis at rest with θ and ψ free, / I_xx (1 / (J⁻¹)_zz, as in
    /// [`Self::spring_modes`]).
    pub fn stroke_inertia_hat(&self) -> f64 {
        1.0 / self.jyz_inv[1][1]
    }

    /// Stroke rate φ̇ in internal units (rad per unit t̂), from the state alone.
    pub fn stroke_rate(y: &State) -> f64 {
        let (sp, cp) = y[2].sin_cos();
        (y[5] * cp - y[3] * sp) / y[1].cos()
    }
}

impl OdeSystem<STATE_LEN> for WingModel {
    #[inline]
    fn rhs(&self, t_hat: f64, y: &State, dy: &mut State) {
        let trig = Trig::new(y[1], y[2]);
        self.evaluate(drive_phase(t_hat), y, &trig, dy, LiftSide::FromState);
    }
}

/// cos(2π t̂): the phase of the sinusoidal drive (2.10), M(t̂) = M_max · this.
#[inline]
pub fn drive_phase(t_hat: f64) -> f64 {
    (TAU * t_hat).cos()
}
