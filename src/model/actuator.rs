//! What drives the stroke axis (issue 12 §1): the thesis's own sinusoid, or an external drive
//! through an actuator. Pure: a drive value and the stroke's angle and rate in, the torque,
//! current and power breakdown out, all SI. docs/model.md §18 and docs/hil.md give the
//! equations and the sources of every default.
//!
//! - `internal`: M_max cos 2πft (2.10), the model's own drive; nothing here is used.
//! - `torque`: the drive value u₀ is the stroke torque, N·m.
//! - `dc_motor`: u₀ is the motor voltage V; a brushed motor through a gearbox (Purdue's *flappy*,
//!   `Actuator.cpp`): i = (V − k_t N φ̇)/R, or with L > 0 the state L di/dt = V − R i − k_t N φ̇;
//!   torque on the stroke η N (k_t i − b_m N φ̇ − τ_f sgn φ̇) − η N² J_m φ̈ (sgn linear in a
//!   narrow stick band, so that the equations stay continuous where the rotor starts).
//! - `piezo`: u₀ the signal, u₁ the bias rail, V; a lumped bimorph m_a ẍ + b_a ẋ + k_a x =
//!   α (u₀ − u₁/2) − F through a transmission φ = T x.
//!
//! Every number is a parameter of [`ACTUATOR_PARAMETERS`] (name, unit, range, description): the
//! params-file key, the ROS parameter and the validation are that one table.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which drive source is in force (params-file key `actuator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorKind {
    /// M_max cos 2πft from the coefficient M̂max (2.10, 2.84): the thesis's drive.
    #[default]
    Internal,
    /// The drive value is the stroke torque, N·m.
    Torque,
    /// The drive value is a DC motor's voltage, V.
    DcMotor,
    /// The drive values are a piezo bimorph's signal and bias voltages, V.
    Piezo,
}

impl ActuatorKind {
    pub const ALL: [ActuatorKind; 4] = [Self::Internal, Self::Torque, Self::DcMotor, Self::Piezo];

    /// The params-file / ROS parameter spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Internal => "internal",
            Self::Torque => "torque",
            Self::DcMotor => "dc_motor",
            Self::Piezo => "piezo",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }

    /// The unit of the drive value u₀ (and of `max_drive`).
    pub fn drive_unit(self) -> &'static str {
        match self {
            Self::Internal | Self::Torque => "N·m",
            Self::DcMotor | Self::Piezo => "V",
        }
    }
}

/// A brushed DC motor with a gearbox. Defaults: Purdue's *flappy* (Fei et al., ICRA 2019),
/// `flappy/envs/fwmav/Actuator.cpp` and `config/mav_config_list.json` (nominal robot); flappy
/// has no inductance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DcMotor {
    /// R, Ω.
    pub resistance: f64,
    /// L, H (0: the current follows the voltage at once, as in flappy).
    pub inductance: f64,
    /// k_t = k_e, N·m/A (= V·s/rad).
    pub torque_constant: f64,
    /// N, motor turns per stroke radian.
    pub gear_ratio: f64,
    /// η: the gearbox passes η of the motor's shaft torque.
    pub efficiency: f64,
    /// J_m, rotor inertia, kg·m².
    pub rotor_inertia: f64,
    /// b_m, viscous damping on the rotor, N·m·s/rad.
    pub damping: f64,
    /// τ_f, Coulomb friction on the rotor, N·m.
    pub friction: f64,
    /// Below this rotor speed (rad/s) the friction grows linearly to τ_f instead of jumping: a
    /// stick band that keeps the equations continuous where the rotor starts or reverses.
    pub friction_band: f64,
}

impl Default for DcMotor {
    fn default() -> Self {
        Self {
            resistance: 12.4,
            inductance: 0.0,
            torque_constant: 1.75e-3,
            gear_ratio: 10.0,
            efficiency: 0.85,
            rotor_inertia: 7.03e-10,
            damping: 9.74e-9,
            friction: 2e-5,
            friction_band: 1.0,
        }
    }
}

