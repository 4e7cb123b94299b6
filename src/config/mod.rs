//! Configuration at the edge: parameter files (ROS 2 layout) into validated typed values.

mod params_file;

pub use params_file::{
    ActuatorKeys, ConfigError, NODE_NAME, ParamsFile, WAVEFORM_KEYS, WaveformKeys, validate_run,
};
