//! The hummingbird DC-motor wing of params/hummingbird-dc.yaml, as the HIL tests drive it.

use flapwing::config::ParamsFile;
use flapwing::model::WingParameters;
use flapwing::realtime::DriveConfig;

/// The file's `hummingbird` wing and its actuator, driven at `control_rate` ticks per second.
pub fn hummingbird_dc(control_rate: f64) -> (WingParameters, DriveConfig) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("params/hummingbird-dc.yaml");
    let file = ParamsFile::load(&path).expect("params/hummingbird-dc.yaml");
    let mut params = WingParameters::default();
    file.apply(&mut params, &mut Default::default(), "hummingbird")
        .expect("the hummingbird's parameters");
    let drive = DriveConfig {
        actuator: file
            .actuator("hummingbird")
            .expect("the hummingbird's actuator"),
        control_rate: Some(control_rate),
    };
    (params, drive)
}
