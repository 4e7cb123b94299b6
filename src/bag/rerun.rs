//! `replay --to-node`: the recorded control stream fed into a fresh engine, and the new states
//! compared with the recorded ones, message by message: a regression test of the physics across
//! versions (identical software gives identical bytes).
//!
//! What a recording of the node holds for this: the `flapwing` metadata record (parameters and
//! engine configuration at start, exact JSON), `~/command_status` (every control that changed
//! the wing, with the step it took effect at and the coefficients in force after it), and
//! `/parameter_events` (the value of each parameter change). The engine is deterministic and
//! step-indexed, so wall-clock timing plays no part: controls are applied at their recorded steps.
//!
//! A run with a board in the loop (`--hil`) also holds its HIL configuration (metadata `hil`),
//! every drive frame received (`~/drive`, with the step it arrived at, or the kind of a frame
//! that did not decode) and every sensor frame made (`~/sensors`); the wall-clock watchdog's
//! trips are on `~/command_status` (source `hil`) with their steps. The rerun feeds the same
//! frames to a fresh rig at the same steps, replays the trips, and compares the sensor frames
//! byte for byte, in order, besides the states (docs/hil.md).
//!
//! Matching rules (docs/model.md §16):
//! - `WingState` by its `step` field; `WingAero` and `WingPower` by order with the states (the node
//!   publishes the three from the same sample);
//! - `WingbeatSummary` by (reset epoch, wingbeat index): summaries dropped from a full ring at
//!   `--rate max` leave gaps, and the index restarts at 0 after each reset;
//! - header stamps are wall-clock and are taken from the recording; every other byte must match.
//!
//! The recorded outputs come to the comparison in the order it meets them ([`outputs`]), and a
//! HIL run's drive frames to the rig in the order it takes them ([`drives`]): from a
//! [`RecordedRun`]'s lists, or read from the file as the engine goes ([`StreamedRun`], what the
//! command does: memory bounded by what is in flight, not by the recording's length).

mod drives;
mod observer;
mod outputs;
mod stream;
mod wingbeats;

pub use stream::StreamedRun;

use super::integrity::{CrcCheck, DamagedChunk};
use super::messages::ReadOptions;
use super::parts::{Parts, Recording};
use super::reader::Damage;
use super::writer::{cdr_bytes, from_cdr};
use super::{BagError, RUN_METADATA};
use crate::hil::frame::DECODED;
use crate::hil::{HilConfig, Mode, Rig};
use crate::model::{WingModel, WingParameters};
use crate::msgs as m;
use crate::msgs::convert;
use crate::realtime::{DriveConfig, Engine, EngineConfig};
use drives::{Drives, HilInput, Inputs};
use observer::Observer;
use outputs::Outputs;

/// A recording's hardware-in-the-loop configuration (metadata `hil`).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct RecordedHil {
    pub link: String,
    pub config: HilConfig,
    pub drive: DriveConfig,
}

/// The parts of a node recording that a rerun needs, decoded.
#[derive(Debug, Clone, Default)]
pub struct RecordedRun {
    pub params: WingParameters,
    pub engine: EngineConfig,
    pub statuses: Vec<m::CommandStatus>,
    pub parameter_events: Vec<m::ParameterEvent>,
    pub states: Vec<m::WingState>,
    pub aero: Vec<m::WingAero>,
    pub power: Vec<m::WingPower>,
    pub wingbeats: Vec<m::WingbeatSummary>,
    /// With a board in the loop: its configuration, the drive frames received and the sensor
    /// frames made.
    pub hil: Option<RecordedHil>,
    pub drives: Vec<m::DriveSample>,
    pub sensors: Vec<m::SensorFrame>,
    /// Why the read stopped early (a crashed file, or a skipped chunk that held controls): None
    /// if the whole file was read.
    pub truncated: Option<String>,
    /// Damaged chunks left out (only when asked to skip them).
    pub skipped: Vec<DamagedChunk>,
    /// The unreadable end of a finished file, left out (only when asked to skip damage).
    pub lost: Option<Damage>,
    pub data_section: CrcCheck,
}

fn decode<M: serde::de::DeserializeOwned>(
    topic: &str,
    seq: u32,
    data: &[u8],
) -> Result<M, BagError> {
    from_cdr(data).map_err(|e| BagError::Message {
        topic: topic.to_owned(),
        sequence: seq,
        source: Box::new(e),
    })
}

/// Decoded messages with their log times.
type Timed<M> = Vec<(u64, M)>;

