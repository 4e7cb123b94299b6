//! The metadata records of a recording: what the run was (software version, parameters in
//! force at its start, engine) and, at the end of a node recording, what the node counted. Plain
//! strings, written by `bag` and read by `replay`.

use crate::model::WingParameters;
use crate::realtime::EngineConfig;
use std::collections::BTreeMap;

/// Name of the metadata record at the start of every recording the project writes: software
/// version, source, parameters in force, model options (and the engine, for the node).
pub const RUN_METADATA: &str = "flapwing";
/// Name of the metadata record a node recording ends with: messages published or received per
/// topic, as the node counted them.
pub const END_METADATA: &str = "flapwing.published";

/// Everything a recording's first metadata record says about the run.
#[derive(Debug, Clone)]
pub struct RunInfo<'a> {
    /// What made the file: "node" or "simulate".
    pub source: &'a str,
    pub node: &'a str,
    pub params: &'a WingParameters,
    /// The fixed-step engine (the node); None for an adaptive offline run.
    pub engine: Option<&'a EngineConfig>,
    /// Free-form extras (rate, publish rate, protocol options...).
    pub extra: Vec<(&'static str, String)>,
}

/// The `flapwing` metadata record: software version, parameters in force at start (JSON, exact,
/// and the ROS 2 params layout for people), model options and engine configuration.
pub fn run_metadata(info: &RunInfo) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("software".into(), "flapwing".into());
    m.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    m.insert("source".into(), info.source.into());
    m.insert("node".into(), info.node.into());
    m.insert("wing_parameters".into(), json(info.params));
    m.insert("model_options".into(), json(&info.params.options));
    if let Some(e) = info.engine {
        m.insert("engine".into(), json(e));
    }
    m.insert("parameters_yaml".into(), params_yaml(info.params));
    for (k, v) in &info.extra {
        m.insert((*k).into(), v.clone());
    }
    m
}

/// The parameters in force as a params file in the ROS 2 layout (readable by `--params`).
pub fn params_yaml(p: &WingParameters) -> String {
    use crate::config::parameters::Value as P;
    let mut out = String::from("flapwing:\n  ros__parameters:\n");
    for (name, v) in crate::config::parameters::values(p) {
        let text = match v {
            P::Double(d) => format!("{d:?}"),
            P::Bool(b) => b.to_string(),
            P::String(s) => s,
            P::Integer(i) => i.to_string(),
            other => format!("{other:?}"),
        };
        out.push_str(&format!("    {name}: {text}\n"));
    }
    out
}

/// serde_json for the metadata values (plain structs: this does not fail in practice).
fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("\"unserialisable: {e}\""))
}
