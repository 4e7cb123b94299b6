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

use super::integrity::{CrcCheck, DamagedChunk};
use super::messages::ReadOptions;
use super::parts::{Parts, Recording};
use super::reader::Damage;
use super::writer::{cdr_bytes, from_cdr};
use super::{BagError, RUN_METADATA};
use crate::hil::frame::DECODED;
use crate::hil::runtime::DriveRecord;
use crate::hil::{HilConfig, Mode, Rig};
use crate::model::{WingModel, WingParameters};
use crate::msgs as m;
use crate::msgs::convert::{self, Frames};
use crate::realtime::wingbeat::CompletedWingbeat;
use crate::realtime::{DriveConfig, Engine, EngineConfig, StepEvent, WingbeatSummary};
use std::collections::{BTreeMap, HashMap};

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

impl RecordedRun {
    /// Reads a recording made by `flapwing node --record` (finished or crashed: a crashed file
    /// gives what its closed chunks hold, and `truncated` says where it ends). A damaged chunk,
    /// or a data section that fails its CRC (the parameters come from a metadata record only
    /// that CRC covers), is an error unless `options` skip damage; a skipped chunk that held
    /// controls ends the comparison at its start. The parts of a bag folder are one run; a
    /// part left out (it would not open) ends the comparison where the parts after it begin.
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
        run.params = serde_json::from_str(field("wing_parameters")?).map_err(|source| {
            BagError::Metadata {
                key: "wing_parameters",
                source,
            }
        })?;
        run.engine =
            serde_json::from_str(field("engine")?).map_err(|source| BagError::Metadata {
                key: "engine",
                source,
            })?;
        if let Some(h) = meta.get("hil") {
            run.hil = Some(
                serde_json::from_str(h)
                    .map_err(|source| BagError::Metadata { key: "hil", source })?,
            );
        }
        Ok(run)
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

/// For each recorded state, the index of the message of `others` from the same sample: the one
/// with the same header stamp (the node stamps the three alike), or by order where stamps
/// repeat.
fn pair<M>(
    states: &[m::WingState],
    others: &[M],
    header: impl Fn(&M) -> &m::Header,
) -> Vec<Option<usize>> {
    let key = |h: &m::Header| (h.stamp.sec, h.stamp.nanosec);
    let by_stamp: HashMap<(i32, u32), usize> = others
        .iter()
        .enumerate()
        .map(|(i, o)| (key(header(o)), i))
        .collect();
    let unique_states = states
        .iter()
        .map(|s| key(&s.header))
        .collect::<std::collections::HashSet<_>>()
        .len()
        == states.len();
    if by_stamp.len() == others.len() && unique_states {
        states
            .iter()
            .map(|s| by_stamp.get(&key(&s.header)).copied())
            .collect()
    } else {
        (0..states.len())
            .map(|i| (i < others.len()).then_some(i))
            .collect()
    }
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

/// What the rerun compares as it goes: the recorded samples by step, the wingbeats it makes.
struct Observer<'a> {
    run: &'a RecordedRun,
    frames: Frames,
    states: TopicComparison,
    aero: TopicComparison,
    power: TopicComparison,
    samples: std::iter::Peekable<std::collections::btree_map::IntoIter<u64, Vec<usize>>>,
    /// The aero and power message of each state ([`pair`]).
    aero_of: Vec<Option<usize>>,
    power_of: Vec<Option<usize>>,
    /// Rerun wingbeats by (epoch, index).
    beats: HashMap<(u64, u64), WingbeatSummary>,
    epoch: u64,
    last_index: Option<u64>,
    divergences: usize,
}

impl<'a> Observer<'a> {
    fn new(run: &'a RecordedRun) -> Self {
        let mut by_step: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
        for (i, s) in run.states.iter().enumerate() {
            by_step.entry(s.step).or_default().push(i);
        }
        Self {
            run,
            frames: Frames::new("flapwing"),
            states: TopicComparison::new("flapwing_msgs/WingState", run.states.len()),
            aero: TopicComparison::new("flapwing_msgs/WingAero", run.aero.len()),
            power: TopicComparison::new("flapwing_msgs/WingPower", run.power.len()),
            samples: by_step.into_iter().peekable(),
            aero_of: pair(&run.states, &run.aero, |a| &a.header),
            power_of: pair(&run.states, &run.power, |p| &p.header),
            beats: HashMap::new(),
            epoch: 0,
            last_index: None,
            divergences: 0,
        }
    }

