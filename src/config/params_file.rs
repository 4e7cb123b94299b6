//! Parameter files in the ROS 2 layout (`flapwing: ros__parameters: {...}`), flat keys in SI
//! units. Parsing is kept apart from reading the file: [`ParamsFile::parse`] takes text.

use crate::analysis::{Averaging, RunOptions};
use crate::model::{ChordReading, InertiaReading, LiftDirection, ModelError, WingParameters};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Node name whose section is read (also accepted: `/flapwing` and the wildcard `/**`).
pub const NODE_NAME: &str = "flapwing";

#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("cannot read parameter file {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{origin}: not valid YAML: {message}")]
    Yaml { origin: String, message: String },
    #[error("{origin}: no `{NODE_NAME}: ros__parameters:` section (ROS 2 parameter-file layout)")]
    NoSection { origin: String },
    #[error("{origin}: {message}")]
    Key { origin: String, message: String },
    #[error("{origin}: {error}")]
    Invalid { origin: String, error: ModelError },
}

/// Every key a parameter file may set. Absent keys keep the built-in defaults.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsFile {
    /// Free text (e.g. which thesis case the file is).
    pub description: Option<String>,
    pub k_phi: Option<f64>,
    pub k_theta: Option<f64>,
    pub k_psi: Option<f64>,
    pub m_max: Option<f64>,
    /// Hz.
    pub flap_frequency: Option<f64>,
    /// kg.
    pub insect_mass: Option<f64>,
    /// m/s².
    pub gravity: Option<f64>,
    /// m.
    pub wing_length: Option<f64>,
    pub mean_chord: Option<f64>,
    pub wing_thickness: Option<f64>,
    /// kg/m³.
    pub wing_density: Option<f64>,
    pub r1_hat: Option<f64>,
    /// m.
    pub com_span: Option<f64>,
    pub com_chord: Option<f64>,
    /// kg m².
    pub inertia_xx: Option<f64>,
    pub inertia_yy: Option<f64>,
    pub inertia_zz: Option<f64>,
    pub inertia_yz: Option<f64>,
    /// kg/m³.
    pub air_density: Option<f64>,
    pub rotational_damping_coefficient: Option<f64>,
    pub rotation_axis_position: Option<f64>,
    pub chord_model: Option<ChordReading>,
    pub inertia_model: Option<InertiaReading>,
    pub lift_direction: Option<LiftDirection>,
    pub switch_width: Option<f64>,
    pub include_gravity: Option<bool>,
    pub include_aerodynamics: Option<bool>,
    pub beats: Option<u32>,
    pub eval_beats: Option<u32>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub transient_rtol: Option<f64>,
    pub max_steps: Option<u64>,
    pub samples_per_beat: Option<u32>,
    pub averaging: Option<Averaging>,
}

/// The `ros__parameters` of node `.0` in a parameter file; every other node's section skipped.
struct Section<'a>(&'a str);

impl<'de> serde::de::DeserializeSeed<'de> for Section<'_> {
    type Value = Option<ParamsFile>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Section<'_> {
    type Value = Option<ParamsFile>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a mapping of node names to their parameters")
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        #[derive(Deserialize)]
        struct Node {
            #[serde(rename = "ros__parameters")]
            parameters: Option<ParamsFile>,
        }
        let mut out = None;
        while let Some(k) = map.next_key::<String>()? {
            if k == self.0 && out.is_none() {
                out = map.next_value::<Node>()?.parameters;
            } else {
                map.next_value::<serde::de::IgnoredAny>()?;
            }
        }
        Ok(out)
    }
}

