//! `flapwing node` assembled: the ROS node ([`crate::ros::node`]) and, when asked, its recording
//! ([`crate::bag::node_recording`]) and the Foxglove server ([`super::foxglove`]) subscribed to
//! the node's streams before anything is published, finished after the node stops.

use super::AppError;
use crate::bag::node_recording::{NodeRecording, NotRecording, Recording};
use crate::bag::recorder::RecorderConfig;
use crate::foxglove::{LiveReport, ServerConfig};
use crate::msgs::run_info::{RunInfo, run_metadata};
use crate::ros::DdsError;
use crate::ros::node::{self, Endpoints, Handles, NodeConfig, Summary};
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{SystemTime, UNIX_EPOCH};

/// A recording of the node's streams.
#[derive(Debug, Clone)]
pub struct RecordSetup {
    pub config: RecorderConfig,
    /// Extra entries for the recording's metadata record (e.g. the command line).
    pub extra: Vec<(&'static str, String)>,
}

/// What the node did, and what its recording holds.
#[derive(Debug, Clone)]
pub struct NodeRun {
    pub summary: Summary,
    /// None if no recording was asked for.
    pub recording: Option<Recording>,
    /// The Foxglove server's clients and what it sent (None: not asked for).
    pub foxglove: Option<LiveReport>,
}

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// Runs the node (see [`node::run`]), recording its streams if `record` says so and serving
/// them to Foxglove if `foxglove` does. A recorder that cannot start is reported (log,
/// `/diagnostics`, the returned [`Recording`]) and the node runs without it; a Foxglove address
/// that cannot be bound stops the start. `on_start` gets where Foxglove is served.
pub fn run(
    config: NodeConfig,
    record: Option<RecordSetup>,
    foxglove: Option<ServerConfig>,
    stop: &AtomicBool,
    on_start: impl FnOnce(&Endpoints, Option<SocketAddr>),
) -> Result<NodeRun, AppError> {
    let sinks = config.sinks.clone();
    let hil = config.hil.as_ref().map(|h| h.metadata());
    let (params, engine, rate, publish_rate) = (
        config.params,
        config.engine,
        config.rate,
        config.publish_rate,
    );
    let mut recorder: Result<Option<NodeRecording>, String> = Ok(None);
    let live = std::cell::OnceCell::new();
    let before_publishing = |e: &Endpoints, h: &Handles| -> Result<(), DdsError> {
        if let Some(fc) = &foxglove {
            let _ = live.set(super::foxglove::start(fc, e, h, &sinks)?);
        }
        let Some(setup) = record else {
            sinks.subscribe(Arc::new(NotRecording { reason: None }));
            return Ok(());
        };
        let mut extra: Vec<(&'static str, String)> = vec![
            ("rate", format!("{rate:?}")),
            ("publish_rate_hz", publish_rate.to_string()),
            ("decimation", e.decimation.to_string()),
            ("started_at_ns", wall_ns().to_string()),
            (
                "flush_interval_ms",
                setup.config.flush_interval.as_millis().to_string(),
            ),
        ];
        extra.extend(setup.extra);
        if let Some(h) = hil {
            extra.push(("hil", h));
        }
        let info = RunInfo {
            source: "node",
            node: &e.node,
            params: &params,
            engine: Some(&engine),
            extra,
        };
        match NodeRecording::start(setup.config, &e.node, run_metadata(&info)) {
            Ok(r) => {
                sinks.subscribe(r.sink());
                recorder = Ok(Some(r));
            }
            Err(e) => {
                log::error!("cannot record: {e}; the node runs without recording");
                sinks.subscribe(Arc::new(NotRecording {
                    reason: Some(e.to_string()),
                }));
                recorder = Err(e.to_string());
            }
        }
        Ok(())
    };
    let summary = node::run(config, stop, before_publishing, |e| {
        on_start(e, live.get().map(|l| l.addr()))
    });
    let foxglove = live.into_inner().map(|l| l.stop());
    let summary = summary?;
    let attempted = summary.published.attempted;
    let recording = match recorder {
        Ok(Some(r)) => Some(r.finish(|s| attempted[s.index()])),
        Ok(None) => None,
        Err(e) => Some(Recording::failed(e)),
    };
    Ok(NodeRun {
        summary,
        recording,
        foxglove,
    })
}