/// A piezoelectric bimorph bender as a lumped oscillator at its tip, through a transmission.
/// Defaults: a RoboBee power actuator (blocked force ≈ 75 mN and free displacement ≈ 300 µm at
/// 200 V, T ≈ 2666 rad/m; params/robobee-piezo.yaml carries the citations).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Piezo {
    /// k_a = blocked force / free displacement, N/m.
    pub stiffness: f64,
    /// m_a, effective tip mass, kg.
    pub mass: f64,
    /// b_a, tip damping, N·s/m.
    pub damping: f64,
    /// α = blocked force / drive voltage, N/V.
    pub coupling: f64,
    /// C, the capacitance the signal sees with the bias rail at 0 V (both plates), F.
    pub capacitance: f64,
    /// T = φ / x, rad/m.
    pub transmission: f64,
}

impl Default for Piezo {
    fn default() -> Self {
        Self {
            stiffness: 250.0,
            mass: 4.6e-6,
            damping: 0.0,
            coupling: 3.75e-4,
            capacitance: 5.0e-9,
            transmission: 2666.0,
        }
    }
}

/// The drive source and every constant it needs, SI. One value: the params file, the ROS
/// parameters and the recording's metadata all hold this.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActuatorParams {
    pub kind: ActuatorKind,
    pub dc: DcMotor,
    pub piezo: Piezo,
    /// Inertia of what moves with the stroke but not with the wing's rotation (spar, wing
    /// holder, transmission), on the stroke axis, kg·m²; for every external source.
    pub link_inertia: f64,
    /// |u₀| (and |u₁|) above this is refused (N·m or V, per `kind`).
    pub max_drive: f64,
    /// The driver's current limit, A: a tick that ends above it trips the drive to its safe state.
    pub max_current: f64,
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Self::for_kind(ActuatorKind::Internal)
    }
}

impl ActuatorParams {
    /// The defaults of `kind` (its limits differ: 1 mN·m, 18 V for flappy's driver, 300 V).
    pub fn for_kind(kind: ActuatorKind) -> Self {
        let (max_drive, max_current) = match kind {
            ActuatorKind::Internal | ActuatorKind::Torque => (1e-3, 1.0),
            ActuatorKind::DcMotor => (18.0, 2.0),
            ActuatorKind::Piezo => (300.0, 0.05),
        };
        Self {
            kind,
            dc: DcMotor::default(),
            piezo: Piezo::default(),
            link_inertia: 0.0,
            max_drive,
            max_current,
        }
    }

    /// The same constants driven as `kind` (a `--actuator` flag over a file's choice): the
    /// limits are `kind`'s own, since a torque limit means nothing to a voltage drive.
    pub fn as_kind(self, kind: ActuatorKind) -> Self {
        if kind == self.kind {
            return self;
        }
        let defaults = Self::for_kind(kind);
        Self {
            kind,
            max_drive: defaults.max_drive,
            max_current: defaults.max_current,
            ..self
        }
    }

    /// Is the thesis's internal sinusoid in force?
    pub fn is_internal(&self) -> bool {
        self.kind == ActuatorKind::Internal
    }

    /// Every parameter inside its range ([`ACTUATOR_PARAMETERS`]).
    pub fn validate(&self) -> Result<(), ActuatorError> {
        for p in ACTUATOR_PARAMETERS {
            p.check((p.get)(self))?;
        }
        Ok(())
    }

