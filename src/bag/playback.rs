//! What a replay plays, and its clock: the messages of the wanted topics of a recording in
//! log-time order, cut to the `--start`/`--duration` window ([`super::schedule`]), and a pacer
//! that waits for each one's due time. Shared by `replay` over DDS and over Foxglove.

use super::BagError;
use super::reader::{Bag, BagMessage};
use super::schedule;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// True for the topics a replay plays by default: what the node published (not the commands
/// and parameter events it received), unless `only` names the topics.
pub fn wanted(topic: &str, only: &Option<Vec<String>>) -> bool {
    match only {
        Some(list) => list.iter().any(|t| t == topic),
        None => topic != "/parameter_events" && !topic.ends_with("/command"),
    }
}

/// The messages to play.
pub struct Playback<'a> {
    /// In log-time order.
    pub messages: Vec<BagMessage<'a>>,
    /// Set if the file ended early (a crashed recording): what stopped the read.
    pub truncated: Option<String>,
}

/// The wanted messages of `bag` inside the window (seconds from its first message, whatever
/// topics are played); a topic named in `only` that the file lacks is an error that lists
/// what it has.
pub fn select<'a>(
    bag: &'a Bag,
    only: &Option<Vec<String>>,
    start: f64,
    duration: Option<f64>,
) -> Result<Playback<'a>, BagError> {
    if let Some(list) = only {
        let missing: Vec<&str> = list
            .iter()
            .filter(|t| bag.channels_on(t).next().is_none())
            .map(|s| s.as_str())
            .collect();
        if !missing.is_empty() {
            let have: Vec<&str> = bag.channels().map(|c| c.topic.as_str()).collect();
            return Err(BagError::Format(format!(
                "not in the recording: {}; it has {}",
                missing.join(", "),
                have.join(", ")
            )));
        }
    }
    let mut messages = Vec::new();
    let mut truncated = bag.damage().map(|d| d.reason.clone());
    for m in bag.messages() {
        match m {
            Ok(m) => {
                if wanted(m.topic(), only) {
                    messages.push(m);
                }
            }
            Err(e) => {
                truncated = Some(e.to_string());
                break;
            }
        }
    }
    messages.sort_by_key(|m| m.log_time);
    let origin = bag.time_span().map(|(a, _)| a).unwrap_or(0);
    let log_times: Vec<u64> = messages.iter().map(|m| m.log_time).collect();
    let range = schedule::window(&log_times, origin, start, duration);
    messages.truncate(range.end);
    messages.drain(..range.start);
    Ok(Playback {
        messages,
        truncated,
    })
}

/// Waits for due times, giving up when `stop` is set.
pub struct Pacer<'a> {
    stop: &'a AtomicBool,
}

impl<'a> Pacer<'a> {
    pub fn new(stop: &'a AtomicBool) -> Self {
        Self { stop }
    }

    /// Sleeps to just before `t`, then yields (sleeps overshoot by ~0.1 ms here); false if
    /// stopped first.
    pub fn wait_until(&self, t: Instant) -> bool {
        const SPIN: Duration = Duration::from_micros(300);
        while !self.stop.load(Ordering::Relaxed) {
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
}