/// The messages logged before `cutoff` (all of them if None).
fn before<M>(all: Timed<M>, cutoff: Option<u64>) -> Vec<M> {
    all.into_iter()
        .filter(|(t, _)| cutoff.is_none_or(|c| *t < c))
        .map(|(_, m)| m)
        .collect()
}

const CONTROL_TYPES: [&str; 3] = [
    "flapwing_msgs/msg/CommandStatus",
    "rcl_interfaces/msg/ParameterEvent",
    // A board's drive frames are controls too.
    "flapwing_msgs/msg/DriveSample",
];

/// Whether a damaged chunk may have held controls (statuses or parameter events): then nothing
/// after its start can be rerun faithfully.
fn held_controls(bag: &Parts, chunk: &DamagedChunk) -> bool {
    chunk.topics.is_empty()
        || chunk.topics.iter().any(|t| {
            bag.channels_on(t)
                .any(|c| CONTROL_TYPES.contains(&c.schema_name()))
        })
}

/// After a read of the whole recording: why it ended early, if it did (`run.truncated`), and the
/// log time the comparison stops at (None: it covers everything read). A skipped chunk that
/// held controls ends it at its start, a part left out where the parts after it begin.
fn end_of_comparison(bag: &Parts, run: &mut RecordedRun) -> Option<u64> {
    run.truncated = bag
        .damage()
        .map(|d| bag.damage_reason(d))
        .or(run.lost.as_ref().map(|d| d.reason.clone()));
    let chunk_cutoff = run
        .skipped
        .iter()
        .filter(|c| held_controls(bag, c))
        .map(|c| c.start_ns.unwrap_or(0))
        .min();
    let gap = bag.first_gap_end();
    let cutoff = match (chunk_cutoff, gap) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    if let Some(c) = cutoff {
        run.truncated = Some(format!(
            "compared up to log time {} ({c} ns): {}",
            crate::bag::inspect::utc_iso8601(c),
            if chunk_cutoff == cutoff {
                "a damaged chunk skipped there may have held commands or parameter changes"
            } else {
                "a part of the recording left out before it may have held commands or parameter changes"
            }
        ));
    }
    cutoff
}

/// The parameters, engine configuration and HIL configuration from the `flapwing` metadata
/// record of a recording of the node.
fn read_metadata(bag: &Parts, run: &mut RecordedRun) -> Result<(), BagError> {
    let meta = bag.metadata_record(RUN_METADATA).ok_or_else(|| {
        BagError::Format(format!(
            "no `{RUN_METADATA}` metadata record: not a recording of `flapwing node`"
        ))
    })?;
    let field = |k: &str| {
        meta.get(k)
            .ok_or_else(|| BagError::Format(format!("metadata record lacks `{k}`")))
    };
    if field("source")? != "node" {
        return Err(BagError::Format(format!(
            "--to-node needs a recording of `flapwing node`, this one is from `{}`",
            field("source")?
        )));
    }
    run.params =
        serde_json::from_str(field("wing_parameters")?).map_err(|source| BagError::Metadata {
            key: "wing_parameters",
            source,
        })?;
    run.engine = serde_json::from_str(field("engine")?).map_err(|source| BagError::Metadata {
        key: "engine",
        source,
    })?;
    if let Some(h) = meta.get("hil") {
        run.hil = Some(
            serde_json::from_str(h).map_err(|source| BagError::Metadata { key: "hil", source })?,
        );
    }
    Ok(())
}