impl ParamsFile {
    /// Parses the text of a parameter file; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let doc: serde_norway::Value =
            serde_norway::from_str(text).map_err(|e| ConfigError::Yaml {
                origin: origin.into(),
                message: e.to_string(),
            })?;
        let mut key = None;
        if let serde_norway::Value::Mapping(map) = &doc {
            key = [NODE_NAME, "/flapwing", "/**"].into_iter().find(|k| {
                map.get(*k)
                    .is_some_and(|node| node.get("ros__parameters").is_some())
            });
        }
        let key = key.ok_or_else(|| ConfigError::NoSection {
            origin: origin.into(),
        })?;
        // The section parsed from the text itself, so that an error names the key and the
        // line and column it is at.
        let de = serde_norway::Deserializer::from_str(text);
        serde::de::DeserializeSeed::deserialize(Section(key), de)
            .map_err(|e| ConfigError::Key {
                origin: origin.into(),
                message: e.to_string(),
            })?
            .ok_or_else(|| ConfigError::NoSection {
                origin: origin.into(),
            })
    }

    /// Reads and parses a file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Applies the keys that are set onto `params` and `run`, then validates the result.
    pub fn apply(
        &self,
        params: &mut WingParameters,
        run: &mut RunOptions,
        origin: &str,
    ) -> Result<(), ConfigError> {
        fn set<T: Copy>(dst: &mut T, src: Option<T>) {
            if let Some(v) = src {
                *dst = v;
            }
        }
        let c = &mut params.coefficients;
        set(&mut c.k_phi, self.k_phi);
        set(&mut c.k_theta, self.k_theta);
        set(&mut c.k_psi, self.k_psi);
        set(&mut c.m_max, self.m_max);
        let i = &mut params.insect;
        set(&mut i.flap_frequency, self.flap_frequency);
        set(&mut i.insect_mass, self.insect_mass);
        set(&mut i.gravity, self.gravity);
        let m = &mut params.morphology;
        set(&mut m.wing_length, self.wing_length);
        set(&mut m.mean_chord, self.mean_chord);
        set(&mut m.wing_thickness, self.wing_thickness);
        set(&mut m.wing_density, self.wing_density);
        set(&mut m.r1_hat, self.r1_hat);
        set(&mut m.com_span, self.com_span);
        set(&mut m.com_chord, self.com_chord);
        let t = &mut params.table_inertia;
        set(&mut t.ixx, self.inertia_xx);
        set(&mut t.iyy, self.inertia_yy);
        set(&mut t.izz, self.inertia_zz);
        set(&mut t.iyz, self.inertia_yz);
        let a = &mut params.aero;
        set(&mut a.air_density, self.air_density);
        set(
            &mut a.rotational_damping_coefficient,
            self.rotational_damping_coefficient,
        );
        set(&mut a.rotation_axis_position, self.rotation_axis_position);
        let o = &mut params.options;
        set(&mut o.chord, self.chord_model);
        set(&mut o.inertia, self.inertia_model);
        set(&mut o.lift_direction, self.lift_direction);
        set(&mut o.switch_width, self.switch_width);
        set(&mut o.gravity, self.include_gravity);
        set(&mut o.aerodynamics, self.include_aerodynamics);
        set(&mut run.beats, self.beats);
        set(&mut run.eval_beats, self.eval_beats);
        set(&mut run.rtol, self.rtol);
        set(&mut run.atol, self.atol);
        if self.transient_rtol.is_some() {
            run.transient_rtol = self.transient_rtol;
        }
        set(&mut run.max_steps, self.max_steps);
        set(&mut run.samples_per_beat, self.samples_per_beat);
        set(&mut run.averaging, self.averaging);
        params.validate().map_err(|error| ConfigError::Invalid {
            origin: origin.into(),
            error,
        })?;
        validate_run(run).map_err(|message| ConfigError::Key {
            origin: origin.into(),
            message,
        })
    }
}

/// Checks the run options; the message names the field.
pub fn validate_run(run: &RunOptions) -> Result<(), String> {
    if run.beats == 0 {
        return Err("beats must be at least 1".into());
    }
    if run.eval_beats == 0 || run.eval_beats > run.beats {
        return Err(format!(
            "eval_beats = {} must be between 1 and beats = {}",
            run.eval_beats, run.beats
        ));
    }
    for (name, v) in [
        ("rtol", run.rtol),
        ("atol", run.atol),
        ("transient_rtol", run.transient_rtol.unwrap_or(run.rtol)),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} = {v} must be a finite number > 0"));
        }
    }
    if run.samples_per_beat < 16 {
        return Err(format!(
            "samples_per_beat = {} must be at least 16",
            run.samples_per_beat
        ));
    }
    if run.max_steps == 0 {
        return Err("max_steps must be at least 1".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_value_is_reported_at_its_line() {
        let text = "flapwing:\n  ros__parameters:\n    k_phi: 33.92\n    k_psi: eight\n";
        let e = ParamsFile::parse(text, "t.yaml").expect_err("bad value");
        let shown = e.to_string();
        assert!(
            shown.contains("k_psi") && shown.contains("line 4"),
            "{shown}"
        );
    }

    #[test]
    fn other_nodes_sections_are_skipped() {
        let text = "other:\n  ros__parameters:\n    x: [1, 2]\nflapwing:\n  ros__parameters:\n    k_psi: 8.0\n";
        let p = ParamsFile::parse(text, "t.yaml").expect("parse");
        assert_eq!(p.k_psi, Some(8.0));
    }
}