    /// Compares the samples recorded at the engine's step, if any (a sample is taken after a
    /// step, before the next tick's controls).
    fn observe(&mut self, engine: &Engine) {
        let idx = engine.step_index();
        let Some((step, _)) = self.samples.peek() else {
            return;
        };
        if *step != idx {
            return;
        }
        let (_, list) = self.samples.next().unwrap_or_default();
        let sample = engine.sample();
        let (run, f) = (self.run, &self.frames);
        for i in list {
            let rec = &run.states[i];
            let mut new = convert::wing_state(&sample, 0, f);
            new.header = rec.header.clone();
            compare(&mut self.states, &format!("state at step {idx}"), rec, &new);
            if let Some(rec) = self.aero_of[i].and_then(|k| run.aero.get(k)) {
                let mut new = convert::wing_aero(&sample, 0, f);
                new.header = rec.header.clone();
                compare(&mut self.aero, &format!("aero at step {idx}"), rec, &new);
            }
            if let Some(rec) = self.power_of[i].and_then(|k| run.power.get(k)) {
                let mut new = convert::wing_power(&sample, 0, f);
                new.header = rec.header.clone();
                compare(&mut self.power, &format!("power at step {idx}"), rec, &new);
            }
        }
    }

    /// The wing went back to rest (a reset or a divergence): a new epoch of wingbeat indices.
    fn new_epoch(&mut self) {
        self.epoch += 1;
        self.last_index = None;
    }

    fn event(&mut self, e: StepEvent) {
        match e {
            StepEvent::Wingbeat(w) => {
                // A drop in the index is a reset this rerun did not see as one (a board's
                // restart frame).
                if self.last_index.is_some_and(|l| w.wingbeat <= l) {
                    self.epoch += 1;
                }
                self.last_index = Some(w.wingbeat);
                self.beats.insert((self.epoch, w.wingbeat), w);
            }
            StepEvent::Diverged { .. } => {
                self.divergences += 1;
                self.new_epoch();
            }
            StepEvent::Nothing => {}
        }
    }

    /// A step's event of an engine that hands out wingbeats unfitted.
    fn unfitted(&mut self, e: StepEvent<CompletedWingbeat>, engine: &Engine) {
        self.event(e.map_wingbeat(|c| c.summarize(engine.completed_samples())));
        self.observe(engine);
    }

    /// The last recorded wingbeat has its counterpart.
    fn beats_done(&self) -> bool {
        match self.run.wingbeats.last() {
            None => true,
            Some(w) => self.beats.contains_key(&(self.epoch, w.wingbeat)),
        }
    }

    /// The recorded wingbeats against the rerun's, by (epoch, index).
    fn wingbeats(&self) -> TopicComparison {
        let run = self.run;
        let mut beats = TopicComparison::new("flapwing_msgs/WingbeatSummary", run.wingbeats.len());
        // Recorded wingbeats: a drop in the index means a reset.
        let mut rec_epoch = 0u64;
        let mut last_index: Option<u64> = None;
        for rec in &run.wingbeats {
            if last_index.is_some_and(|l| rec.wingbeat <= l) {
                rec_epoch += 1;
            }
            last_index = Some(rec.wingbeat);
            // Resets with no wingbeat in between leave no trace here: try the next epochs too.
            let found = (rec_epoch..=self.epoch)
                .find_map(|e| self.beats.get(&(e, rec.wingbeat)).map(|w| (e, w)));
            if let Some((e, w)) = found {
                rec_epoch = e;
                let mut new = convert::wingbeat(w, 0, &self.frames);
                new.header = rec.header.clone();
                compare(&mut beats, &format!("wingbeat {}", rec.wingbeat), rec, &new);
            }
        }
        beats
    }
}

/// The step after which nothing recorded is left to compare.
fn last_recorded_step(run: &RecordedRun) -> u64 {
    let states = run.states.iter().map(|s| s.step).max().unwrap_or(0);
    let statuses = run
        .statuses
        .iter()
        .map(|s| s.applied_at_step)
        .max()
        .unwrap_or(0);
    let drives = run.drives.iter().map(|d| d.arrival_step).max().unwrap_or(0);
    states.max(statuses).max(drives)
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
    if let Some(hil) = &run.hil {
        return rerun_hil(run, hil);
    }
    let mut problems = Vec::new();
    let model = WingModel::new(run.params).map_err(BagError::RecordedModel)?;
    let mut engine = Engine::new(model, run.engine);
    let actions = actions(run, &mut problems);
    let controls_applied = actions.len();
    let mut actions = actions.into_iter().peekable();
    let mut observer = Observer::new(run);
    let divergences_recorded = recorded_divergences(run);
    let last_step = last_recorded_step(run);
    // At `--rate max` samples are ~1 ms of wall time apart, a few wingbeats.
    let extra_steps = 64 * u64::from(run.engine.steps_per_beat.max(4));

    loop {
        let idx = engine.step_index();
        observer.observe(&engine);
        apply_due(&mut engine, &mut actions, &mut observer, &mut problems);
        if idx >= last_step && (observer.beats_done() || idx >= last_step + extra_steps) {
            // The last wingbeats may complete after the last sample: go on (bounded) until the
            // rerun has produced the last recorded one.
            break;
        }
        let e = engine.step();
        observer.event(e);
    }
    let beats = observer.wingbeats();
    Ok(RerunReport {
        steps: engine.step_index(),
        controls_applied,
        divergences_recorded,
        divergences_rerun: observer.divergences,
        topics: vec![observer.states, observer.aero, observer.power, beats],
        problems,
    })
}

fn recorded_divergences(run: &RecordedRun) -> usize {
    run.statuses
        .iter()
        .filter(|s| s.source == "divergence")
        .count()
}

/// The rerun's sensor frames against the recorded ones, in order, byte for byte (the header
/// aside: its stamp is the wall clock outside lockstep).
struct SensorCheck<'a> {
    recorded: &'a [m::SensorFrame],
    made: usize,
    comparison: TopicComparison,
}

