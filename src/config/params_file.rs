//! Parameter files in the ROS 2 layout (`flapwing: ros__parameters: {...}`), flat keys in SI
//! units. Parsing is kept apart from reading the file: [`ParamsFile::parse`] takes text.

use crate::analysis::{Averaging, RunOptions};
use crate::model::actuator::{ACTUATOR_KIND_PARAMETER, ACTUATOR_PARAMETERS};
use crate::model::limits::{self, CountLimit};
use crate::model::validation::check_count;
use crate::model::{
    ActuatorError, ActuatorKind, ActuatorParams, ChordReading, InertiaReading, LiftDirection,
    ModelError, WaveShape, WingParameters,
};
use crate::readable::Readable;
use serde::Deserialize;
use serde::de::value::MapAccessDeserializer;
use serde::de::{DeserializeSeed, Error as _, IntoDeserializer, MapAccess, Visitor};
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
    #[error("{origin}: not valid YAML")]
    Yaml {
        origin: String,
        #[source]
        source: serde_norway::Error,
    },
    #[error("{origin}: no `{NODE_NAME}: ros__parameters:` section (ROS 2 parameter-file layout)")]
    NoSection { origin: String },
    /// A key of the section that does not read (its path and line are in the source).
    #[error("{origin}")]
    Key {
        origin: String,
        #[source]
        source: serde_norway::Error,
    },
    /// Run options that do not go together.
    #[error("{origin}: {message}")]
    Run { origin: String, message: String },
    #[error("{origin}: {error}")]
    Invalid { origin: String, error: ModelError },
    #[error("{origin}: {error}")]
    Actuator {
        origin: String,
        error: ActuatorError,
    },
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
    /// The drive source and its constants (`actuator` and the keys of
    /// [`crate::model::actuator::ACTUATOR_PARAMETERS`]), and the built-in waveform's keys.
    #[serde(skip)]
    pub actuator: ActuatorKeys,
}

/// The actuator's keys of a parameter file, as given (absent keys keep the kind's defaults).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ActuatorKeys {
    pub kind: Option<ActuatorKind>,
    /// (name, value) of every numeric actuator key set, in file order.
    pub values: Vec<(&'static str, f64)>,
    pub waveform: WaveformKeys,
}

/// The built-in drive waveform's keys (`simulate`, and the engine fed its own waveform).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WaveformKeys {
    /// `drive_waveform`: sine | split_cycle.
    pub shape: Option<WaveShape>,
    /// `drive_amplitude`, V or N·m.
    pub amplitude: Option<f64>,
    /// `drive_offset`, V or N·m.
    pub offset: Option<f64>,
    /// `drive_bias`, V: the piezo's bias rail.
    pub bias: Option<f64>,
    /// `split_cycle`, in (−½, ½).
    pub split: Option<f64>,
}

/// The waveform's params-file keys.
pub const WAVEFORM_KEYS: [&str; 5] = [
    "drive_waveform",
    "drive_amplitude",
    "drive_offset",
    "drive_bias",
    "split_cycle",
];

impl ActuatorKeys {
    /// Reads the value of `key` from `map` when it is an actuator or waveform key; false
    /// when the key is another one (the map's value then not read).
    fn take<'de, A: MapAccess<'de>>(&mut self, key: &str, map: &mut A) -> Result<bool, A::Error> {
        let number = |map: &mut A| -> Result<f64, A::Error> {
            let v: serde_norway::Value = map.next_value()?;
            v.as_f64()
                .ok_or_else(|| A::Error::custom(format!("{key}: expected a number, found {v:?}")))
        };
        let text = |map: &mut A| -> Result<String, A::Error> {
            let v: serde_norway::Value = map.next_value()?;
            v.as_str()
                .map(str::to_string)
                .ok_or_else(|| A::Error::custom(format!("{key}: expected a string, found {v:?}")))
        };
        let w = &mut self.waveform;
        match key {
            ACTUATOR_KIND_PARAMETER => {
                let name = text(map)?;
                self.kind = Some(ActuatorKind::from_name(&name).ok_or_else(|| {
                    A::Error::custom(ActuatorError::Kind { value: name }.to_string())
                })?);
            }
            "drive_waveform" => {
                let name = text(map)?;
                w.shape = Some(WaveShape::from_name(&name).ok_or_else(|| {
                    A::Error::custom(format!(
                        "drive_waveform = `{name}` is not one of sine, split_cycle"
                    ))
                })?);
            }
            "drive_amplitude" => w.amplitude = Some(number(map)?),
            "drive_offset" => w.offset = Some(number(map)?),
            "drive_bias" => w.bias = Some(number(map)?),
            "split_cycle" => w.split = Some(number(map)?),
            _ => match ACTUATOR_PARAMETERS.iter().find(|p| p.name == key) {
                Some(p) => self.values.push((p.name, number(map)?)),
                None => return Ok(false),
            },
        }
        Ok(true)
    }
}

