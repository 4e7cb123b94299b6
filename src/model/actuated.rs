//! The wing driven through an actuator: the equations of [`super::dynamics`] with the
//! actuator's stroke torque in place of the internal sinusoid, its inertia reflected onto the
//! stroke joint and its state (the DC motor's current) integrated with the wing's. Pure.
//!
//! The reflected inertia J_r makes the stroke torque depend on φ̈, which depends on ω̇: the two
//! are solved together (flappy lags it by a step instead). With a = J⁻¹(M + τ e_Z − ω × Jω) the
//! wing's acceleration under the actuator's torque τ alone, b = J⁻¹ e_Z and φ̈ = g·ω̇ + h (the
//! derivative of φ̇ = (ω_z cos ψ − ω_x sin ψ)/cos θ):
//!   φ̈ = (g·a + h) / (1 + Ĵ_r g·b),   ω̇ = a − Ĵ_r φ̈ b.
//! The reaction −J_r φ̈ acts along e_Z like every stroke torque of the model (docs/model.md §5,
//! §8, §18).

use super::actuator::{ActuatorError, ActuatorParams, ActuatorPower, DriveValue};
use super::aero::{AeroLoads, LiftSide};
use super::dynamics::{STATE_LEN, State, WingModel, WingOutputs};
use super::kinematics::{self, JointAxes, Trig};
use super::waveform::Waveform;
use crate::solver::{Branch, OdeSystem, SwitchedSystem};
use nalgebra::Vector3;

/// The states of a driven wing for the adaptive solver: the wing's six, then the actuator's
/// (the DC motor's current in A when L > 0, else 0 and constant).
pub const ACTUATED_STATE_LEN: usize = STATE_LEN + 1;
pub type ActuatedState = [f64; ACTUATED_STATE_LEN];

/// An actuator's constants for one wing model (internal units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    params: ActuatorParams,
    /// J_r / I_xx.
    inertia_hat: f64,
    /// J_r, kg m².
    inertia: f64,
}

/// One evaluation of the driven wing, SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stage {
    /// F_Z (2.85), N.
    pub lift: f64,
    /// The torque on the wing about the stroke axis, reflected inertia included, N m.
    pub torque: f64,
    /// The actuator's current, A.
    pub current: f64,
    /// torque · φ̇, W (2.92's form).
    pub input_power: f64,
    /// φ̇, rad/s.
    pub stroke_rate: f64,
    /// φ̈, rad/s².
    pub stroke_acceleration: f64,
    /// d(actuator state)/dt̂ (A per unit t̂).
    pub state_rate: f64,
}

/// The actuator's side of one instant, SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorSample {
    pub drive: DriveValue,
    /// N m on the wing.
    pub torque: f64,
    pub current: f64,
    pub power: ActuatorPower,
    /// J.
    pub stored_energy: f64,
}

impl Actuation {
    /// Validates `params` and scales them for `model`.
    pub fn new(params: ActuatorParams, model: &WingModel) -> Result<Self, ActuatorError> {
        params.validate()?;
        let inertia = params.reflected_inertia();
        Ok(Self {
            params,
            inertia,
            inertia_hat: inertia / model.inertia().ixx,
        })
    }

    pub fn params(&self) -> &ActuatorParams {
        &self.params
    }

    /// The same actuator for another model (a new morphology or frequency).
    pub fn rescaled(&self, model: &WingModel) -> Self {
        Self {
            inertia_hat: self.inertia / model.inertia().ixx,
            ..*self
        }
    }

    /// The fastest rate the actuator brings, rad (or 1) per unit t̂: the current's R/L, and the
    /// stroke mode with the actuator's stiffness and inertia added. A fixed step keeps its step
    /// well below 1 / this, as for the springs ([`WingModel::stiffest_mode`]).
    pub fn fastest_mode(&self, model: &WingModel) -> f64 {
        let f = model.frequency();
        let stroke_inertia_hat = model.stroke_inertia_hat();
        let k_hat =
            model.coefficients().k_phi + self.params.reflected_stiffness() * model.torque_scale();
        let stroke = (k_hat / (stroke_inertia_hat + self.inertia_hat))
            .max(0.0)
            .sqrt();
        stroke.max(self.params.electrical_rate() / f)
    }

