//! `flapwing replay FILE.mcap`: republishes a recording on ROS 2 with its recorded timing, on the
//! recorded topic names, types and QoS, so that a subscriber cannot tell it from the live node.
//! Any ROS 2 MCAP works: the file side ([`crate::bag::playlist`]) re-encodes each message through
//! its channel's `ros2msg` schema, and a raw node ([`crate::ros::raw`]) sends the bytes. Received
//! topics of a node recording (`~/command`, `/parameter_events`) are not replayed unless asked
//! for with `--topics` (a replay stands in for the node, not for its clients).

use super::AppError;
use crate::bag::integrity::{CrcCheck, DamagedChunk};
use crate::bag::messages::ReadOptions;
use crate::bag::parts::Recording;
use crate::bag::playlist::{Playlist, PlaylistError, Selection};
use crate::bag::schedule::Lateness;
use crate::config::parameters::ParameterError;
use crate::ros::raw::{RawNode, RawPublisher};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, Clone)]
pub struct ReplayConfig {
    pub rate: f64,
    pub repeat: bool,
    /// Only these topics (None: every topic the node published).
    pub topics: Option<Vec<String>>,
    /// Seconds from the first message.
    pub start: f64,
    pub duration: Option<f64>,
    /// Node name and namespace (default: the recorded node's, else "flapwing_replay").
    pub node: Option<String>,
    pub domain_id: u16,
    /// Wall seconds to wait after creating the publishers (discovery) before the first message.
    pub delay: f64,
    /// Stop at a damaged chunk (before publishing anything) or skip it.
    pub read: ReadOptions,
}

/// What the replay did.
#[derive(Debug, Clone, Default)]
pub struct ReplaySummary {
    pub node: String,
    /// (topic, type, messages sent).
    pub topics: Vec<(String, String, u64)>,
    pub sent: u64,
    pub errors: u64,
    pub loops: u64,
    pub wall_seconds: f64,
    /// Lateness against the schedule, µs.
    pub late_p50_us: f64,
    pub late_p99_us: f64,
    pub late_max_us: f64,
    /// Set if the file ended early (a crashed recording): what stopped the read.
    pub truncated: Option<String>,
    /// Damaged chunks left out (only when asked to skip them).
    pub skipped: Vec<DamagedChunk>,
    pub data_section: CrcCheck,
}

/// Reliable readers get this long to fetch the last samples before the participant goes away.
const LINGER: Duration = Duration::from_millis(300);

/// Sleeps to just before `t`, then yields (sleeps overshoot by ~0.1 ms here); false if `stop`
/// was set first.
fn wait_until(t: Instant, stop: &AtomicBool) -> bool {
    const SPIN: Duration = Duration::from_micros(300);
    while !stop.load(Ordering::Relaxed) {
        let now = Instant::now();
        if now >= t {
            return true;
        }
        let left = t - now;
        if left > SPIN {
            std::thread::sleep((left - SPIN).min(Duration::from_millis(50)));
        } else {
            std::thread::yield_now();
        }
    }
    false
}

/// Republishes the messages of `recording` (a file, or a bag folder's parts in sequence) until
/// done or `stop`.
pub fn run(
    recording: &impl Recording,
    config: &ReplayConfig,
    stop: &AtomicBool,
) -> Result<ReplaySummary, AppError> {
    if !(config.rate.is_finite() && config.rate > 0.0) {
        return Err(ParameterError {
            name: "rate".into(),
            reason: format!("{} must be a number > 0", config.rate),
        }
        .into());
    }
    let selection = Selection {
        topics: config.topics.clone(),
        start: config.start,
        duration: config.duration,
        read: config.read,
    };
    let list = Playlist::new(recording, &selection)?;
    let channels = list.ros_channels().map_err(PlaylistError::File)?;
    let full_name = config
        .node
        .clone()
        .or_else(|| list.recorded_node.clone())
        .unwrap_or_else(|| "/flapwing_replay".into());

    let mut node = RawNode::new(&full_name, config.domain_id)?;
    // One publisher per channel, with the messages it sent.
    let mut publishers: BTreeMap<u16, (RawPublisher, u64)> = BTreeMap::new();
    for (id, ch) in &channels {
        let p = node.publisher(&ch.topic, &ch.package, &ch.type_name, ch.qos)?;
        publishers.insert(*id, (p, 0));
    }
    node.start()?;

    let started = Instant::now();
    let mut summary = ReplaySummary {
        node: full_name,
        truncated: list.truncated.clone(),
        skipped: list.skipped.clone(),
        data_section: list.data_section,
        ..ReplaySummary::default()
    };
    let mut lateness = Lateness::default();
    // A read error on a later pass (the file changed under the replay) ends it after cleanup.
    let mut played = Ok(0);
    if wait_until(
        started + Duration::from_secs_f64(config.delay.max(0.0)),
        stop,
    ) {
        played = list.play(
            config.rate,
            config.repeat,
            |due| wait_until(due, stop),
            |m, due| {
                let (Some(ch), Some((publisher, sent))) = (
                    channels.get(&m.channel.id),
                    publishers.get_mut(&m.channel.id),
                ) else {
                    return;
                };
                lateness.record(Instant::now().saturating_duration_since(due));
                match ch.cdr(&m.data) {
                    Ok(data) => match publisher.publish(&data) {
                        Ok(()) => {
                            *sent += 1;
                            summary.sent += 1;
                        }
                        Err(_) => summary.errors += 1,
                    },
                    Err(e) => {
                        summary.errors += 1;
                        if summary.errors == 1 {
                            log::warn!("replay: {} message {}: {e}", ch.topic, m.sequence);
                        }
                    }
                }
            },
        );
    }
    summary.loops = *played.as_ref().unwrap_or(&0);
    summary.wall_seconds = started.elapsed().as_secs_f64();
    summary.late_p50_us = lateness.quantile_us(0.5);
    summary.late_p99_us = lateness.quantile_us(0.99);
    summary.late_max_us = lateness.quantile_us(1.0);
    summary.topics = channels
        .iter()
        .map(|(id, c)| {
            let sent = publishers.get(id).map_or(0, |(_, n)| *n);
            (c.topic.clone(), c.schema.clone(), sent)
        })
        .collect();
    std::thread::sleep(LINGER);
    drop(publishers);
    drop(node);
    match played {
        Err(e) => Err(PlaylistError::File(e).into()),
        Ok(_) => Ok(summary),
    }
}
