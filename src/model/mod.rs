//! The wing model of thesis chapter 2. Pure: numbers in, numbers out; no I/O, no clock, no ROS.
//!
//! - [`morphology`]: planform, chord moments and inertia (§2.3);
//! - [`kinematics`]: Euler angles, rotation matrices, angular velocity (§2.1);
//! - [`aero`]: quasi-steady blade-element aerodynamics (§2.4);
//! - [`dynamics`]: springs, input torque, gravity, Euler's equations, lift and power (§2.2, 2.5-2.8);
//! - [`coefficients`]: k̂φ, k̂θ, k̂ψ, M̂max (§2.6);
//! - [`limits`]: the valid range of every physical parameter, cited;
//! - [`validation`]: the one check of a parameter set against them;
//! - [`actuator`], [`waveform`], [`actuated`]: what drives the stroke when it is not the
//!   internal sinusoid (issue 12; docs/model.md §18).

pub mod actuated;
pub mod actuator;
pub mod aero;
pub mod coefficients;
pub mod dickinson;
pub mod dynamics;
pub mod kinematics;
pub mod limits;
pub mod morphology;
pub mod validation;
pub mod waveform;

pub use actuated::{ActuatedWing, Actuation, ActuatorSample};
pub use actuator::{ActuatorError, ActuatorKind, ActuatorParams, DriveValue};
pub use aero::{AeroConstants, AeroLoads, AeroModel, LiftDirection};
pub use coefficients::{CoefficientBounds, CoefficientError, Coefficients};
pub use dynamics::{STATE_LEN, State, WingModel, WingOutputs};
pub use morphology::{
    BetaChord, ChordMoments, ChordReading, Inertia, InertiaReading, Morphology, TABLE_2_1_INERTIA,
};
pub use validation::ModelError;
pub use waveform::{WaveShape, Waveform};

use serde::{Deserialize, Serialize};

/// Insect and environment data (thesis §3: fruit fly, Weis-Fogh 1973), SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Insect {
    /// m, kg (2 mg).
    pub insect_mass: f64,
    /// f, Hz (240).
    pub flap_frequency: f64,
    /// g, m/s².
    pub gravity: f64,
}

impl Default for Insect {
    fn default() -> Self {
        Self {
            insect_mass: 2.0e-6,
            flap_frequency: 240.0,
            gravity: 9.81,
        }
    }
}

/// The named readings of the damaged text, and switches for physics tests (docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModelOptions {
    /// Which chord the aerodynamics uses.
    pub chord: ChordReading,
    /// Where the inertia tensor comes from.
    pub inertia: InertiaReading,
    /// Lift direction convention (eq. 2.40).
    pub lift_direction: LiftDirection,
    /// Regularisation width of the lift switch at ω_z = 0 (0 = exact switch).
    pub switch_width: f64,
    /// Include gravity (2.67).
    pub gravity: bool,
    /// Include the aerodynamic loads (off: the undamped spring-mass system).
    pub aerodynamics: bool,
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            chord: ChordReading::default(),
            inertia: InertiaReading::default(),
            lift_direction: LiftDirection::default(),
            switch_width: 1e-3,
            gravity: true,
            aerodynamics: true,
        }
    }
}

/// Everything that defines one wing system.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct WingParameters {
    pub coefficients: Coefficients,
    pub morphology: Morphology,
    /// The inertia used when `options.inertia` is `Table` (default: Table 2.1 corrected).
    pub table_inertia: Inertia,
    pub insect: Insect,
    pub aero: AeroConstants,
    pub options: ModelOptions,
}

impl Default for Inertia {
    fn default() -> Self {
        TABLE_2_1_INERTIA
    }
}

impl WingParameters {
    /// The aerodynamic chord of the chosen reading.
    pub fn chord(&self) -> BetaChord {
        self.morphology
            .chord(self.options.chord, &self.table_inertia)
    }

    /// The inertia tensor of the chosen reading.
    pub fn inertia(&self) -> Inertia {
        match self.options.inertia {
            InertiaReading::Table => self.table_inertia,
            InertiaReading::Plate => self.morphology.plate_inertia(&self.chord()),
        }
    }

    /// Dimensional spring stiffness k = k̂ I_xx f² (2.81-2.83), N m/rad, for (k̂φ, k̂θ, k̂ψ).
    pub fn stiffness_si(&self) -> [f64; 3] {
        let s = self.inertia().ixx * self.insect.flap_frequency.powi(2);
        let c = &self.coefficients;
        [c.k_phi * s, c.k_theta * s, c.k_psi * s]
    }

    /// Torque amplitude M_max = 2π M̂ I_xx f² (2.84), N m.
    pub fn torque_amplitude_si(&self) -> f64 {
        std::f64::consts::TAU
            * self.coefficients.m_max
            * self.inertia().ixx
            * self.insect.flap_frequency.powi(2)
    }
}
