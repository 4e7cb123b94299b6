//! Configuration at the edge: parameter files (ROS 2 layout) into validated typed values, and
//! the node's live [`parameters`] (names, values, the change a parameter makes).

pub mod parameters;
mod params_file;

pub use params_file::{
    ActuatorKeys, ConfigError, NODE_NAME, ParamsFile, WAVEFORM_KEYS, WaveformKeys, validate_run,
};
