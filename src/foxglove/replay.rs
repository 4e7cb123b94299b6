//! `flapwing replay FILE|FOLDER --foxglove [ADDR]`: a recording (one file, or a split
//! recording's parts in sequence) served to Foxglove with its timing. Each recorded channel
//! becomes a server channel with the recording's own schema (name, encoding, text) and message
//! encoding; each message goes out as the recorded bytes, logged at its recorded log time, so
//! the app shows the recording's timeline and decodes exactly what the file holds. No DDS. The
//! messages are read a chunk at a time on each pass ([`Playlist`]), never all held in memory.
//! Waiting is coarse (sleep to the due time, then send everything due): the client renders at
//! screen rate, and no CPU is spent spinning.

use super::cpu::cpu_seconds;
use super::server::{FoxgloveServer, SERVER_THREAD, ServerConfig};
use super::{ChannelSpec, Control, FoxgloveError, ServerStats};
use crate::bag::integrity::{CrcCheck, DamagedChunk};
use crate::bag::messages::ReadOptions;
use crate::bag::parts::Recording;
use crate::bag::playlist::{Playlist, PlaylistError, Selection};
use crate::bag::reader::ChannelInfo;
use crate::bag::schedule::Lateness;
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, Clone)]
pub struct ReplayConfig {
    pub rate: f64,
    pub repeat: bool,
    pub topics: Option<Vec<String>>,
    /// Seconds from the first message.
    pub start: f64,
    pub duration: Option<f64>,
    /// Wall seconds between serving and the first message.
    pub delay: f64,
    /// Hold the first message until a client subscribes to a channel (then wait `delay`).
    pub wait_subscriber: bool,
    /// Stop at a damaged chunk (before serving anything) or skip it.
    pub read: ReadOptions,
    pub server: ServerConfig,
}

/// What the replay did.
#[derive(Debug, Clone, Default)]
pub struct ReplaySummary {
    pub addr: Option<SocketAddr>,
    /// (topic, schema name, messages played, of which sent to a subscriber).
    pub topics: Vec<(String, String, u64, u64)>,
    pub played: u64,
    pub loops: u64,
    pub wall_seconds: f64,
    /// From the first message due to the end (the CPU figures cover this time).
    pub play_seconds: f64,
    pub late_p50_us: f64,
    pub late_p99_us: f64,
    pub late_max_us: f64,
    /// Set if the file ended early (a crashed recording): what stopped the read.
    pub truncated: Option<String>,
    /// Damaged chunks left out (only when asked to skip them).
    pub skipped: Vec<DamagedChunk>,
    pub data_section: CrcCheck,
    pub clients: ServerStats,
    /// CPU seconds of the whole process and of the server's runtime thread while playing (Linux).
    pub cpu_process_s: Option<f64>,
    pub cpu_server_thread_s: Option<f64>,
}

/// A recorded channel as a server channel.
fn channel_spec(ch: &ChannelInfo) -> ChannelSpec {
    let (name, encoding, data) = match &ch.schema {
        Some(s) => (s.name.clone(), s.encoding.clone(), s.data.clone()),
        None => (String::new(), String::new(), Vec::new()),
    };
    ChannelSpec {
        topic: ch.topic.clone(),
        schema_name: name,
        schema_text: data,
        schema_encoding: encoding,
        message_encoding: ch.message_encoding.clone(),
        // Every message is played as recorded, once (a loop plays them again).
        latched: false,
    }
}

/// Serves `recording` until it has played (every loop, with `repeat`) or `stop`; `on_ready`
/// gets the address once the server listens.
pub fn run(
    recording: &impl Recording,
    config: &ReplayConfig,
    stop: &AtomicBool,
    on_ready: impl FnOnce(SocketAddr),
) -> Result<ReplaySummary, FoxgloveError> {
    let selection = Selection {
        topics: config.topics.clone(),
        start: config.start,
        duration: config.duration,
        read: config.read,
    };
    let list = Playlist::new(recording, &selection).map_err(FoxgloveError::Recording)?;
    let specs: Vec<ChannelSpec> = list.channels.values().map(channel_spec).collect();
    let mut server_config = config.server.clone();
    if let Some(node) = &list.recorded_node {
        server_config.name = format!("flapwing replay of {node}");
    }
    let server = FoxgloveServer::start(&server_config, &specs, Control::default(), None)?;
    on_ready(server.addr());
    let channels: BTreeMap<u16, _> = list
        .channels
        .iter()
        .filter_map(|(id, ch)| server.channel(&ch.topic).map(|c| (*id, c.clone())))
        .collect();

    let started = Instant::now();
    let sleep_until = |t: Instant| {
        while !stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            if now >= t {
                return true;
            }
            std::thread::sleep((t - now).min(Duration::from_millis(50)));
        }
        false
    };
    let mut summary = ReplaySummary {
        addr: Some(server.addr()),
        truncated: list.truncated.clone(),
        skipped: list.skipped.clone(),
        data_section: list.data_section,
        ..ReplaySummary::default()
    };
    let mut played: BTreeMap<u16, u64> = BTreeMap::new();
    let mut lateness = Lateness::default();
    let mut go = true;
    while go && config.wait_subscriber && !server.channels().any(|c| c.subscribed()) {
        go = sleep_until(Instant::now() + Duration::from_millis(10));
    }
    go = go && sleep_until(Instant::now() + Duration::from_secs_f64(config.delay.max(0.0)));
    let (play_started, cpu0) = (Instant::now(), cpu_seconds(SERVER_THREAD));
    // A read error on a later pass (the file changed under the replay) ends it after cleanup.
    let mut passes = Ok(0);
    if go {
        passes = list.play(config.rate, config.repeat, &sleep_until, |m, due| {
            let Some(ch) = channels.get(&m.channel.id) else {
                return;
            };
            lateness.record(Instant::now().saturating_duration_since(due));
            ch.publish_cdr(&m.data, m.log_time);
            *played.entry(m.channel.id).or_default() += 1;
            summary.played += 1;
        });
    }
    summary.loops = *passes.as_ref().unwrap_or(&0);
    // Let the clients take the last messages before the connections close.
    server.flush(Duration::from_secs(2));
    summary.wall_seconds = started.elapsed().as_secs_f64();
    summary.play_seconds = play_started.elapsed().as_secs_f64();
    let cpu1 = cpu_seconds(SERVER_THREAD);
    summary.cpu_process_s = cpu0.0.zip(cpu1.0).map(|(a, b)| b - a);
    summary.cpu_server_thread_s = cpu0.1.zip(cpu1.1).map(|(a, b)| b - a);
    summary.late_p50_us = lateness.quantile_us(0.5);
    summary.late_p99_us = lateness.quantile_us(0.99);
    summary.late_max_us = lateness.quantile_us(1.0);
    summary.topics = list
        .channels
        .iter()
        .map(|(id, ch)| {
            let n = played.get(id).copied().unwrap_or(0);
            let sent = server.channel(&ch.topic).map(|c| c.counts().0).unwrap_or(0);
            (ch.topic.clone(), ch.schema_name().to_owned(), n, sent)
        })
        .collect();
    summary.clients = server.stats();
    server.stop();
    match passes {
        Err(e) => Err(FoxgloveError::Recording(PlaylistError::File(e))),
        Ok(_) => Ok(summary),
    }
}
