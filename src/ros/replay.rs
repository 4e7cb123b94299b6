//! `flapwing replay FILE.mcap`: republishes a recording on ROS 2 with its recorded timing, on the
//! recorded topic names, types and QoS, so that a subscriber cannot tell it from the live node.
//! Any ROS 2 MCAP works: each channel's `ros2msg` schema drives a decoder
//! ([`crate::bag::dynamic`]) whose values re-encode to the recorded bytes through ros2-client.
//! Received topics of a node recording (`~/command`, `/parameter_events`) are not replayed
//! unless asked for with `--topics` (a replay stands in for the node, not for its clients).

use super::dds;
use super::{RosError, split_name};
use crate::bag::BagError;
use crate::bag::dynamic::{Decoder, Value};
use crate::bag::reader::Bag;
use crate::bag::schedule::{self, Lateness};
use crate::config::parameters::ParameterError;
use crate::msgs::streams as topics;
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, NodeName, NodeOptions, Publisher,
};
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;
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
}

/// One recorded channel, ready to publish.
struct Channel {
    topic: String,
    type_name: String,
    decoder: Decoder,
    publisher: Publisher<Value>,
    sent: u64,
}

fn bag_error(e: BagError) -> RosError {
    RosError::Recording(e)
}

/// Republishes the messages of `bag` until done or `stop`.
pub fn run(bag: &Bag, config: &ReplayConfig, stop: &AtomicBool) -> Result<ReplaySummary, RosError> {
    if !(config.rate.is_finite() && config.rate > 0.0) {
        return Err(ParameterError {
            name: "rate".into(),
            reason: format!("{} must be a number > 0", config.rate),
        }
        .into());
    }
    let playback = crate::bag::playback::select(bag, &config.topics, config.start, config.duration)
        .map_err(|e| {
            RosError::Parameter(ParameterError {
                name: "topics".into(),
                reason: e.to_string(),
            })
        })?;
    let (messages, truncated) = (&playback.messages[..], playback.truncated.clone());

    let recorded_node = bag
        .metadata_record(crate::bag::RUN_METADATA)
        .and_then(|m| m.get("node").cloned());
    let full_name = config
        .node
        .clone()
        .or(recorded_node)
        .unwrap_or_else(|| "/flapwing_replay".into());
    let (ns, base) = split_name(&full_name);

    let context = Context::with_options(ContextOptions::new().domain_id(config.domain_id))
        .map_err(dds("create participant"))?;
    let node_name = NodeName::new(&ns, &base).map_err(|e| RosError::Name {
        name: full_name.clone(),
        reason: format!("{e:?}"),
    })?;
    let mut node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(dds("create node"))?;

    // One publisher per channel.
    let mut channels: BTreeMap<u16, Channel> = BTreeMap::new();
    for m in messages {
        let ch = m.channel;
        if channels.contains_key(&ch.id) {
            continue;
        }
        let decoder = ch.decoder().map_err(bag_error)?;
        let schema = ch.schema_name();
        let parts: Vec<&str> = schema.split('/').collect();
        let type_name = match parts.as_slice() {
            [pkg, "msg", t] | [pkg, t] => MessageTypeName::new(pkg, t),
            _ => {
                return Err(RosError::Name {
                    name: schema.to_owned(),
                    reason: format!("the schema of {} is not pkg/msg/Type", ch.topic),
                });
            }
        };
        let qos = super::qos::of(ch.qos().unwrap_or(topics::DIAGNOSTICS));
        let (t_ns, t_base) = split_name(&ch.topic);
        let name = Name::new(&t_ns, &t_base).map_err(|e| RosError::Name {
            name: ch.topic.clone(),
            reason: format!("{e:?}"),
        })?;
        let topic = node
            .create_topic(&name, type_name, &qos)
            .map_err(dds("create topic"))?;
        let publisher = node
            .create_publisher::<Value>(&topic, Some(qos))
            .map_err(dds("create publisher"))?;
        channels.insert(
            ch.id,
            Channel {
                topic: ch.topic.clone(),
                type_name: schema.to_owned(),
                decoder,
                publisher,
                sent: 0,
            },
        );
    }
    let spinner = node.spinner().map_err(dds("create spinner"))?;
    let spin_thread = std::thread::Builder::new()
        .name("flapwing-replay-ros".into())
        .spawn(move || {
            let _ = futures::executor::block_on(spinner.spin());
        })
        .map_err(|e| RosError::Thread(format!("replay spinner: {e}")))?;

    let started = Instant::now();
    let pacer = crate::bag::playback::Pacer::new(stop);
    let wait_until = |t: Instant| pacer.wait_until(t);
    let mut summary = ReplaySummary {
        node: full_name,
        truncated,
        ..ReplaySummary::default()
    };
    let mut lateness = Lateness::default();
    if wait_until(started + Duration::from_secs_f64(config.delay.max(0.0))) {
        'outer: loop {
            let t0 = Instant::now();
            let first = messages.first().map(|m| m.log_time).unwrap_or(0);
            for m in messages {
                let due = t0 + schedule::due(m.log_time, first, config.rate);
                if !wait_until(due) {
                    break 'outer;
                }
                let Some(ch) = channels.get_mut(&m.channel.id) else {
                    continue;
                };
                lateness.record(Instant::now().saturating_duration_since(due));
                match ch.decoder.decode(&m.data) {
                    Ok(v) => match ch.publisher.publish(v) {
                        Ok(()) => {
                            ch.sent += 1;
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
            }
            summary.loops += 1;
            if !config.repeat || messages.is_empty() {
                break;
            }
        }
    }
    summary.wall_seconds = started.elapsed().as_secs_f64();
    summary.late_p50_us = lateness.quantile_us(0.5);
    summary.late_p99_us = lateness.quantile_us(0.99);
    summary.late_max_us = lateness.quantile_us(1.0);
    summary.topics = channels
        .values()
        .map(|c| (c.topic.clone(), c.type_name.clone(), c.sent))
        .collect();
    // Let reliable readers fetch the last samples before the participant goes away.
    std::thread::sleep(Duration::from_millis(300));
    node.stop_spinner();
    let _ = spin_thread.join();
    drop(channels);
    drop(node);
    drop(context);
    Ok(summary)
}