    /// Sets the parameter `name` to `value` after checking it against its range; a refused
    /// value changes nothing.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ActuatorError> {
        let p = ActuatorParameter::find(name).ok_or_else(|| ActuatorError::Unknown {
            name: name.to_string(),
        })?;
        p.check(value)?;
        (p.set)(self, value);
        Ok(())
    }

    /// The inertia the actuator adds on the stroke axis, kg·m²: η N² J_m (flappy multiplies
    /// the rotor's inertia torque by η with the rest), m_a / T², plus the link's.
    pub fn reflected_inertia(&self) -> f64 {
        self.link_inertia
            + match self.kind {
                ActuatorKind::Internal | ActuatorKind::Torque => 0.0,
                ActuatorKind::DcMotor => {
                    let d = &self.dc;
                    d.efficiency * d.gear_ratio * d.gear_ratio * d.rotor_inertia
                }
                ActuatorKind::Piezo => self.piezo.mass / self.piezo.transmission.powi(2),
            }
    }

    /// The stroke stiffness the actuator adds, N·m/rad: k_a / T² for the piezo, else 0.
    pub fn reflected_stiffness(&self) -> f64 {
        match self.kind {
            ActuatorKind::Piezo => self.piezo.stiffness / self.piezo.transmission.powi(2),
            _ => 0.0,
        }
    }

    /// Does the actuator carry a state of its own (the DC motor's current when L > 0)?
    pub fn has_state(&self) -> bool {
        self.kind == ActuatorKind::DcMotor && self.dc.inductance > 0.0
    }

    /// The actuator's own fastest rate, 1/s: R/L for the DC motor's current, else 0.
    pub fn electrical_rate(&self) -> f64 {
        if self.has_state() {
            self.dc.resistance / self.dc.inductance
        } else {
            0.0
        }
    }

    /// The actuator's load on the stroke at drive `u`, stroke angle `phi` (rad), rate
    /// `phi_dot` (rad/s) and state `current` (A; used when L > 0): everything but the
    /// reflected inertia's reaction, which needs φ̈ ([`Self::reflected_inertia`]).
    pub fn load(&self, u: &DriveValue, phi: f64, phi_dot: f64, current: f64) -> Load {
        match self.kind {
            ActuatorKind::Internal => Load::default(),
            ActuatorKind::Torque => Load {
                torque: u.u0,
                ..Load::default()
            },
            ActuatorKind::DcMotor => {
                let d = &self.dc;
                let back_emf = d.torque_constant * d.gear_ratio * phi_dot;
                let (i, di_dt) = if self.has_state() {
                    (
                        current,
                        (u.u0 - d.resistance * current - back_emf) / d.inductance,
                    )
                } else {
                    ((u.u0 - back_emf) / d.resistance, 0.0)
                };
                let shaft = d.torque_constant * i
                    - d.damping * d.gear_ratio * phi_dot
                    - d.friction * d.friction_shape(d.gear_ratio * phi_dot);
                Load {
                    torque: d.efficiency * d.gear_ratio * shaft,
                    current: i,
                    state_rate: di_dt,
                }
            }
            ActuatorKind::Piezo => {
                let p = &self.piezo;
                let t = p.transmission;
                let (x, x_dot) = (phi / t, phi_dot / t);
                let force = p.coupling * (u.u0 - 0.5 * u.u1) - p.damping * x_dot - p.stiffness * x;
                Load {
                    torque: force / t,
                    current: p.capacitance * (u.du0 - 0.5 * u.du1) + p.coupling * x_dot,
                    state_rate: 0.0,
                }
            }
        }
    }

    /// Energy held by the actuator and the link, J: ½ L i², the rotor's ½ J_m N² φ̇², the link's
    /// ½ J_l φ̇²; the bimorph's ½ m_a ẋ² + ½ k_a x² and its plates' charge.
    pub fn stored_energy(&self, u: &DriveValue, phi: f64, phi_dot: f64, current: f64) -> f64 {
        let link = 0.5 * self.link_inertia * phi_dot * phi_dot;
        link + match self.kind {
            ActuatorKind::Internal | ActuatorKind::Torque => 0.0,
            ActuatorKind::DcMotor => {
                let d = &self.dc;
                let w = d.gear_ratio * phi_dot;
                0.5 * d.inductance * current * current + 0.5 * d.rotor_inertia * w * w
            }
            ActuatorKind::Piezo => {
                let p = &self.piezo;
                let (x, x_dot) = (phi / p.transmission, phi_dot / p.transmission);
                let top = u.u1 - u.u0;
                0.5 * p.mass * x_dot * x_dot
                    + 0.5 * p.stiffness * x * x
                    + 0.25 * p.capacitance * (u.u0 * u.u0 + top * top)
            }
        }
    }

    /// Where the electrical power goes at one instant, with the stroke's acceleration `phi_ddot`
    /// (rad/s²). electrical = resistive + damping + friction + gear + d/dt(stored) + to_wing.
    pub fn power(
        &self,
        u: &DriveValue,
        phi: f64,
        phi_dot: f64,
        phi_ddot: f64,
        current: f64,
    ) -> ActuatorPower {
        let load = self.load(u, phi, phi_dot, current);
        let to_wing = (load.torque - self.reflected_inertia() * phi_ddot) * phi_dot;
        let mut p = ActuatorPower {
            to_wing,
            ..ActuatorPower::default()
        };
        match self.kind {
            ActuatorKind::Internal | ActuatorKind::Torque => {
                p.electrical = load.torque * phi_dot;
            }
            ActuatorKind::DcMotor => {
                let d = &self.dc;
                let w = d.gear_ratio * phi_dot;
                let i = load.current;
                let shaft = d.torque_constant * i
                    - d.rotor_inertia * d.gear_ratio * phi_ddot
                    - d.damping * w
                    - d.friction * d.friction_shape(w);
                p.electrical = u.u0 * i;
                p.resistive = d.resistance * i * i;
                p.damping = d.damping * w * w;
                p.friction = d.friction * d.friction_shape(w) * w;
                p.gear = (1.0 - d.efficiency) * shaft * w;
            }
            ActuatorKind::Piezo => {
                let pz = &self.piezo;
                let x_dot = phi_dot / pz.transmission;
                let i1 = 0.5 * pz.capacitance * (u.du1 - u.du0) - 0.5 * pz.coupling * x_dot;
                p.electrical = u.u0 * load.current + u.u1 * i1;
                p.damping = pz.damping * x_dot * x_dot;
            }
        }
        p
    }
}

