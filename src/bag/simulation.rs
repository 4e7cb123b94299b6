//! `simulate --mcap`: an offline run as a recording with the node's topics and types, so the same
//! tools (Foxglove, `ros2 bag`, rosbags, `flapwing export`) read both. Time is simulated time:
//! `log_time` = `publish_time` = header stamp = t (ns from the start of the run, so the same case
//! gives the same bytes). Per dense sample: `~/state`, `~/aero`, `~/power` and `/tf`; per
//! completed wingbeat a `~/wingbeat` summary from the same tracker the node uses (fed with the
//! dense samples); the planform marker once; the wing's scene ([`crate::scene`]) every
//! 1/[`SCENES_PER_BEAT`] wingbeat, its tip path the samples of the last completed wingbeat;
//! the run's summary in the metadata.

use super::BagError;
use super::writer::{BagOptions, BagWriter, TopicCount, cdr_bytes};
use crate::analysis::Trajectory;
use crate::model::WingModel;
use crate::msgs::convert::{self, Frames};
use crate::msgs::streams::Stream;
use crate::realtime::engine::Sample;
use crate::realtime::wingbeat::{Point, WingbeatTracker};
use crate::scene::WingScene;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Scenes per wingbeat of simulated time.
pub const SCENES_PER_BEAT: f64 = 32.0;

/// Writes the dense samples of `traj` (t̂ = f t) and their wingbeat summaries.
pub fn write<W: Write + Seek>(
    w: W,
    options: BagOptions,
    model: &WingModel,
    traj: &Trajectory,
    metadata: BTreeMap<String, String>,
) -> Result<Vec<TopicCount>, BagError> {
    let mut bag = BagWriter::new(w, options)?;
    bag.write_metadata(super::RUN_METADATA, metadata)?;
    let private = "/flapwing";
    let mut ids = Vec::new();
    for s in Stream::of_node(false) {
        ids.push(bag.add_topic(&s.topic(private), s.type_name(), s.qos())?);
    }
    let id = |s: Stream| ids[s.index()];
    let frames = Frames::new("flapwing");
    let p = model.params();
    let f = p.insect.flap_frequency;
    let ns = |t_hat: f64| ((t_hat / f) * 1e9).round().max(0.0) as i64;

    let mk = convert::planform(p, 0, &frames);
    bag.write(id(Stream::Marker), 0, 0, &cdr_bytes(&mk)?)?;

    let cycle = crate::analysis::wingbeat::StrokeCycle::new(&traj.stroke_minima);
    let half_weight = 0.5 * p.insect.insect_mass * p.insect.gravity;
    let per_beat = traj.samples.len().max(16);
    let mut tracker = WingbeatTracker::new(half_weight, per_beat);
    let coefficients = model.coefficients();
    // (t̂, F_Z, P) of the previous sample: the dense samples' integrals are trapezoids.
    let mut prev: Option<(f64, f64, f64)> = None;
    let mut scene = WingScene::new(p, frames.clone());
    let mut beat_angles = Vec::new();
    let mut next_scene = 0.0;
    for (k, (t_hat, y)) in traj.samples.iter().enumerate() {
        let t = ns(*t_hat);
        let (wingbeat, stroke_cycle) = cycle.at(*t_hat);
        let sample = Sample {
            step: k as u64,
            t_hat: *t_hat,
            wingbeat: wingbeat as u64,
            stroke_cycle,
            outputs: model.outputs(*t_hat, y),
        };
        let tu = t as u64;
        let msgs = [
            (
                Stream::State,
                cdr_bytes(&convert::wing_state(&sample, t, &frames))?,
            ),
            (
                Stream::Aero,
                cdr_bytes(&convert::wing_aero(&sample, t, &frames))?,
            ),
            (
                Stream::Power,
                cdr_bytes(&convert::wing_power(&sample, t, &frames))?,
            ),
            (
                Stream::Tf,
                cdr_bytes(&convert::transform(&sample, t, &frames))?,
            ),
        ];
        for (s, data) in msgs {
            bag.write(id(s), tu, tu, &data)?;
        }
        let (lift, input_power) = model.lift_and_input_power(*t_hat, y);
        let (lift_integral, power_integral) = match prev {
            Some((t0, l0, p0)) => (
                0.5 * (t_hat - t0) * (l0 + lift),
                0.5 * (t_hat - t0) * (p0 + input_power),
            ),
            None => (0.0, 0.0),
        };
        prev = Some((*t_hat, lift, input_power));
        let point = Point {
            t_hat: *t_hat,
            state: *y,
            stroke_rate: WingModel::stroke_rate(y),
            lift,
            input_power,
            lift_integral,
            power_integral,
        };
        beat_angles.push(sample.outputs.angles);
        if let Some(w) = tracker.push(point, coefficients) {
            let msg = convert::wingbeat(&w, t, &frames);
            bag.write(id(Stream::Wingbeat), tu, tu, &cdr_bytes(&msg)?)?;
            let last = sample.outputs.angles;
            scene.set_tip_path(beat_angles.drain(..));
            beat_angles.push(last);
        }
        if *t_hat >= next_scene {
            let update = scene.update(&sample, t);
            bag.write(id(Stream::Scene), tu, tu, &cdr_bytes(&update)?)?;
            next_scene = ((t_hat * SCENES_PER_BEAT).floor() + 1.0) / SCENES_PER_BEAT;
        }
    }
    let (counts, _) = bag.finish()?;
    Ok(counts)
}