impl RecordedRun {
    /// Reads a recording made by `flapwing node --record` (finished or crashed: a crashed file
    /// gives what its closed chunks hold, and `truncated` says where it ends). A damaged chunk,
    /// or a data section that fails its CRC (the parameters come from a metadata record only
    /// that CRC covers), is an error unless `options` skip damage; a skipped chunk that held
    /// controls ends the comparison at its start. The parts of a bag folder are one run; a
    /// part left out (it would not open) ends the comparison where the parts after it begin.
    /// Every output and drive frame is held in memory: [`StreamedRun`] reads them as the rerun
    /// goes instead.
    pub fn from_bag(recording: &impl Recording, options: ReadOptions) -> Result<Self, BagError> {
        let parts = recording.parts();
        let bag = &parts;
        let mut run = RecordedRun::default();
        let (mut statuses, mut events, mut states, mut aero, mut power, mut beats) = (
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
        );
        let (mut drives, mut sensors) = (Vec::new(), Vec::new());
        let mut read = bag.read(options);
        for msg in &mut read {
            let msg = msg?;
            let (topic, seq, data, t) = (msg.topic(), msg.sequence, &msg.data[..], msg.log_time);
            match msg.channel.schema_name() {
                "flapwing_msgs/msg/CommandStatus" => statuses.push((t, decode(topic, seq, data)?)),
                "rcl_interfaces/msg/ParameterEvent" => events.push((t, decode(topic, seq, data)?)),
                "flapwing_msgs/msg/WingState" => states.push((t, decode(topic, seq, data)?)),
                "flapwing_msgs/msg/WingAero" => aero.push((t, decode(topic, seq, data)?)),
                "flapwing_msgs/msg/WingPower" => power.push((t, decode(topic, seq, data)?)),
                "flapwing_msgs/msg/WingbeatSummary" => beats.push((t, decode(topic, seq, data)?)),
                "flapwing_msgs/msg/DriveSample" => drives.push((t, decode(topic, seq, data)?)),
                "flapwing_msgs/msg/SensorFrame" => sensors.push((t, decode(topic, seq, data)?)),
                _ => {}
            }
        }
        run.data_section = read.data_section()?;
        run.skipped = read.skipped();
        run.lost = read.lost().cloned();
        drop(read);
        let cutoff = end_of_comparison(bag, &mut run);
        run.statuses = before(statuses, cutoff);
        run.parameter_events = before(events, cutoff);
        run.states = before(states, cutoff);
        run.aero = before(aero, cutoff);
        run.power = before(power, cutoff);
        if !run.skipped.is_empty() {
            // An aero or power message whose state was in a skipped chunk has nothing to be
            // matched with: it is left out with that chunk.
            let stamps: std::collections::HashSet<(i32, u32)> = run
                .states
                .iter()
                .map(|s| (s.header.stamp.sec, s.header.stamp.nanosec))
                .collect();
            let has_state = |h: &m::Header| stamps.contains(&(h.stamp.sec, h.stamp.nanosec));
            run.aero.retain(|a| has_state(&a.header));
            run.power.retain(|p| has_state(&p.header));
        }
        run.wingbeats = before(beats, cutoff);
        run.drives = before(drives, cutoff);
        run.sensors = before(sensors, cutoff);
        read_metadata(bag, &mut run)?;
        Ok(run)
    }
}

/// What the rerun must know of the recording before it starts, to know when it is done.
#[derive(Debug, Clone, Copy, Default)]
struct Facts {
    /// The largest step of a recorded state, and of a recorded status (0 if none).
    last_state_step: u64,
    last_status_step: u64,
    /// Recorded statuses of source `divergence`.
    divergences: usize,
    /// The index of the last recorded wingbeat summary.
    last_wingbeat: Option<u64>,
    /// Recorded sensor frames.
    sensors: usize,
    /// The largest arrival step of a recorded drive frame (0 if none).
    last_drive_step: u64,
}

impl Facts {
    fn of(run: &RecordedRun) -> Self {
        Self {
            last_state_step: run.states.iter().map(|s| s.step).max().unwrap_or(0),
            last_status_step: run
                .statuses
                .iter()
                .map(|s| s.applied_at_step)
                .max()
                .unwrap_or(0),
            divergences: run
                .statuses
                .iter()
                .filter(|s| s.source == "divergence")
                .count(),
            last_wingbeat: run.wingbeats.last().map(|w| w.wingbeat),
            sensors: run.sensors.len(),
            last_drive_step: run.drives.iter().map(|d| d.arrival_step).max().unwrap_or(0),
        }
    }

    /// The step after which nothing recorded is left to compare.
    fn last_step(&self) -> u64 {
        self.last_state_step
            .max(self.last_status_step)
            .max(self.last_drive_step)
    }
}

/// How one topic compares.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TopicComparison {
    pub type_name: &'static str,
    /// Recorded messages.
    pub recorded: usize,
    /// Recorded messages the rerun produced a counterpart for.
    pub compared: usize,
    /// Of those, byte-identical (headers aside).
    pub identical: usize,
    /// Largest |difference| over every numeric field.
    pub max_abs_diff: f64,
    /// The first differing message, described.
    pub first_mismatch: Option<String>,
}

impl TopicComparison {
    fn new(type_name: &'static str, recorded: usize) -> Self {
        Self {
            type_name,
            recorded,
            compared: 0,
            identical: 0,
            max_abs_diff: 0.0,
            first_mismatch: None,
        }
    }