impl DcMotor {
    /// The friction's direction at rotor speed `w`: sgn w (flappy's) outside the stick band,
    /// w / band inside it.
    pub fn friction_shape(&self, w: f64) -> f64 {
        if w.abs() >= self.friction_band {
            w.signum()
        } else {
            w / self.friction_band
        }
    }

    /// The stick band's rate on the stroke, 1/s, for a total stroke inertia `inertia` (kg m²):
    /// its friction slope η N² τ_f / band over the inertia.
    pub fn friction_rate(&self, inertia: f64) -> f64 {
        self.efficiency * self.gear_ratio.powi(2) * self.friction / self.friction_band / inertia
    }
}

/// The drive at one instant: u₀ (torque or signal voltage), u₁ (the piezo's bias rail) and their
/// rates (per second; 0 for a held value).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DriveValue {
    pub u0: f64,
    pub u1: f64,
    pub du0: f64,
    pub du1: f64,
}

impl DriveValue {
    /// A value held constant (zero-order hold).
    pub fn held(u0: f64, u1: f64) -> Self {
        Self {
            u0,
            u1,
            du0: 0.0,
            du1: 0.0,
        }
    }
}

/// What the actuator puts on the stroke axis, SI (reflected inertia aside).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Load {
    /// N·m.
    pub torque: f64,
    /// The drive's current, A (the signal channel's for the piezo; 0 for `torque`).
    pub current: f64,
    /// d(current)/dt of the motor's inductance state, A/s (0 without one).
    pub state_rate: f64,
}

/// The power balance of the actuator at one instant, W.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ActuatorPower {
    /// Σ u·i over the channels (for `torque`: the torque's power τ φ̇).
    pub electrical: f64,
    /// R i².
    pub resistive: f64,
    /// b_m (N φ̇)², b_a ẋ².
    pub damping: f64,
    /// τ_f |N φ̇|.
    pub friction: f64,
    /// (1 − η) × the shaft's power: what the gearbox takes (negative when back-driven).
    pub gear: f64,
    /// The torque on the wing times φ̇ (2.92's form at the stroke joint).
    pub to_wing: f64,
}

impl ActuatorPower {
    /// electrical − every loss − to_wing: the rate of change of the stored energy.
    pub fn stored_rate(&self) -> f64 {
        self.electrical - self.resistive - self.damping - self.friction - self.gear - self.to_wing
    }
}

