//! The wing's scene in the node's streams (`/flapwing/scene`, to the sinks only, not over DDS:
//! Foxglove shows it when it opens a recording or connects to the Foxglove server). One scene per
//! [`SCENES_PER_SECOND`]-th of a second of published samples, its tip path the last wingbeat's
//! every step (the samples its Fourier fit used), built on the publisher thread.

use crate::model::WingParameters;
use crate::msgs::convert::Frames;
use crate::msgs::scene::SceneUpdate;
use crate::realtime::Sample;
use crate::scene::WingScene;

/// Scenes per second of samples: what a viewer draws; the planform and path are ~7 kB a scene.
pub const SCENES_PER_SECOND: f64 = 30.0;

pub struct SceneTap {
    scene: WingScene,
    every: u64,
    count: u64,
}

impl SceneTap {
    /// For samples published at `publish_rate` Hz.
    pub fn new(params: &WingParameters, frames: Frames, publish_rate: f64) -> Self {
        let every = (publish_rate / SCENES_PER_SECOND).round();
        Self {
            scene: WingScene::new(params, frames),
            every: if every.is_finite() && every >= 1.0 {
                every as u64
            } else {
                1
            },
            count: 0,
        }
    }

    pub fn on_parameters(&mut self, params: &WingParameters) {
        self.scene.set_parameters(params);
    }

    /// A wingbeat completed with these angles (φ, θ, ψ at its steps).
    pub fn on_wingbeat(&mut self, angles: [&[f64]; 3]) {
        self.scene.set_tip_path_from_series(angles);
    }

    /// The scene at this published sample, when one is due.
    pub fn on_sample(&mut self, s: &Sample, stamp_ns: i64) -> Option<SceneUpdate> {
        let due = self.count.is_multiple_of(self.every);
        self.count += 1;
        due.then(|| self.scene.update(s, stamp_ns))
    }
}
