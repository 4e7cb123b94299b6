//! The four non-dimensional coefficients that define the system's behaviour (eqs. 2.81-2.84),
//! and their validation.

use crate::readable::Readable;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// k̂ = k / (I_xx f²) (2.81-2.83), M̂_max = M_max / (2π I_xx f²) (2.84).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coefficients {
    pub k_phi: f64,
    pub k_theta: f64,
    pub k_psi: f64,
    pub m_max: f64,
}

impl Default for Coefficients {
    /// Case R3 of Table 3.1: the regular, lifting trajectory of the parameter study.
    fn default() -> Self {
        Self {
            k_phi: 33.92,
            k_theta: 1410.0,
            k_psi: 8.0,
            m_max: 21.0,
        }
    }
}

/// A coefficient that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoefficientError {
    #[error("{field} = {} is not a finite number", Readable(*value))]
    NotFinite { field: &'static str, value: f64 },
    #[error(
        "{field} = {} is negative (a spring stiffness or torque amplitude must be >= 0)",
        Readable(*value)
    )]
    Negative { field: &'static str, value: f64 },
    #[error(
        "{field} = {} is outside the allowed range [{}, {}] (Table 4.1)",
        Readable(*value),
        Readable(*min),
        Readable(*max)
    )]
    OutOfRange {
        field: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
}

impl CoefficientError {
    /// The offending field's name.
    pub fn field(&self) -> &'static str {
        match self {
            Self::NotFinite { field, .. }
            | Self::Negative { field, .. }
            | Self::OutOfRange { field, .. } => field,
        }
    }
}

/// Ranges of Table 4.1 (k̂θ up to 50000 for the locked-deviation category A).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoefficientBounds {
    pub k_phi: [f64; 2],
    pub k_theta: [f64; 2],
    pub k_psi: [f64; 2],
    pub m_max: [f64; 2],
}

impl Default for CoefficientBounds {
    fn default() -> Self {
        Self {
            k_phi: [20.0, 200.0],
            k_theta: [30.0, 50000.0],
            k_psi: [2.0, 50.0],
            m_max: [0.0, 40.0],
        }
    }
}

impl Coefficients {
    /// Name/value pairs in a fixed order.
    pub fn fields(&self) -> [(&'static str, f64); 4] {
        [
            ("k_phi", self.k_phi),
            ("k_theta", self.k_theta),
            ("k_psi", self.k_psi),
            ("m_max", self.m_max),
        ]
    }

    /// Finite and non-negative: what the model can integrate.
    pub fn validate(&self) -> Result<(), CoefficientError> {
        for (field, value) in self.fields() {
            if !value.is_finite() {
                return Err(CoefficientError::NotFinite { field, value });
            }
            if value < 0.0 {
                return Err(CoefficientError::Negative { field, value });
            }
        }
        Ok(())
    }

    /// [`Self::validate`] and inside `bounds`: what a live command may set.
    pub fn validate_within(&self, bounds: &CoefficientBounds) -> Result<(), CoefficientError> {
        self.validate()?;
        let b = [bounds.k_phi, bounds.k_theta, bounds.k_psi, bounds.m_max];
        for ((field, value), [min, max]) in self.fields().into_iter().zip(b) {
            if value < min || value > max {
                return Err(CoefficientError::OutOfRange {
                    field,
                    value,
                    min,
                    max,
                });
            }
        }
        Ok(())
    }
}