/// The parameters of a section: the actuator's keys read into [`ActuatorKeys`], every other
/// key into [`ParamsFile`] straight from the text (errors keep their line and column).
struct Parameters(ParamsFile);

impl<'de> Deserialize<'de> for Parameters {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> Visitor<'de> for Visit {
            type Value = Parameters;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a mapping of parameter names to values")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Parameters, A::Error> {
                let mut keys = ActuatorKeys::default();
                let filter = ActuatorFilter {
                    inner: map,
                    keys: &mut keys,
                };
                let mut file = ParamsFile::deserialize(MapAccessDeserializer::new(filter))?;
                file.actuator = keys;
                Ok(Parameters(file))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// A map of parameters with the actuator's keys taken out on the way.
struct ActuatorFilter<'k, A> {
    inner: A,
    keys: &'k mut ActuatorKeys,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for ActuatorFilter<'_, A> {
    type Error = A::Error;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        while let Some(key) = self.inner.next_key::<String>()? {
            if !self.keys.take(&key, &mut self.inner)? {
                return seed
                    .deserialize(IntoDeserializer::<A::Error>::into_deserializer(key))
                    .map(Some);
            }
        }
        Ok(None)
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        self.inner.next_value_seed(seed)
    }
}

/// The `ros__parameters` of node `.0` in a parameter file; every other node's section skipped.
struct Section<'a>(&'a str);

