//! The one check of a wing system's parameters: every physical parameter inside its documented
//! range ([`limits`]), then the consistency of those that must fit together (aspect ratio, a thin
//! plate, the centre of mass on the wing, an inertia tensor that a thin wing can have). Files,
//! flags, commands and ROS parameters all come through [`WingParameters::validate`].

use super::limits::{self, CountLimit, Limit};
use super::{CoefficientError, Inertia, WingParameters};
use crate::readable::Readable;
use thiserror::Error;

/// A model parameter, or a set of them, that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error(transparent)]
    Coefficient(#[from] CoefficientError),
    /// Outside its documented range, or not a number.
    #[error("{}", out_of_range(limit, *value))]
    OutOfRange { limit: &'static Limit, value: f64 },
    /// A count (steps, samples) outside its documented range.
    #[error(
        "{} = {value} is outside its valid range [{}, {}] ({})",
        limit.name,
        limit.min,
        limit.max,
        limit.why
    )]
    CountOutOfRange {
        limit: &'static CountLimit,
        value: u64,
    },
    /// Parameters each inside their range that together describe no wing.
    #[error("{reason}")]
    Inconsistent {
        /// The parameters involved, comma-separated.
        fields: &'static str,
        reason: String,
    },
}

fn out_of_range(limit: &Limit, value: f64) -> String {
    let verdict = if value.is_nan() {
        "is not a number in"
    } else {
        "is outside"
    };
    format!(
        "{} = {} {verdict} its valid range {} ({})",
        limit.name,
        limit.value_text(value),
        limit.range_text(),
        limit.why
    )
}

/// Checks a count against its range.
pub fn check_count(limit: &'static CountLimit, value: u64) -> Result<(), ModelError> {
    if limit.contains(value) {
        Ok(())
    } else {
        Err(ModelError::CountOutOfRange { limit, value })
    }
}

/// "6.77e-15 kg m²".
fn kgm2(v: f64) -> String {
    format!("{} kg m²", Readable(v))
}

impl WingParameters {
    /// The range-checked parameters with their values, in parameter-file order.
    fn ranged(&self) -> [(&'static Limit, f64); 18] {
        let m = &self.morphology;
        let i = &self.table_inertia;
        [
            (&limits::FLAP_FREQUENCY, self.insect.flap_frequency),
            (&limits::INSECT_MASS, self.insect.insect_mass),
            (&limits::GRAVITY, self.insect.gravity),
            (&limits::WING_LENGTH, m.wing_length),
            (&limits::MEAN_CHORD, m.mean_chord),
            (&limits::WING_THICKNESS, m.wing_thickness),
            (&limits::WING_DENSITY, m.wing_density),
            (&limits::R1_HAT, m.r1_hat),
            (&limits::COM_SPAN, m.com_span),
            (&limits::COM_CHORD, m.com_chord),
            (&limits::INERTIA_XX, i.ixx),
            (&limits::INERTIA_YY, i.iyy),
            (&limits::INERTIA_ZZ, i.izz),
            (&limits::INERTIA_YZ, i.iyz),
            (&limits::AIR_DENSITY, self.aero.air_density),
            (
                &limits::ROTATIONAL_DAMPING_COEFFICIENT,
                self.aero.rotational_damping_coefficient,
            ),
            (
                &limits::ROTATION_AXIS_POSITION,
                self.aero.rotation_axis_position,
            ),
            (&limits::SWITCH_WIDTH, self.options.switch_width),
        ]
    }

    /// Checks every parameter against its range (docs/model.md §17), then their consistency.
    /// The coefficients are checked for what the model can integrate (finite, >= 0); the live
    /// bounds of Table 4.1 are [`CoefficientBounds`](super::CoefficientBounds)'.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.coefficients.validate()?;
        for (limit, value) in self.ranged() {
            if !limit.contains(value) {
                return Err(ModelError::OutOfRange { limit, value });
            }
        }
        self.check_planform()?;
        check_inertia(&self.table_inertia)
    }