/// An actuator parameter that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ActuatorError {
    #[error("{name} = {value} is not a finite number")]
    NotFinite { name: &'static str, value: f64 },
    #[error("{name} = {} {unit} is outside [{}, {}] {unit}", readable(*value), readable(*min), readable(*max))]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    #[error("unknown actuator parameter `{name}`")]
    Unknown { name: String },
    #[error("actuator = `{value}` is not one of internal, torque, dc_motor, piezo")]
    Kind { value: String },
}

impl ActuatorError {
    /// The parameter the error is about.
    pub fn field(&self) -> &str {
        match self {
            Self::NotFinite { name, .. } | Self::OutOfRange { name, .. } => name,
            Self::Unknown { name } => name,
            Self::Kind { .. } => "actuator",
        }
    }
}

/// A number as a person reads it: plain between 1e-3 and 1e6, else with an exponent; at most six
/// significant digits.
pub fn readable(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let s = format!("{:.*}", (5 - a.log10().floor() as i32).max(0) as usize, v);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    }
}

type Get = fn(&ActuatorParams) -> f64;
type Set = fn(&mut ActuatorParams, f64);

/// One actuator parameter: its params-file key and ROS parameter name, unit, valid range and a
/// one-line description (what a ROS parameter descriptor carries), with its place in
/// [`ActuatorParams`].
#[derive(Clone, Copy)]
pub struct ActuatorParameter {
    pub name: &'static str,
    pub unit: &'static str,
    /// Inclusive [min, max].
    pub range: [f64; 2],
    pub description: &'static str,
    pub get: Get,
    pub set: Set,
}

impl std::fmt::Debug for ActuatorParameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ActuatorParameter")
            .field("name", &self.name)
            .field("unit", &self.unit)
            .field("range", &self.range)
            .finish()
    }
}

impl ActuatorParameter {
    pub fn find(name: &str) -> Option<&'static ActuatorParameter> {
        ACTUATOR_PARAMETERS.iter().find(|p| p.name == name)
    }

    /// `value` finite and inside the range.
    pub fn check(&self, value: f64) -> Result<(), ActuatorError> {
        if !value.is_finite() {
            return Err(ActuatorError::NotFinite {
                name: self.name,
                value,
            });
        }
        let [min, max] = self.range;
        if value < min || value > max {
            return Err(ActuatorError::OutOfRange {
                name: self.name,
                value,
                min,
                max,
                unit: self.unit,
            });
        }
        Ok(())
    }
}

/// The ROS parameter / params-file key that selects the source (a string: internal, torque,
/// dc_motor, piezo).
pub const ACTUATOR_KIND_PARAMETER: &str = "actuator";