impl SensorCheck<'_> {
    fn check(&mut self, f: &crate::hil::SensorFrame) {
        if let Some(rec) = self.recorded.get(self.made) {
            let mut new = crate::hil::convert::sensor_msg(f, 0, &rec.header.frame_id);
            new.header = rec.header.clone();
            let what = format!("sensor frame {} (tick {})", self.made, f.tick);
            compare(&mut self.comparison, &what, rec, &new);
        }
        self.made += 1;
    }
}

/// What the rerun of a HIL run feeds the rig at a step, in the order the loop did.
enum HilInput {
    Frame(DriveRecord),
    Trip,
}

/// A HIL run: the recorded drive frames fed to a fresh rig at their steps (and the wall-clock
/// watchdog's trips replayed at theirs), its sensor frames compared byte for byte in order.
fn rerun_hil(run: &RecordedRun, hil: &RecordedHil) -> Result<RerunReport, BagError> {
    let mut problems = Vec::new();
    let model = WingModel::new(run.params).map_err(BagError::RecordedModel)?;
    let engine = Engine::with_drive(model, run.engine, hil.drive)
        .map_err(|e| BagError::RecordedHil(e.to_string()))?;
    let mut rig = Rig::new(engine, hil.config).map_err(|e| BagError::RecordedHil(e.to_string()))?;
    let actions = actions(run, &mut problems);
    let controls_applied = actions.len();
    let mut actions = actions.into_iter().peekable();
    let mut observer = Observer::new(run);
    let divergences_recorded = recorded_divergences(run);
    let last_step = last_recorded_step(run);
    let lockstep = hil.config.mode == Mode::Lockstep;

    // Frames and trips by (step, then the wall-clock time the loop stamped them with).
    let mut inputs: Vec<(u64, i64, HilInput)> = run
        .drives
        .iter()
        .map(|d| {
            let r = crate::hil::convert::drive_record(d);
            (r.step, r.arrival_ns, HilInput::Frame(r))
        })
        .collect();
    for st in &run.statuses {
        if st.source == "hil" && st.field == "watchdog" && !st.accepted {
            let t = &st.header.stamp;
            let ns = i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec);
            inputs.push((st.applied_at_step, ns, HilInput::Trip));
        }
    }
    inputs.sort_by_key(|(step, ns, _)| (*step, *ns));
    let mut inputs = inputs.into_iter().peekable();

    let mut sensors = SensorCheck {
        recorded: &run.sensors,
        made: 0,
        comparison: TopicComparison::new("flapwing_msgs/SensorFrame", run.sensors.len()),
    };

    loop {
        observer.observe(rig.engine());
        if apply_due(rig.engine_mut(), &mut actions, &mut observer, &mut problems) {
            rig.sync_limits();
        }
        let idx = rig.engine().step_index();
        while inputs.peek().is_some_and(|(s, _, _)| *s <= idx) {
            let Some((s, _, input)) = inputs.next() else {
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
                        sensors.check(&reply);
                    }
                }
            }
            // A lockstep frame has stepped a tick: what is due at the new step comes first.
            if rig.engine().step_index() != idx {
                break;
            }
        }
        if rig.engine().step_index() != idx {
            continue;
        }
        let done = inputs.peek().is_none() && idx >= last_step;
        if lockstep {
            if done {
                break;
            }
            if inputs.peek().is_none() {
                problems.push(format!(
                    "lockstep: controls recorded after step {idx} but no frame to get there"
                ));
                break;
            }
            let next = inputs.peek().map(|(s, _, _)| *s).unwrap_or(idx);
            problems.push(format!(
                "lockstep: the wing waits at step {idx} but the next recorded frame is at step {next}"
            ));
            break;
        }
        if done
            && (sensors.made >= run.sensors.len()
                || idx >= last_step + 64 * u64::from(rig.engine().steps_per_tick()))
        {
            break;
        }
        let (frame, e, _) = rig.advance();
        observer.unfitted(e, rig.engine());
        if let Some(f) = frame {
            sensors.check(&f);
        }
    }
    if sensors.made != run.sensors.len() {
        problems.push(format!(
            "the rerun made {} sensor frames, the recording holds {}",
            sensors.made,
            run.sensors.len()
        ));
    }
    let beats = observer.wingbeats();
    Ok(RerunReport {
        steps: rig.engine().step_index(),
        controls_applied,
        divergences_recorded,
        divergences_rerun: observer.divergences,
        topics: vec![
            observer.states,
            observer.aero,
            observer.power,
            beats,
            sensors.comparison,
        ],
        problems,
    })
}