    fn check_planform(&self) -> Result<(), ModelError> {
        let m = &self.morphology;
        let ar = m.aspect_ratio();
        if !limits::ASPECT_RATIO.contains(ar) {
            return Err(ModelError::Inconsistent {
                fields: "wing_length, mean_chord",
                reason: format!(
                    "aspect ratio 2R/c̄ = 2 × {} / {} = {} is outside its valid range {} ({})",
                    limits::WING_LENGTH.value_text(m.wing_length),
                    limits::MEAN_CHORD.value_text(m.mean_chord),
                    Readable(ar),
                    limits::ASPECT_RATIO.range_text(),
                    limits::ASPECT_RATIO.why
                ),
            });
        }
        if m.wing_thickness > limits::THIN_PLATE_THICKNESS * m.mean_chord {
            return Err(ModelError::Inconsistent {
                fields: "wing_thickness, mean_chord",
                reason: format!(
                    "wing_thickness = {} is more than {} of mean_chord = {}: the model's wing \
                     is a thin plate (eqs. 2.25-2.30)",
                    limits::WING_THICKNESS.value_text(m.wing_thickness),
                    Readable(limits::THIN_PLATE_THICKNESS),
                    limits::MEAN_CHORD.value_text(m.mean_chord)
                ),
            });
        }
        for (field, value, bound, of) in [
            ("com_span", m.com_span, m.wing_length, "wing_length"),
            ("com_chord", m.com_chord, m.mean_chord, "mean_chord"),
        ] {
            if value > bound {
                return Err(ModelError::Inconsistent {
                    fields: if field == "com_span" {
                        "com_span, wing_length"
                    } else {
                        "com_chord, mean_chord"
                    },
                    reason: format!(
                        "{field} = {} m lies off the wing: it must be at most {of} = {} m",
                        Readable(value),
                        Readable(bound)
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The tensor of a thin wing in the y-z plane: its y-z block positive definite, and its principal
/// moments obeying the triangle inequality, at its limit I_xx = I_yy + I_zz for a plate (within
/// [`limits::THIN_PLATE_TOLERANCE`]).
pub fn check_inertia(i: &Inertia) -> Result<(), ModelError> {
    let fields = "inertia_xx, inertia_yy, inertia_zz, inertia_yz";
    let det = i.iyy * i.izz - i.iyz * i.iyz;
    if det.is_nan() || det <= 0.0 {
        return Err(ModelError::Inconsistent {
            fields,
            reason: format!(
                "inertia: I_yy I_zz = {} (kg m²)² is not above I_yz² = {} (kg m²)²: the tensor's \
                 y-z block is not positive definite, so no body has it",
                Readable(i.iyy * i.izz),
                Readable(i.iyz * i.iyz)
            ),
        });
    }
    let tol = limits::THIN_PLATE_TOLERANCE;
    let in_plane = i.iyy + i.izz;
    if (i.ixx - in_plane).abs() > tol * in_plane {
        return Err(ModelError::Inconsistent {
            fields,
            reason: format!(
                "inertia: I_xx = {} is not I_yy + I_zz = {} within {} %: the principal moments \
                 of a thin wing in the y-z plane obey the triangle inequality at its limit, \
                 I_xx = I_yy + I_zz (Table 2.1's own tensor is 4.6 % over)",
                kgm2(i.ixx),
                kgm2(in_plane),
                Readable(100.0 * tol)
            ),
        });
    }
    let principal = principal_moments(i);
    let sum: f64 = principal.iter().sum();
    if let Some(big) = principal.iter().find(|&&l| l > (1.0 + tol) * (sum - l)) {
        return Err(ModelError::Inconsistent {
            fields,
            reason: format!(
                "inertia: the principal moments {}, {} and {} kg m² break the triangle \
                 inequality: {} is more than {} % over the sum of the other two",
                Readable(principal[0]),
                Readable(principal[1]),
                Readable(principal[2]),
                kgm2(*big),
                Readable(100.0 * tol)
            ),
        });
    }
    Ok(())
}

/// The principal moments: I_xx (x is a principal axis, I_xy = I_xz = 0) and the eigenvalues of
/// the y-z block.
pub fn principal_moments(i: &Inertia) -> [f64; 3] {
    let mean = 0.5 * (i.iyy + i.izz);
    let r = (0.25 * (i.izz - i.iyy).powi(2) + i.iyz * i.iyz).sqrt();
    [i.ixx, mean + r, mean - r]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Coefficients, TABLE_2_1_INERTIA};

    /// The parameters with the range-checked field `name` set to `v`.
    fn with(name: &str, v: f64) -> WingParameters {
        let mut p = WingParameters::default();
        let m = &mut p.morphology;
        let i = &mut p.table_inertia;
        match name {
            "flap_frequency" => p.insect.flap_frequency = v,
            "insect_mass" => p.insect.insect_mass = v,
            "gravity" => p.insect.gravity = v,
            "wing_length" => m.wing_length = v,
            "mean_chord" => m.mean_chord = v,
            "wing_thickness" => m.wing_thickness = v,
            "wing_density" => m.wing_density = v,
            "r1_hat" => m.r1_hat = v,
            "com_span" => m.com_span = v,
            "com_chord" => m.com_chord = v,
            "inertia_xx" => i.ixx = v,
            "inertia_yy" => i.iyy = v,
            "inertia_zz" => i.izz = v,
            "inertia_yz" => i.iyz = v,
            "air_density" => p.aero.air_density = v,
            "rotational_damping_coefficient" => p.aero.rotational_damping_coefficient = v,
            "rotation_axis_position" => p.aero.rotation_axis_position = v,
            "switch_width" => p.options.switch_width = v,
            other => panic!("no parameter {other}"),
        }
        p
    }

    /// A tensor of a thin wing with element `name` at `v` (the bounds of the inertia's ranges).
    fn tensor_at(name: &str, v: f64) -> Option<Inertia> {
        let i = |ixx, iyy, izz, iyz| Inertia { ixx, iyy, izz, iyz };
        Some(match (name, v) {
            ("inertia_xx", v) if v < 1e-10 => i(v, 2e-20, 1e-18, 0.0),
            ("inertia_xx", v) => i(v, 1e-5, 9e-5, 1e-5),
            ("inertia_yy", v) if v < 1e-10 => i(1.01e-18, v, 1e-18, 0.0),
            ("inertia_yy", v) => i(1e-4, v, 2e-6, 0.0),
            ("inertia_zz", v) if v < 1e-10 => i(1.01e-18, 1e-20, v, 0.0),
            ("inertia_zz", v) => i(1e-4, 2e-6, v, 0.0),
            ("inertia_yz", v) if v > 0.0 => i(1e-4, 5.1e-5, 5.1e-5, v),
            _ => return None,
        })
    }

    /// A wing that is consistent with parameter `limit.name` at `v`: the planform moved with it
    /// (the thesis's aspect ratio kept where the ranges allow), the centre of mass kept on the
    /// wing, and a thin wing's tensor for the inertia's bounds.
    fn consistent_at(limit: &Limit, v: f64) -> WingParameters {
        let mut p = with(limit.name, v);
        let ar = WingParameters::default().morphology.aspect_ratio();
        let m = &mut p.morphology;
        let chord = |r: f64| (2.0 * r / ar).clamp(limits::MEAN_CHORD.min, limits::MEAN_CHORD.max);
        let length =
            |c: f64| (c * ar / 2.0).clamp(limits::WING_LENGTH.min, limits::WING_LENGTH.max);
        match limit.name {
            "wing_length" => m.mean_chord = chord(v),
            "mean_chord" => m.wing_length = length(v),
            "com_span" => {
                m.wing_length = m.wing_length.max(v);
                m.mean_chord = chord(m.wing_length);
            }
            "com_chord" => {
                m.mean_chord = m.mean_chord.max(v);
                m.wing_length = length(m.mean_chord);
            }
            "wing_thickness" => {
                // A hair over the thin-plate limit, so that rounding cannot cross it.
                m.mean_chord = m
                    .mean_chord
                    .max(v / limits::THIN_PLATE_THICKNESS * (1.0 + 1e-12));
                m.wing_length = length(m.mean_chord);
            }
            _ => {}
        }
        if limit.name != "com_span" {
            m.com_span = m.com_span.min(m.wing_length);
        }
        if limit.name != "com_chord" {
            m.com_chord = m.com_chord.min(m.mean_chord);
        }
        if let Some(t) = tensor_at(limit.name, v) {
            p.table_inertia = t;
        }
        p
    }

    #[test]
    fn every_parameter_at_its_bounds_is_valid_and_just_past_them_is_not() {
        for limit in limits::ALL.iter().filter(|l| l.name != "aspect_ratio") {
            for bound in [limit.min, limit.max] {
                let p = consistent_at(limit, bound);
                assert_eq!(p.validate(), Ok(()), "{} at {bound}", limit.name);
                let step = if bound == 0.0 { 1e-12 } else { bound * 1e-9 };
                let past = if bound == limit.min {
                    bound - step
                } else {
                    bound + step
                };
                match with(limit.name, past).validate() {
                    Err(ModelError::OutOfRange { limit: l, value }) => {
                        assert_eq!((l.name, value), (limit.name, past));
                    }
                    other => panic!("{} at {past}: {other:?}", limit.name),
                }
            }
        }
    }

    #[test]
    fn nan_and_infinities_are_refused_by_name() {
        for limit in limits::ALL.iter().filter(|l| l.name != "aspect_ratio") {
            for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let e = with(limit.name, v).validate().expect_err(limit.name);
                let text = e.to_string();
                assert!(
                    matches!(e, ModelError::OutOfRange { limit: l, .. } if l.name == limit.name),
                    "{}: {text}",
                    limit.name
                );
                assert!(text.starts_with(&format!("{} = ", limit.name)), "{text}");
                assert!(text.contains(&limit.range_text()), "{text}");
            }
        }
    }

    #[test]
    fn the_reason_names_the_range_and_prints_numbers_readably() {
        let e = with("flap_frequency", 1e9).validate().expect_err("1 GHz");
        assert_eq!(
            e.to_string(),
            format!(
                "flap_frequency = 1e9 Hz is outside its valid range [10, 1000] Hz ({})",
                limits::FLAP_FREQUENCY.why
            )
        );
        let e = with("wing_length", f64::NAN).validate().expect_err("NaN");
        assert!(
            e.to_string().starts_with(
                "wing_length = NaN is not a number in its valid range [0.001, 0.15] m ("
            )
        );
        let c = WingParameters {
            coefficients: Coefficients {
                k_theta: -1e308,
                ..Coefficients::default()
            },
            ..WingParameters::default()
        };
        assert!(c.validate().expect_err("k").to_string().contains("-1e308"));
    }

    #[test]
    fn the_planform_must_fit_together() {
        let mut p = WingParameters::default();
        p.morphology.mean_chord = 1e-4; // each in range, AR 60
        let e = p.validate().expect_err("AR");
        assert!(
            e.to_string()
                .starts_with("aspect ratio 2R/c̄ = 2 × 0.003 m / 0.0001 m = 60 is outside"),
            "{e}"
        );
        let mut p = WingParameters::default();
        p.morphology.wing_thickness = 2e-4;
        assert!(
            matches!(p.validate(), Err(ModelError::Inconsistent { fields, .. }) if fields.starts_with("wing_thickness"))
        );
        let mut p = WingParameters::default();
        p.morphology.com_span = 3.1e-3;
        let e = p.validate().expect_err("com");
        assert_eq!(
            e.to_string(),
            "com_span = 0.0031 m lies off the wing: it must be at most wing_length = 0.003 m"
        );
        let mut p = WingParameters::default();
        p.morphology.com_chord = 0.98e-3;
        assert!(p.validate().is_err());
    }

    #[test]
    fn the_inertia_must_be_a_thin_wings() {
        // Table 2.1 (4.6 % over the plate identity) and the plate of the fitted chord pass.
        assert_eq!(check_inertia(&TABLE_2_1_INERTIA), Ok(()));
        let p = WingParameters::default();
        assert_eq!(
            check_inertia(&p.morphology.plate_inertia(&p.chord())),
            Ok(())
        );
        let t = TABLE_2_1_INERTIA;
        let fail = |i: Inertia| {
            let e = check_inertia(&i).expect_err("inconsistent");
            assert!(matches!(e, ModelError::Inconsistent { .. }));
            e.to_string()
        };
        // I_xx far from I_yy + I_zz, either way (each value in range).
        let e = fail(Inertia { ixx: 1e-14, ..t });
        assert!(
            e.starts_with(
                "inertia: I_xx = 1e-14 kg m² is not I_yy + I_zz = 6.473e-15 kg m² within 5 %"
            ),
            "{e}"
        );
        fail(Inertia { ixx: 5e-15, ..t });
        // Within the tolerance: 5 % over and under pass.
        let sum = t.iyy + t.izz;
        assert_eq!(
            check_inertia(&Inertia {
                ixx: 1.0499 * sum,
                ..t
            }),
            Ok(())
        );
        assert_eq!(
            check_inertia(&Inertia {
                ixx: 0.9501 * sum,
                ..t
            }),
            Ok(())
        );
        // A y-z block that is not positive definite.
        let e = fail(Inertia { iyz: 2e-15, ..t });
        assert!(e.contains("not positive definite"), "{e}");
        // A nearly singular y-z block with I_xx 5 % under the sum: the triangle inequality.
        let thin = Inertia {
            ixx: 0.951 * 1.0001e-15,
            iyy: 1e-17,
            izz: 0.9901e-15,
            iyz: 0.99e-16,
        };
        let e = fail(thin);
        assert!(e.contains("break the triangle inequality"), "{e}");
    }

    /// Wings at the two ends of the MAV scale: a RoboBee-like wing (15 mm, 120 Hz, 80 mg) and a
    /// Purdue-hummingbird-like one (7 cm, 34 Hz, 12 g), plate inertia of the printed-r1 chord.
    #[test]
    fn mav_scale_wings_are_admitted() {
        for (r, c, h, rho, f, mass) in [
            (15e-3, 3.6e-3, 6.6e-6, 1400.0, 120.0, 80e-6),
            (15e-3, 3.6e-3, 6.6e-6, 1400.0, 170.0, 80e-6),
            (0.07, 0.026, 1.2e-4, 1400.0, 34.0, 12e-3),
        ] {
            let mut p = WingParameters::default();
            p.options.chord = crate::model::ChordReading::PrintedR1;
            p.options.inertia = crate::model::InertiaReading::Plate;
            p.morphology = crate::model::Morphology {
                wing_length: r,
                mean_chord: c,
                wing_thickness: h,
                wing_density: rho,
                r1_hat: 0.5,
                com_span: 0.45 * r,
                com_chord: 0.4 * c,
            };
            p.insect.flap_frequency = f;
            p.insect.insect_mass = mass;
            p.table_inertia = p.morphology.plate_inertia(&p.chord());
            assert_eq!(p.validate(), Ok(()), "R = {r}");
            assert!(crate::model::WingModel::new(p).is_ok());
        }
    }

    #[test]
    fn counts_name_their_range() {
        assert_eq!(check_count(&limits::STEPS_PER_BEAT, 16), Ok(()));
        assert_eq!(check_count(&limits::STEPS_PER_BEAT, 20_000), Ok(()));
        let e = check_count(&limits::STEPS_PER_BEAT, 15).expect_err("15");
        assert!(
            e.to_string().starts_with(
                "steps_per_beat = 15 is outside its valid range [16, 20000] (at least 16"
            ),
            "{e}"
        );
        assert!(check_count(&limits::STEPS_PER_BEAT, 20_001).is_err());
    }

    #[test]
    fn principal_moments_of_a_diagonal_tensor_are_its_diagonal() {
        let i = Inertia {
            ixx: 3.0,
            iyy: 1.0,
            izz: 2.0,
            iyz: 0.0,
        };
        assert_eq!(principal_moments(&i), [3.0, 2.0, 1.0]);
        let t = TABLE_2_1_INERTIA;
        let [_, a, b] = principal_moments(&t);
        assert!((a + b - (t.iyy + t.izz)).abs() < 1e-30);
        assert!((a * b - (t.iyy * t.izz - t.iyz * t.iyz)).abs() < 1e-45);
    }
}