/// Every numeric actuator parameter. The ranges cover micro air vehicles from RoboBee-scale
/// piezo drives to hummingbird-scale motors with margin, and no further (a gear ratio of a
/// million, a negative inertia, a 10 kV drive are refused).
pub const ACTUATOR_PARAMETERS: &[ActuatorParameter] = &[
    ActuatorParameter {
        name: "max_drive",
        unit: "V or N·m",
        range: [1e-9, 1e4],
        description: "largest |drive value| accepted: volts (dc_motor, piezo) or N·m (torque)",
        get: |a| a.max_drive,
        set: |a, v| a.max_drive = v,
    },
    ActuatorParameter {
        name: "max_current",
        unit: "A",
        range: [1e-6, 100.0],
        description: "driver current limit: a control tick ending above it trips the drive safe",
        get: |a| a.max_current,
        set: |a, v| a.max_current = v,
    },
    ActuatorParameter {
        name: "link_inertia",
        unit: "kg·m²",
        range: [0.0, 1e-4],
        description: "inertia on the stroke axis of parts moving with the stroke only (spar, transmission)",
        get: |a| a.link_inertia,
        set: |a, v| a.link_inertia = v,
    },
    ActuatorParameter {
        name: "motor_resistance",
        unit: "Ω",
        range: [0.01, 1e4],
        description: "dc_motor: armature resistance R",
        get: |a| a.dc.resistance,
        set: |a, v| a.dc.resistance = v,
    },
    ActuatorParameter {
        name: "motor_inductance",
        unit: "H",
        range: [0.0, 1.0],
        description: "dc_motor: armature inductance L (0: no current state)",
        get: |a| a.dc.inductance,
        set: |a, v| a.dc.inductance = v,
    },
    ActuatorParameter {
        name: "motor_torque_constant",
        unit: "N·m/A",
        range: [1e-6, 1.0],
        description: "dc_motor: torque constant k_t (= back-EMF constant, V·s/rad)",
        get: |a| a.dc.torque_constant,
        set: |a, v| a.dc.torque_constant = v,
    },
    ActuatorParameter {
        name: "gear_ratio",
        unit: "1",
        range: [1.0, 1000.0],
        description: "dc_motor: gearbox ratio N, motor radians per stroke radian",
        get: |a| a.dc.gear_ratio,
        set: |a, v| a.dc.gear_ratio = v,
    },
    ActuatorParameter {
        name: "gear_efficiency",
        unit: "1",
        range: [0.01, 1.0],
        description: "dc_motor: gearbox efficiency η (fraction of the shaft torque passed on)",
        get: |a| a.dc.efficiency,
        set: |a, v| a.dc.efficiency = v,
    },
    ActuatorParameter {
        name: "rotor_inertia",
        unit: "kg·m²",
        range: [0.0, 1e-4],
        description: "dc_motor: rotor inertia J_m (reflected onto the stroke as η N² J_m)",
        get: |a| a.dc.rotor_inertia,
        set: |a, v| a.dc.rotor_inertia = v,
    },
    ActuatorParameter {
        name: "motor_damping",
        unit: "N·m·s/rad",
        range: [0.0, 1e-2],
        description: "dc_motor: viscous damping b_m on the rotor",
        get: |a| a.dc.damping,
        set: |a, v| a.dc.damping = v,
    },
    ActuatorParameter {
        name: "motor_friction",
        unit: "N·m",
        range: [0.0, 1.0],
        description: "dc_motor: Coulomb friction τ_f on the rotor",
        get: |a| a.dc.friction,
        set: |a, v| a.dc.friction = v,
    },
    ActuatorParameter {
        name: "motor_friction_band",
        unit: "rad/s",
        range: [1e-3, 1e3],
        description: "dc_motor: rotor speed below which the friction grows linearly to τ_f (stick band)",
        get: |a| a.dc.friction_band,
        set: |a, v| a.dc.friction_band = v,
    },
    ActuatorParameter {
        name: "piezo_stiffness",
        unit: "N/m",
        range: [1.0, 1e5],
        description: "piezo: bimorph tip stiffness k_a (blocked force / free displacement)",
        get: |a| a.piezo.stiffness,
        set: |a, v| a.piezo.stiffness = v,
    },
    ActuatorParameter {
        name: "piezo_mass",
        unit: "kg",
        range: [0.0, 1e-3],
        description: "piezo: effective tip mass m_a of the bimorph",
        get: |a| a.piezo.mass,
        set: |a, v| a.piezo.mass = v,
    },
    ActuatorParameter {
        name: "piezo_damping",
        unit: "N·s/m",
        range: [0.0, 10.0],
        description: "piezo: tip damping b_a",
        get: |a| a.piezo.damping,
        set: |a, v| a.piezo.damping = v,
    },
    ActuatorParameter {
        name: "piezo_coupling",
        unit: "N/V",
        range: [1e-7, 1.0],
        description: "piezo: electromechanical coupling α (blocked force per volt)",
        get: |a| a.piezo.coupling,
        set: |a, v| a.piezo.coupling = v,
    },
    ActuatorParameter {
        name: "piezo_capacitance",
        unit: "F",
        range: [0.0, 1e-5],
        description: "piezo: capacitance C seen by the signal with the bias rail at 0 V",
        get: |a| a.piezo.capacitance,
        set: |a, v| a.piezo.capacitance = v,
    },
    ActuatorParameter {
        name: "transmission_ratio",
        unit: "rad/m",
        range: [1.0, 1e5],
        description: "piezo: transmission T = stroke angle / tip displacement",
        get: |a| a.piezo.transmission,
        set: |a, v| a.piezo.transmission = v,
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_is_inside_its_range() {
        for k in ActuatorKind::ALL {
            ActuatorParams::for_kind(k).validate().unwrap();
        }
    }

    #[test]
    fn names_are_unique_and_round_trip() {
        let mut names: Vec<_> = ACTUATOR_PARAMETERS.iter().map(|p| p.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ACTUATOR_PARAMETERS.len());
        for k in ActuatorKind::ALL {
            assert_eq!(ActuatorKind::from_name(k.name()), Some(k));
        }
        let mut a = ActuatorParams::for_kind(ActuatorKind::DcMotor);
        for (i, p) in ACTUATOR_PARAMETERS.iter().enumerate() {
            let v = p.range[0] + (p.range[1] - p.range[0]) * (i as f64 + 1.0) / 40.0;
            a.set(p.name, v).unwrap();
            assert_eq!((p.get)(&a), v, "{}", p.name);
        }
    }

    #[test]
    fn a_refused_value_changes_nothing() {
        let mut a = ActuatorParams::for_kind(ActuatorKind::DcMotor);
        let before = a;
        for (name, v) in [
            ("motor_resistance", -1.0),
            ("motor_resistance", f64::NAN),
            ("gear_efficiency", 1.5),
            ("rotor_inertia", f64::INFINITY),
        ] {
            let e = a.set(name, v).unwrap_err();
            assert_eq!(e.field(), name);
        }
        assert!(matches!(
            a.set("no_such", 1.0),
            Err(ActuatorError::Unknown { .. })
        ));
        assert_eq!(a, before);
        let e = a.set("motor_resistance", 1e308).unwrap_err().to_string();
        assert!(e.contains("1e308") && e.len() < 80, "{e}");
    }

    #[test]
    fn readable_numbers() {
        assert_eq!(readable(12.4), "12.4");
        assert_eq!(readable(1e308), "1e308");
        assert_eq!(readable(7.03e-10), "7.03e-10");
        assert_eq!(readable(0.0), "0");
        assert_eq!(readable(1234567.0), "1.23457e6");
        assert_eq!(readable(0.85), "0.85");
    }

    #[test]
    fn the_dc_motor_is_flappys() {
        // flappy's Actuator.cpp: output = η N (k_t (V − k_t N ψ̇)/R − J_m N ψ̈ − b N ψ̇ − τ_f sgn ψ̇),
        // above the stick band.
        let a = ActuatorParams::for_kind(ActuatorKind::DcMotor);
        let (v, w, acc) = (9.3, 30.0, 4000.0);
        let d = a.dc;
        let i = (v - d.torque_constant * d.gear_ratio * w) / d.resistance;
        let flappy = (d.torque_constant * i
            - d.rotor_inertia * d.gear_ratio * acc
            - d.damping * d.gear_ratio * w
            - d.friction)
            * d.gear_ratio
            * d.efficiency;
        let load = a.load(&DriveValue::held(v, 0.0), 0.3, w, 0.0);
        let ours = load.torque - a.reflected_inertia() * acc;
        assert!(
            (ours - flappy).abs() < 1e-15 * flappy.abs().max(1e-6),
            "{ours} {flappy}"
        );
        assert_eq!(load.current, i);
    }

    #[test]
    fn the_power_breakdown_is_an_identity_at_rest_of_the_stored_energy() {
        // With nothing changing (held drive, φ̈ = 0 and constant current) every watt in goes out.
        let mut a = ActuatorParams::for_kind(ActuatorKind::DcMotor);
        a.link_inertia = 1e-7;
        let u = DriveValue::held(5.0, 0.0);
        let p = a.power(&u, 0.2, 40.0, 0.0, 0.0);
        assert!(p.stored_rate().abs() < 1e-12 * p.electrical.abs(), "{p:?}");
    }
}