    /// The state derivative at (y, `current`) under the drive `u`, with `trig` the sines and
    /// cosines of θ = y[1] and ψ = y[2] and the lift on `side`; the joint axes and loads too.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        model: &WingModel,
        u: &DriveValue,
        y: &State,
        current: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> (JointAxes, AeroLoads, Stage) {
        let f = model.frequency();
        let scale = model.torque_scale();
        let axes = JointAxes::from_trig(trig);
        let w = Vector3::new(y[3], y[4], y[5]);
        let rates = kinematics::rates_from_omega_trig(trig, &w);
        let phi_dot = rates.phi * f;
        let load = self.params.load(u, y[0], phi_dot, current);
        let loads = model.aero_loads_si(&(w * f), side);
        let m = (loads.moment() + model.gravity_torque_si(&axes)) * scale
            + model.spring_torque(y, &axes)
            + (load.torque * scale) * axes.stroke;
        let a = model.angular_acceleration(&w, &m);
        let g = Vector3::new(-trig.sp, 0.0, trig.cp) / trig.ct;
        let h = rates.theta * (rates.phi * trig.st - rates.psi) / trig.ct;
        let (acc, phi_ddot) = if self.inertia_hat > 0.0 {
            let b = model.angular_acceleration(&Vector3::zeros(), &axes.stroke);
            let phi_ddot = (g.dot(&a) + h) / (1.0 + self.inertia_hat * g.dot(&b));
            (a - self.inertia_hat * phi_ddot * b, phi_ddot)
        } else {
            (a, g.dot(&a) + h)
        };
        *dy = [rates.phi, rates.theta, rates.psi, acc.x, acc.y, acc.z];
        let phi_ddot = phi_ddot * f * f;
        let torque = load.torque - self.inertia * phi_ddot;
        let stage = Stage {
            lift: loads.force().dot(&axes.stroke),
            torque,
            current: load.current,
            input_power: torque * phi_dot,
            stroke_rate: phi_dot,
            stroke_acceleration: phi_ddot,
            state_rate: load.state_rate / f,
        };
        (axes, loads, stage)
    }

    /// [`Self::evaluate`]'s derivative and stage only.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rhs_observed(
        &self,
        model: &WingModel,
        u: &DriveValue,
        y: &State,
        current: f64,
        trig: &Trig,
        dy: &mut State,
        side: LiftSide,
    ) -> Stage {
        self.evaluate(model, u, y, current, trig, dy, side).2
    }

    /// Observables at (t̂, y, `current`) under `u`, SI: the wing's, with the drive's torque and
    /// powers those of the actuator; and the actuator's own.
    pub fn outputs(
        &self,
        model: &WingModel,
        t_hat: f64,
        y: &State,
        current: f64,
        u: &DriveValue,
    ) -> (WingOutputs, ActuatorSample) {
        let mut o = model.outputs(t_hat, y);
        let trig = Trig::new(y[1], y[2]);
        let mut dy = [0.0; STATE_LEN];
        let (axes, _, s) = self.evaluate(model, u, y, current, &trig, &mut dy, LiftSide::FromState);
        o.input_torque = s.torque;
        o.input_power = s.input_power;
        o.input_power_mech = s.torque * axes.stroke.dot(&o.omega);
        let phi_dot = s.stroke_rate;
        let a = ActuatorSample {
            drive: *u,
            torque: s.torque,
            current: s.current,
            power: self
                .params
                .power(u, y[0], phi_dot, s.stroke_acceleration, current),
            stored_energy: self.params.stored_energy(u, y[0], phi_dot, current),
        };
        (o, a)
    }

    /// The driven wing's rest state (the current at 0).
    pub fn rest_state(model: &WingModel) -> ActuatedState {
        let mut y = [0.0; ACTUATED_STATE_LEN];
        y[..STATE_LEN].copy_from_slice(&model.rest_state());
        y
    }
}

/// The wing's six states of a driven state.
pub fn wing_state(y: &ActuatedState) -> State {
    let mut w = [0.0; STATE_LEN];
    w.copy_from_slice(&y[..STATE_LEN]);
    w
}

