//! The publisher thread: it drains the loop's rings (statuses first, then samples, then
//! wingbeats, each fitted here), settles every status with the [`Controller`], and publishes:
//! state, aero, power and /tf per sample, the wingbeat summaries, the command statuses (a failed
//! status write is kept and sent again, in order), and the planform marker when it changes;
//! the wing's scene ([`SceneTap`]) to the sinks only (a Foxglove type, not over DDS), and only
//! while one wants it.

use super::command_timing::CommandTiming;
use super::hil::HilSide;
use super::{PublishCounters, Stamper, wall_ns};
use crate::model::WingParameters;
use crate::msgs::convert::{self, Frames};
use crate::msgs::sink::Fanout;
use crate::msgs::streams::Stream;
use crate::msgs::{self as m, RosMessage};
use crate::realtime::control::{Controller, Source, StatusEvent};
use crate::realtime::runtime::LoopOutputs;
use crate::ros::{RosError, dds, types};
use crate::scene::tap::SceneTap;
use ros2_client::{Node, Publisher};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// A publisher of stream `stream`, with the stream's topic and QoS.
pub(super) fn publisher<M: RosMessage + ros2_client::Message>(
    node: &mut Node,
    private: &str,
    stream: Stream,
) -> Result<Publisher<M>, RosError> {
    debug_assert_eq!(
        stream.type_name(),
        format!("{}/{}", M::PACKAGE, M::TYPE),
        "{stream:?}"
    );
    let qos = crate::ros::qos::of(stream.qos());
    let topic = super::topic_name(&stream.topic(private))?;
    let t = node
        .create_topic(&topic, types::type_name::<M>(), &qos)
        .map_err(dds("create topic"))?;
    node.create_publisher(&t, Some(qos))
        .map_err(dds("create publisher"))
}

/// Publishes `msg` on `stream` and hands it to the sinks that want it, with the times it was
/// sent and came back from DDS; true if the write succeeded.
pub(super) fn send<M: serde::Serialize>(
    p: &Publisher<M>,
    stream: Stream,
    msg: M,
    sinks: &Fanout,
    counts: &PublishCounters,
) -> bool {
    counts.attempt(stream);
    let t_pub = wall_ns();
    let encoded = sinks.encode(stream, &msg);
    let ok = p.publish(msg).is_ok();
    counts.result(stream, ok);
    sinks.deliver(encoded, t_pub, wall_ns());
    ok
}

/// The publishers the publisher thread owns (one per published sample/event stream).
pub(super) struct Publishers {
    pub state: Publisher<m::WingState>,
    pub aero: Publisher<m::WingAero>,
    pub power: Publisher<m::WingPower>,
    pub wingbeat: Publisher<m::WingbeatSummary>,
    pub status: Publisher<m::CommandStatus>,
    pub tf: Publisher<m::TFMessage>,
    pub marker: Publisher<m::Marker>,
}

impl Publishers {
    pub fn new(node: &mut Node, private: &str) -> Result<Self, RosError> {
        Ok(Self {
            state: publisher(node, private, Stream::State)?,
            aero: publisher(node, private, Stream::Aero)?,
            power: publisher(node, private, Stream::Power)?,
            wingbeat: publisher(node, private, Stream::Wingbeat)?,
            status: publisher(node, private, Stream::CommandStatus)?,
            tf: publisher(node, private, Stream::Tf)?,
            marker: publisher(node, private, Stream::Marker)?,
        })
    }
}

/// At most this many command statuses wait for a retry; beyond it new ones are dropped (counted).
const MAX_PENDING_STATUSES: usize = 10_000;

/// Wingbeats fitted and published per [`PublisherSide::drain`] (free-running, about a
/// millisecond's worth).
const WINGBEATS_PER_DRAIN: usize = 32;

/// The publisher thread's state.
pub(super) struct PublisherSide {
    pub pubs: Publishers,
    pub outputs: LoopOutputs,
    pub rejections: mpsc::Receiver<StatusEvent>,
    pub controller: Arc<Controller>,
    /// The coefficients in force after each settled status, for the parameter store.
    pub in_force: watch::Sender<WingParameters>,
    pub frames: Frames,
    pub counts: Arc<PublishCounters>,
    pub sinks: Arc<Fanout>,
    /// Command statuses whose write failed, sent again in order before any newer one.
    pub pending_statuses: VecDeque<m::CommandStatus>,
    /// The wing's scene, built while a sink wants it.
    pub scene: SceneTap,
    /// With a board in the loop: its frames, `~/sensors`, `/clock`.
    pub hil: Option<HilSide>,
    /// Wakes the diagnostics task (a HIL watchdog event goes out at once).
    pub diag_wake: Arc<tokio::sync::Notify>,
    pub stamper: Stamper,
    /// Where a command's answer is timed, from its take to its status's publish.
    pub timing: Arc<CommandTiming>,
}

/// True if the planform marker of `b` differs from `a`'s.
fn planform_changed(a: &WingParameters, b: &WingParameters) -> bool {
    b.chord() != a.chord()
        || b.morphology.wing_length != a.morphology.wing_length
        || b.morphology.mean_chord != a.morphology.mean_chord
        || b.aero.rotation_axis_position != a.aero.rotation_axis_position
}