    /// True if every recorded message was reproduced within `tolerance` (0: identical bytes).
    pub fn reproduced(&self, tolerance: f64) -> bool {
        self.compared == self.recorded
            && if tolerance == 0.0 {
                self.identical == self.compared
            } else {
                self.max_abs_diff <= tolerance
            }
    }
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RerunReport {
    pub steps: u64,
    pub controls_applied: usize,
    pub divergences_recorded: usize,
    pub divergences_rerun: usize,
    pub topics: Vec<TopicComparison>,
    /// Controls that could not be rebuilt (e.g. a parameter change without its event).
    pub problems: Vec<String>,
}

impl RerunReport {
    pub fn reproduced(&self, tolerance: f64) -> bool {
        self.problems.is_empty()
            && self.divergences_recorded == self.divergences_rerun
            && self.topics.iter().all(|t| t.reproduced(tolerance))
    }
}

/// A control to apply at a step.
enum Action {
    Coefficients(crate::model::Coefficients),
    Model(Box<WingModel>),
    /// An actuator constant (hardware in the loop).
    Actuator(crate::config::parameters::Setting),
    Reset,
}

/// The recorded statuses as actions at steps, in order.
fn actions(run: &RecordedRun, problems: &mut Vec<String>) -> Vec<(u64, Action)> {
    let mut out = Vec::new();
    let mut params = run.params;
    let mut events = run.parameter_events.iter();
    for st in &run.statuses {
        let step = st.applied_at_step;
        let coefficients = crate::model::Coefficients {
            k_phi: st.coefficients.k_phi,
            k_theta: st.coefficients.k_theta,
            k_psi: st.coefficients.k_psi,
            m_max: st.coefficients.m_max,
        };
        match (st.source.as_str(), st.accepted) {
            ("command", true) => {
                params.coefficients = coefficients;
                out.push((step, Action::Coefficients(coefficients)));
            }
            ("parameter", true) => {
                // The events of rejected changes (if any reached the loop) come first: skip to
                // the one that names this parameter.
                let event = events.by_ref().find(|e| {
                    e.changed_parameters
                        .iter()
                        .chain(&e.new_parameters)
                        .any(|p| p.name == st.field)
                });
                let Some(p) = event.and_then(|e| {
                    e.changed_parameters
                        .iter()
                        .chain(&e.new_parameters)
                        .find(|p| p.name == st.field)
                }) else {
                    problems.push(format!(
                        "step {step}: parameter {} applied but no /parameter_events message gives its value",
                        st.field
                    ));
                    continue;
                };
                let Some(value) = convert::from_parameter_value(&p.value) else {
                    problems.push(format!(
                        "step {step}: parameter {} has an unknown type",
                        p.name
                    ));
                    continue;
                };
                if let Ok(s @ crate::config::parameters::Setting::Actuator(..)) =
                    crate::config::parameters::setting(&p.name, &value)
                {
                    out.push((step, Action::Actuator(s)));
                    continue;
                }
                match crate::config::parameters::with_value(&params, &p.name, &value) {
                    Ok(mut next) => {
                        // The loop reports the coefficients in force after the swap.
                        next.coefficients = coefficients;
                        match WingModel::new(next) {
                            Ok(model) => {
                                params = next;
                                out.push((step, Action::Model(Box::new(model))));
                            }
                            Err(e) => {
                                problems.push(format!("step {step}: parameter {}: {e}", p.name))
                            }
                        }
                    }
                    Err(e) => problems.push(format!("step {step}: {e}")),
                }
            }
            ("reset", _) => out.push((step, Action::Reset)),
            _ => {}
        }
    }
    out
}

/// |a - b| over every number of two messages of the same type (as JSON trees).
fn max_abs_diff<M: serde::Serialize>(a: &M, b: &M) -> f64 {
    fn walk(a: &serde_json::Value, b: &serde_json::Value, acc: &mut f64) {
        use serde_json::Value as V;
        match (a, b) {
            (V::Number(x), V::Number(y)) => {
                if let (Some(x), Some(y)) = (x.as_f64(), y.as_f64()) {
                    let d = (x - y).abs();
                    *acc = if d.is_nan() {
                        f64::INFINITY
                    } else {
                        acc.max(d)
                    };
                }
            }
            (V::Array(x), V::Array(y)) => x.iter().zip(y).for_each(|(x, y)| walk(x, y, acc)),
            (V::Object(x), V::Object(y)) => {
                for (k, v) in x {
                    if let Some(w) = y.get(k) {
                        walk(v, w, acc);
                    }
                }
            }
            (V::Null, V::Null) => {}
            _ if a != b => *acc = f64::INFINITY,
            _ => {}
        }
    }
    let (Ok(a), Ok(b)) = (serde_json::to_value(a), serde_json::to_value(b)) else {
        return f64::INFINITY;
    };
    let mut acc = 0.0;
    walk(&a, &b, &mut acc);
    acc
}

/// Compares one rerun message with its recorded counterpart (header taken from the recording).
fn compare<M: serde::Serialize + std::fmt::Debug>(
    c: &mut TopicComparison,
    what: &str,
    recorded: &M,
    rerun: &M,
) {
    c.compared += 1;
    let same = matches!((cdr_bytes(recorded), cdr_bytes(rerun)), (Ok(a), Ok(b)) if a == b);
    if same {
        c.identical += 1;
        return;
    }
    let d = max_abs_diff(recorded, rerun);
    c.max_abs_diff = c.max_abs_diff.max(d);
    if c.first_mismatch.is_none() {
        c.first_mismatch = Some(format!(
            "{what}: max |difference| {d:e}\n  recorded {recorded:?}\n  rerun    {rerun:?}"
        ));
    }
}

/// Applies the recorded controls due at the engine's step (one due before it is a problem);
/// true if an actuator constant changed.
fn apply_due(
    engine: &mut Engine,
    actions: &mut std::iter::Peekable<std::vec::IntoIter<(u64, Action)>>,
    observer: &mut Observer,
    problems: &mut Vec<String>,
) -> bool {
    let idx = engine.step_index();
    let mut actuator = false;
    while let Some((s, _)) = actions.peek() {
        if *s > idx {
            break;
        }
        let Some((s, a)) = actions.next() else { break };
        if s < idx {
            problems.push(format!("a control at step {s} comes after step {idx}"));
            continue;
        }
        match a {
            Action::Coefficients(c) => {
                if let Err(e) = engine.apply(c) {
                    problems.push(format!("step {idx}: recorded command rejected: {e}"));
                }
            }
            Action::Model(model) => {
                if let Err(e) = engine.replace_model(*model) {
                    problems.push(format!("step {idx}: recorded parameter rejected: {e}"));
                }
            }
            Action::Actuator(setting) => {
                let applied = engine.actuator().copied().and_then(|mut a| {
                    setting.apply_actuator(&mut a);
                    engine.set_actuator(a)
                });
                match applied {
                    Some(Ok(_)) => actuator = true,
                    Some(Err(e)) => problems.push(format!(
                        "step {idx}: recorded {} rejected: {e}",
                        setting.name()
                    )),
                    None => problems.push(format!(
                        "step {idx}: {} recorded but no external actuator",
                        setting.name()
                    )),
                }
            }
            Action::Reset => {
                engine.reset();
                observer.new_epoch();
            }
        }
    }
    actuator
}

/// Feeds the recorded controls into a fresh engine and compares its messages with the recording.
pub fn rerun(run: &RecordedRun) -> Result<RerunReport, BagError> {
    let mut drives = drives::Held::new(&run.drives);
    rerun_with(
        run,
        &Facts::of(run),
        &mut outputs::Memory::new(run),
        &mut drives,
    )
}

/// [`rerun`] against `outputs` and `drives`: `run` gives the other controls (its lists of
/// outputs and drive frames are not read).
fn rerun_with(
    run: &RecordedRun,
    facts: &Facts,
    outputs: &mut dyn Outputs,
    drives: &mut dyn Drives,
) -> Result<RerunReport, BagError> {
    if let Some(hil) = &run.hil {
        return rerun_hil(run, hil, facts, outputs, drives);
    }
    let mut problems = Vec::new();
    let model = WingModel::new(run.params).map_err(BagError::RecordedModel)?;
    let mut engine = Engine::new(model, run.engine);
    let actions = actions(run, &mut problems);
    let controls_applied = actions.len();
    let mut actions = actions.into_iter().peekable();
    let mut observer = Observer::new(outputs, facts.last_wingbeat);
    let last_step = facts.last_step();
    // At `--rate max` samples are ~1 ms of wall time apart, a few wingbeats.
    let extra_steps = 64 * u64::from(run.engine.steps_per_beat.max(4));

    loop {
        let idx = engine.step_index();
        observer.observe(&engine);
        apply_due(&mut engine, &mut actions, &mut observer, &mut problems);
        observer.failed()?;
        if idx >= last_step && (observer.beats_done() || idx >= last_step + extra_steps) {
            // The last wingbeats may complete after the last sample: go on (bounded) until the
            // rerun has produced the last recorded one.
            break;
        }
        let e = engine.step();
        observer.event(e);
    }
    let divergences_rerun = observer.divergences();
    let (topics, _) = observer.finish()?;
    Ok(RerunReport {
        steps: engine.step_index(),
        controls_applied,
        divergences_recorded: facts.divergences,
        divergences_rerun,
        topics,
        problems,
    })
}

/// A HIL run: the recorded drive frames fed to a fresh rig at their steps (and the wall-clock
/// watchdog's trips replayed at theirs), its sensor frames compared byte for byte in order.
fn rerun_hil(
    run: &RecordedRun,
    hil: &RecordedHil,
    facts: &Facts,
    outputs: &mut dyn Outputs,
    drives: &mut dyn Drives,
) -> Result<RerunReport, BagError> {
    let mut problems = Vec::new();
    let model = WingModel::new(run.params).map_err(BagError::RecordedModel)?;
    let engine = Engine::with_drive(model, run.engine, hil.drive)
        .map_err(|e| BagError::RecordedHil(e.to_string()))?;
    let mut rig = Rig::new(engine, hil.config).map_err(|e| BagError::RecordedHil(e.to_string()))?;
    let actions = actions(run, &mut problems);
    let controls_applied = actions.len();
    let mut actions = actions.into_iter().peekable();
    let mut observer = Observer::new(outputs, facts.last_wingbeat);
    let last_step = facts.last_step();
    let lockstep = hil.config.mode == Mode::Lockstep;

    // Frames and trips by (step, then the wall-clock time the loop stamped them with).
    let mut inputs = Inputs::new(drives, &run.statuses);

    loop {
        observer.observe(rig.engine());
        if apply_due(rig.engine_mut(), &mut actions, &mut observer, &mut problems) {
            rig.sync_limits();
        }
        observer.failed()?;
        let idx = rig.engine().step_index();
        while inputs.peek_step()?.is_some_and(|s| s <= idx) {
            let Some((s, input)) = inputs.take()? else {
                break;
            };
            if s < idx {
                problems.push(format!("a drive frame at step {s} comes after step {idx}"));
                continue;
            }
            match input {
                HilInput::Trip => {
                    rig.trip();
                }
                HilInput::Frame(r) if r.malformed != DECODED => {
                    rig.on_malformed(r.malformed);
                }
                HilInput::Frame(r) => {
                    let now = r.arrival_ns as f64 * 1e-9;
                    let obs = &mut observer;
                    let h = rig
                        .on_frame_with(&r.frame.encode(), now, |e, engine| obs.unfitted(e, engine));
                    if let Some(reply) = h.reply {
                        observer.sensor(&reply);
                    }
                }
            }
            // A lockstep frame has stepped a tick: what is due at the new step comes first.
            if rig.engine().step_index() != idx {
                break;
            }
        }
        observer.failed()?;
        if rig.engine().step_index() != idx {
            continue;
        }
        let next = inputs.peek_step()?;
        let done = next.is_none() && idx >= last_step;
        if lockstep {
            if done {
                break;
            }
            let Some(next) = next else {
                problems.push(format!(
                    "lockstep: controls recorded after step {idx} but no frame to get there"
                ));
                break;
            };
            problems.push(format!(
                "lockstep: the wing waits at step {idx} but the next recorded frame is at step {next}"
            ));
            break;
        }
        if done
            && (observer.sensors_made() >= facts.sensors
                || idx >= last_step + 64 * u64::from(rig.engine().steps_per_tick()))
        {
            break;
        }
        let (frame, e, _) = rig.advance();
        observer.unfitted(e, rig.engine());
        if let Some(f) = frame {
            observer.sensor(&f);
        }
    }
    if observer.sensors_made() != facts.sensors {
        problems.push(format!(
            "the rerun made {} sensor frames, the recording holds {}",
            observer.sensors_made(),
            facts.sensors
        ));
    }
    let divergences_rerun = observer.divergences();
    let (mut topics, sensors) = observer.finish()?;
    topics.push(sensors);
    Ok(RerunReport {
        steps: rig.engine().step_index(),
        controls_applied,
        divergences_recorded: facts.divergences,
        divergences_rerun,
        topics,
        problems,
    })
}