/// The driven wing fed a [`Waveform`], as an ODE in t̂ for the adaptive solver (the lift's side
/// from the state: the model's regularised switch, as for the internal drive).
#[derive(Debug, Clone, Copy)]
pub struct ActuatedWing<'a> {
    pub model: &'a WingModel,
    pub actuation: &'a Actuation,
    pub waveform: &'a Waveform,
}

impl ActuatedWing<'_> {
    /// The drive at t̂.
    pub fn drive(&self, t_hat: f64) -> DriveValue {
        self.waveform.at(self.model.seconds(t_hat))
    }

    /// Observables at (t̂, y), SI.
    pub fn outputs(&self, t_hat: f64, y: &ActuatedState) -> (WingOutputs, ActuatorSample) {
        self.actuation.outputs(
            self.model,
            t_hat,
            &wing_state(y),
            y[STATE_LEN],
            &self.drive(t_hat),
        )
    }
}

impl OdeSystem<ACTUATED_STATE_LEN> for ActuatedWing<'_> {
    fn rhs(&self, t_hat: f64, y: &ActuatedState, dy: &mut ActuatedState) {
        self.rhs_with(t_hat, y, &Trig::new(y[1], y[2]), dy);
    }
}

impl ActuatedWing<'_> {
    /// The right-hand side with the sines and cosines of θ and ψ given.
    #[inline]
    fn rhs_with(&self, t_hat: f64, y: &ActuatedState, trig: &Trig, dy: &mut ActuatedState) {
        let w = wing_state(y);
        let mut d = [0.0; STATE_LEN];
        let u = self.drive(t_hat);
        let s = self.actuation.rhs_observed(
            self.model,
            &u,
            &w,
            y[STATE_LEN],
            trig,
            &mut d,
            LiftSide::FromState,
        );
        dy[..STATE_LEN].copy_from_slice(&d);
        dy[STATE_LEN] = s.state_rate;
    }
}

/// A step's start for [`ActuatedWing`]'s switched form: θ, ψ and their sines and cosines,
/// carried to each stage by series as for the internal drive ([`Trig::advanced`]).
#[derive(Debug, Clone, Copy)]
pub struct ActuatedStepStart {
    theta: f64,
    psi: f64,
    trig: Trig,
}

/// The driven wing on the model's regularised switch, stepped as the internal drive is
/// ([`super::lift_switch::Regularised`]): never leaving [`Branch::Blended`], its steps held to
/// the switch's width near ω_z = 0, the trig of a step shared by its stages. The drive comes
/// from the waveform at each stage (any waveform, not only a sinusoid).
impl SwitchedSystem<ACTUATED_STATE_LEN> for ActuatedWing<'_> {
    const SWITCH: usize = super::lift_switch::OMEGA_Z;
    type Anchor = ActuatedStepStart;

    fn anchor(&self, _: f64, y: &ActuatedState) -> ActuatedStepStart {
        ActuatedStepStart {
            theta: y[1],
            psi: y[2],
            trig: Trig::new(y[1], y[2]),
        }
    }

    #[inline]
    fn rhs_on(
        &self,
        _: Branch,
        a: &ActuatedStepStart,
        t_hat: f64,
        y: &ActuatedState,
        dy: &mut ActuatedState,
    ) {
        let trig = a.trig.advanced(y[1] - a.theta, y[2] - a.psi, y[1], y[2]);
        self.rhs_with(t_hat, y, &trig, dy);
    }

    fn band(&self, _: &ActuatedState) -> f64 {
        f64::INFINITY
    }

    fn transition_width(&self, y: &ActuatedState) -> f64 {
        super::lift_switch::transition_width(self.model, y)
    }
}

/// `params` with `frequency` (Hz) as the drive frequency and time base, the springs and torque
/// amplitude kept in SI: k̂ and M̂max scale with (f₀ / f)² (2.81-2.84). A frequency sweep of
/// a physical wing is a sweep of this.
pub fn at_frequency(params: &super::WingParameters, frequency: f64) -> super::WingParameters {
    let mut p = *params;
    let r = (params.insect.flap_frequency / frequency).powi(2);
    let c = &mut p.coefficients;
    c.k_phi *= r;
    c.k_theta *= r;
    c.k_psi *= r;
    c.m_max *= r;
    p.insect.flap_frequency = frequency;
    p
}