impl PublisherSide {
    /// A command status: like [`send`], but a failed write is kept and sent again later, in
    /// order (a lagging or vanished reliable reader must not leave a command unanswered).
    /// Handed to the sinks once, at the first attempt.
    fn send_status(&mut self, msg: m::CommandStatus) {
        let stream = Stream::CommandStatus;
        let sinks = &*self.sinks;
        if self.pending_statuses.is_empty() {
            if !send(&self.pubs.status, stream, msg.clone(), sinks, &self.counts) {
                self.counts.status_retry();
                self.pending_statuses.push_back(msg);
            }
            return;
        }
        // Behind older waiting statuses: queued, not written (to the sinks now, when it was
        // made).
        self.counts.attempt(stream);
        let now = wall_ns();
        sinks.record(stream, &msg, now, now);
        if self.pending_statuses.len() < MAX_PENDING_STATUSES {
            self.pending_statuses.push_back(msg);
        } else {
            self.counts.status_unsent(1);
        }
    }

    /// Sends the waiting statuses, oldest first, until one fails; true if any went out.
    fn retry_statuses(&mut self) -> bool {
        let mut any = false;
        while let Some(msg) = self.pending_statuses.front() {
            if self.pubs.status.publish(msg.clone()).is_err() {
                break;
            }
            self.pending_statuses.pop_front();
            self.counts.sent_late(Stream::CommandStatus);
            any = true;
        }
        any
    }

    fn publish_marker(&mut self, params: &WingParameters) {
        self.scene.on_parameters(params);
        let mk = convert::planform(params, self.stamper.now_ns(), &self.frames);
        send(
            &self.pubs.marker,
            Stream::Marker,
            mk,
            &self.sinks,
            &self.counts,
        );
    }

    /// One status from the loop: settled (the mirror of what is in force, the caller's
    /// answer), then published.
    fn loop_status(&mut self, st: StatusEvent) {
        let before = self.controller.in_force();
        self.controller.settle(&st);
        if st.accepted()
            && matches!(st.source, Source::Parameter(_))
            && planform_changed(&before, &st.params)
        {
            self.publish_marker(&st.params);
        }
        if st.params != before {
            self.in_force.send_replace(st.params);
        }
        if let Source::Hil { event, .. } = st.source
            && matches!(event, "watchdog" | "stalled" | "resumed")
        {
            self.diag_wake.notify_one();
        }
        self.send_status(convert::command_status(&st));
        self.answered(&st);
    }

    /// A command's status has been published (or queued for a retry): its answer timed.
    fn answered(&self, st: &StatusEvent) {
        if st.source == Source::Command {
            self.timing.answered(st.ticket, wall_ns());
        }
    }

    fn drain(&mut self) -> bool {
        let mut any = self.retry_statuses();
        // Statuses first: few, and what a controller waits for. Free-running, the wingbeats
        // below (each fitted here) can take most of a millisecond.
        while let Ok(st) = self.outputs.statuses.pop() {
            any = true;
            self.loop_status(st);
        }
        while let Ok(st) = self.rejections.try_recv() {
            any = true;
            self.controller.settle_rejection(&st);
            self.send_status(convert::command_status(&st));
            self.answered(&st);
        }
        let (sinks, c) = (&*self.sinks, &*self.counts);
        let scene_wanted = sinks.wants(Stream::Scene);
        while let Ok(s) = self.outputs.samples.pop() {
            any = true;
            let f = &self.frames;
            let (v, ns) = (&s.value, s.stamp_ns);
            let p = &self.pubs;
            send(
                &p.state,
                Stream::State,
                convert::wing_state(v, ns, f),
                sinks,
                c,
            );
            send(
                &p.aero,
                Stream::Aero,
                convert::wing_aero(v, ns, f),
                sinks,
                c,
            );
            send(
                &p.power,
                Stream::Power,
                convert::wing_power(v, ns, f),
                sinks,
                c,
            );
            send(&p.tf, Stream::Tf, convert::transform(v, ns, f), sinks, c);
            if scene_wanted && let Some(u) = self.scene.on_sample(v, ns) {
                c.attempt(Stream::Scene);
                c.result(Stream::Scene, true);
                sinks.record(Stream::Scene, &u, ns, wall_ns());
            }
        }
        if let Some(h) = &mut self.hil {
            any |= h.drain(sinks, c);
        }
        // At most WINGBEATS_PER_DRAIN, so that a status is never queued behind a long run of
        // them (the caller drains again at once while there is work).
        for _ in 0..WINGBEATS_PER_DRAIN {
            let Some(w) = self.outputs.wingbeats.pop() else {
                break;
            };
            any = true;
            if scene_wanted {
                self.scene.on_wingbeat(self.outputs.wingbeats.last_angles());
            }
            let msg = convert::wingbeat(&w.value, w.stamp_ns, &self.frames);
            send(&self.pubs.wingbeat, Stream::Wingbeat, msg, sinks, c);
        }
        any
    }

    /// Runs until `done` is set and the rings are drained (waiting statuses get up to a second
    /// more); returns how many statuses were never sent.
    pub fn run(mut self, done: Arc<AtomicBool>, initial: WingParameters) {
        self.publish_marker(&initial);
        let mut grace: Option<Instant> = None;
        loop {
            let finishing = done.load(Ordering::Acquire);
            let any = self.drain();
            if finishing && !any {
                let deadline =
                    *grace.get_or_insert_with(|| Instant::now() + Duration::from_secs(1));
                if self.pending_statuses.is_empty() || Instant::now() >= deadline {
                    break;
                }
            }
            if !any {
                std::thread::sleep(Duration::from_micros(500));
            }
        }
        self.counts
            .status_unsent(self.pending_statuses.len() as u64);
    }
}