impl<'de> DeserializeSeed<'de> for Section<'_> {
    type Value = Option<ParamsFile>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for Section<'_> {
    type Value = Option<ParamsFile>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a mapping of node names to their parameters")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        #[derive(Deserialize)]
        struct Node {
            #[serde(rename = "ros__parameters")]
            parameters: Option<Parameters>,
        }
        let mut out = None;
        while let Some(k) = map.next_key::<String>()? {
            if k == self.0 && out.is_none() {
                out = map.next_value::<Node>()?.parameters.map(|p| p.0);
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
            serde_norway::from_str(text).map_err(|source| ConfigError::Yaml {
                origin: origin.into(),
                source,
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
        DeserializeSeed::deserialize(Section(key), de)
            .map_err(|source| ConfigError::Key {
                origin: origin.into(),
                source,
            })?
            .ok_or_else(|| ConfigError::NoSection {
                origin: origin.into(),
            })
    }

    /// The actuator the file sets up (`internal` when it names none): the kind's defaults, then
    /// every key given, each checked against its range.
    pub fn actuator(&self, origin: &str) -> Result<ActuatorParams, ConfigError> {
        let keys = &self.actuator;
        let mut a = ActuatorParams::for_kind(keys.kind.unwrap_or_default());
        let err = |error| ConfigError::Actuator {
            origin: origin.into(),
            error,
        };
        for (name, v) in &keys.values {
            a.set(name, *v).map_err(err)?;
        }
        a.validate().map_err(err)?;
        Ok(a)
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
        validate_run(run).map_err(|message| ConfigError::Run {
            origin: origin.into(),
            message,
        })
    }
}

/// Checks the run options against their ranges ([`limits`]); the message names the field.
pub fn validate_run(run: &RunOptions) -> Result<(), String> {
    let count = |l: &'static CountLimit, v: u64| check_count(l, v).map_err(|e| e.to_string());
    count(&limits::BEATS, u64::from(run.beats))?;
    if run.eval_beats == 0 || run.eval_beats > run.beats {
        return Err(format!(
            "eval_beats = {} must be between 1 and beats = {}",
            run.eval_beats, run.beats
        ));
    }
    for (name, v) in [
        ("rtol", run.rtol),
        ("atol", run.atol),
        ("transient_rtol", run.transient_tolerance()),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "{name} = {} must be a finite number > 0",
                Readable(v)
            ));
        }
    }
    count(&limits::SAMPLES_PER_BEAT, u64::from(run.samples_per_beat))?;
    count(&limits::MAX_STEPS, run.max_steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(body: &str) -> Result<WingParameters, ConfigError> {
        let text = format!("flapwing:\n  ros__parameters:\n{body}");
        let file = ParamsFile::parse(&text, "test.yaml")?;
        let (mut p, mut run) = (WingParameters::default(), RunOptions::default());
        file.apply(&mut p, &mut run, "test.yaml")?;
        Ok(p)
    }

    #[test]
    fn an_integer_for_a_double_is_that_double() {
        let p = apply("    k_psi: 9\n    flap_frequency: 200\n").expect("integers");
        assert_eq!(p.coefficients.k_psi, 9.0);
        assert_eq!(p.insect.flap_frequency, 200.0);
    }

    #[test]
    fn out_of_range_values_are_refused_with_their_range() {
        let e = apply("    flap_frequency: 1.0e9\n").expect_err("1 GHz");
        assert!(
            e.to_string().starts_with(
                "test.yaml: flap_frequency = 1e9 Hz is outside its valid range [10, 1000] Hz"
            ),
            "{e}"
        );
        let e = apply("    wing_length: .nan\n").expect_err("NaN");
        assert!(
            e.to_string().contains("wing_length = NaN is not a number"),
            "{e}"
        );
        let e = apply("    k_theta: 1.0e308\n    k_phi: -.inf\n").expect_err("inf");
        assert!(e.to_string().contains("k_phi = -inf"), "{e}");
    }

    #[test]
    fn a_string_for_a_double_names_the_key() {
        let e = apply("    air_density: \"dense\"\n").expect_err("string");
        assert!(matches!(e, ConfigError::Key { .. }), "{e:?}");
        // The key and its line are in the source (the YAML error), as the CLI prints it.
        let source = std::error::Error::source(&e).map(|s| s.to_string());
        let shown = format!("{e}: {}", source.unwrap_or_default());
        assert!(shown.contains("air_density"), "{shown}");
    }

    #[test]
    fn step_counts_are_bounded() {
        let e = apply("    samples_per_beat: 100000\n").expect_err("samples");
        assert!(
            e.to_string().starts_with(
                "test.yaml: samples_per_beat = 100000 is outside its valid range [16, 65536]"
            ),
            "{e}"
        );
        assert!(apply("    max_steps: 0\n").is_err());
        assert!(apply("    beats: 100001\n    eval_beats: 10\n").is_err());
        assert!(apply("    beats: 100000\n    samples_per_beat: 16\n").is_ok());
    }

    #[test]
    fn a_bad_value_is_reported_at_its_line() {
        let text = "flapwing:\n  ros__parameters:\n    k_phi: 33.92\n    k_psi: eight\n";
        let e = ParamsFile::parse(text, "t.yaml").expect_err("bad value");
        assert!(matches!(e, ConfigError::Key { .. }), "{e:?}");
        let source = std::error::Error::source(&e).map(|s| s.to_string());
        let shown = format!("{e}: {}", source.unwrap_or_default());
        assert!(
            shown.starts_with("t.yaml: ") && shown.contains("k_psi") && shown.contains("line 4"),
            "{shown}"
        );
        let e = ParamsFile::parse("a: [", "u.yaml").expect_err("not YAML");
        assert!(matches!(e, ConfigError::Yaml { .. }), "{e:?}");
        assert!(std::error::Error::source(&e).is_some());
    }

    #[test]
    fn other_nodes_sections_are_skipped() {
        let text = "other:\n  ros__parameters:\n    x: [1, 2]\nflapwing:\n  ros__parameters:\n    k_psi: 8.0\n";
        let p = ParamsFile::parse(text, "t.yaml").expect("parse");
        assert_eq!(p.k_psi, Some(8.0));
    }
}
