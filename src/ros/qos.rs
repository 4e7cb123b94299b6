//! The QoS of every endpoint of the node, in one place. ros2-client's defaults (best-effort
//! depth-1 subscriptions, reliable depth-1 publishers) differ from rclpy's, so each endpoint
//! sets its profile explicitly.
//!
//! | endpoint                         | reliability | history        | durability      |
//! |----------------------------------|-------------|----------------|-----------------|
//! | `~/state`, `~/aero`, `~/power`   | best effort | keep last 10   | volatile        |
//! | `~/wingbeat`, `~/command_status` | reliable    | keep last 100  | transient local |
//! | `~/command` (subscription)       | reliable    | keep last 1000 | volatile        |
//! | `/tf`                            | reliable    | keep last 100  | volatile        |
//! | `~/marker`                       | reliable    | keep last 1    | transient local |
//! | `/diagnostics`                   | reliable    | keep last 10   | volatile        |
//! | `~/reset`, `~/pause`, `~/resume` | reliable    | keep last 10   | volatile        |
//!
//! Matching rules to remember: a reliable reader never matches a best-effort writer, and a
//! transient-local reader never matches a volatile writer (silently, on both sides).

use crate::msgs::streams::{self as topics, OfferedQos};
use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};

/// Reliable writers never block the publisher thread: a write that finds the send buffer full
/// (a reader that lags or vanished without a goodbye) fails at once and is counted as dropped,
/// so one stuck reader cannot stall the other topics.
const WHEN_FULL: WhenFull = WhenFull::Fail;

fn profile(reliable: bool, depth: usize, transient_local: bool) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(if reliable {
            Reliability::Reliable {
                when_full: WHEN_FULL,
            }
        } else {
            Reliability::BestEffort
        })
        .history(History::KeepLast { depth })
        .durability(if transient_local {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        })
}

/// The ros2-client profile of one row of the table in [`crate::msgs::streams`] (every topic's
/// QoS comes from there: [`crate::msgs::streams::Stream::qos`]; shared with the
/// recorder, which writes the same QoS into each channel's `offered_qos_profiles`).
pub fn of(q: OfferedQos) -> QosProfile {
    profile(q.reliable, q.depth as usize, q.transient_local)
}

/// Service request and reply topics (rmw's services default).
pub fn services() -> QosProfile {
    of(topics::SERVICES)
}
