//! `replay --to-node` without holding the recording: a first read takes the controls (the
//! statuses the rerun acts on, the parameter events), the metadata, what is damaged, and what
//! the rerun must know of the outputs and the drive frames before it starts (where they end,
//! and whether they are in the order a node records them); a second read hands the outputs to
//! the comparison as the engine reaches them, and a third, alongside it, a HIL run's drive
//! frames to the rig as it reaches their steps. In flight are only the messages read past on
//! the way to the next one wanted (a sample's three come together; a wingbeat summary with the
//! sample after it; the next drive frame), so memory does not grow with the recording's length.
//!
//! The matching rules are those of [`RecordedRun`] exactly (the report is the same): states in
//! step order, aero and power paired with them by stamp (merged, both in stamp order) or by
//! order; drive frames in (arrival step, arrival time) order. A recording whose states are out
//! of step order, whose stamps are out of order so that the pairing cannot be told without them
//! all, or whose drive frames are out of that order, is read into memory as before (with a
//! warning); a node never records one.

use super::drives::{self, Drives};
use super::outputs::{Counts, Outputs, Sample};
use super::{Facts, RecordedRun, RerunReport, Timed, before, decode, end_of_comparison};
use super::{read_metadata, rerun, rerun_with};
use crate::bag::BagError;
use crate::bag::messages::ReadOptions;
use crate::bag::parts::{Parts, PartsMessages, Recording};
use crate::hil::runtime::DriveRecord;
use crate::msgs as m;
use serde::de::DeserializeOwned;
use std::cmp::Ordering;
use std::collections::VecDeque;

/// A node recording read for a rerun: its controls, with its outputs left in the file.
pub struct StreamedRun {
    /// The controls (only the statuses the rerun acts on), the metadata and what the read found
    /// damaged; the lists of outputs and of drive frames are empty.
    pub run: RecordedRun,
    facts: Facts,
    options: ReadOptions,
    cutoff: Option<u64>,
    plan: Plan,
}

/// How the aero or power messages are paired with the states ([`super::outputs`]'s `pair`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pairing {
    ByStamp,
    ByOrder,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Plan {
    Stream {
        aero: Pairing,
        power: Pairing,
        /// Damaged chunks were skipped: an aero or power message without a state is left out.
        retain: bool,
        /// Messages of each [`Kind`] logged before the cutoff.
        totals: [usize; KINDS],
        /// Drive frames logged before the cutoff.
        drives: usize,
    },
    /// Why the outputs are read into memory.
    Memory(String),
}

/// The outputs compared, as they are read.
#[derive(Debug, Clone, Copy)]
enum Kind {
    State,
    Aero,
    Power,
    Wingbeat,
    Sensor,
}
const KINDS: usize = 5;

fn kind(schema: &str) -> Option<Kind> {
    Some(match schema {
        "flapwing_msgs/msg/WingState" => Kind::State,
        "flapwing_msgs/msg/WingAero" => Kind::Aero,
        "flapwing_msgs/msg/WingPower" => Kind::Power,
        "flapwing_msgs/msg/WingbeatSummary" => Kind::Wingbeat,
        "flapwing_msgs/msg/SensorFrame" => Kind::Sensor,
        _ => return None,
    })
}

type Stamp = (i32, u32);

fn stamp(h: &m::Header) -> Stamp {
    (h.stamp.sec, h.stamp.nanosec)
}

/// The order of one topic's header stamps, as read.
#[derive(Debug, Clone, Copy, Default)]
struct Stamps {
    last: Option<Stamp>,
    repeats: bool,
    unsorted: bool,
}

impl Stamps {
    fn push(&mut self, h: &m::Header) {
        let s = stamp(h);
        match self.last.map(|l| s.cmp(&l)) {
            Some(Ordering::Less) => self.unsorted = true,
            Some(Ordering::Equal) => self.repeats = true,
            _ => {}
        }
        self.last = Some(s);
    }

    /// Whether every stamp is different: known if they are in order or one repeats at once.
    fn unique(&self) -> Option<bool> {
        if self.repeats {
            Some(false)
        } else if self.unsorted {
            None
        } else {
            Some(true)
        }
    }
}

/// What one read learns of the outputs logged before the cutoff.
#[derive(Debug, Clone, Default)]
struct Stats {
    totals: [usize; KINDS],
    last_state_step: Option<u64>,
    steps_unsorted: bool,
    state_stamps: Stamps,
    aero_stamps: Stamps,
    power_stamps: Stamps,
    last_wingbeat: Option<u64>,
    last_status_step: u64,
    divergences: usize,
    drives: usize,
    /// The feeding order's key of the last drive frame, and whether one came before a frame
    /// it must follow.
    last_drive: Option<(u64, i64)>,
    drives_unsorted: bool,
    last_drive_step: u64,
}

impl Stats {
    fn state(&mut self, s: &m::WingState) {
        if self.last_state_step.is_some_and(|l| s.step < l) {
            self.steps_unsorted = true;
        }
        self.last_state_step = Some(self.last_state_step.map_or(s.step, |l| l.max(s.step)));
        self.state_stamps.push(&s.header);
    }

    fn status(&mut self, st: &m::CommandStatus) {
        self.last_status_step = self.last_status_step.max(st.applied_at_step);
        self.divergences += (st.source == "divergence") as usize;
    }

    fn drive(&mut self, d: &m::DriveSample) {
        let key = drives::key(&crate::hil::convert::drive_record(d));
        self.drives_unsorted |= self.last_drive.is_some_and(|l| key < l);
        self.last_drive = Some(key);
        self.last_drive_step = self.last_drive_step.max(d.arrival_step);
        self.drives += 1;
    }

    fn facts(&self) -> Facts {
        Facts {
            last_state_step: self.last_state_step.unwrap_or(0),
            last_status_step: self.last_status_step,
            divergences: self.divergences,
            last_wingbeat: self.last_wingbeat,
            sensors: self.totals[Kind::Sensor as usize],
            last_drive_step: self.last_drive_step,
        }
    }

    /// How the comparison can read the outputs; `retain`: damaged chunks were skipped.
    fn plan(&self, retain: bool) -> Plan {
        if self.steps_unsorted {
            return Plan::Memory("its states are not in step order".into());
        }
        if self.drives_unsorted {
            return Plan::Memory(
                "its drive frames are not in order of their arrival step and time".into(),
            );
        }
        let states = self.state_stamps.unique();
        let pairing = |others: &Stamps| match (states, others.unique()) {
            (Some(true), Some(true)) => Some(Pairing::ByStamp),
            // Skipped chunks leave out the messages without a state, repeats perhaps with them.
            _ if retain => None,
            (Some(false), _) | (_, Some(false)) => Some(Pairing::ByOrder),
            _ => None,
        };
        match (pairing(&self.aero_stamps), pairing(&self.power_stamps)) {
            (Some(aero), Some(power)) => Plan::Stream {
                aero,
                power,
                retain,
                totals: self.totals,
                drives: self.drives,
            },
            _ => Plan::Memory(
                "the header stamps of its states, aero or power messages are out of order".into(),
            ),
        }
    }
}

/// Whether the rerun acts on a status (the others count only, in [`Facts`]).
fn acted_on(st: &m::CommandStatus) -> bool {
    matches!(
        (st.source.as_str(), st.accepted),
        ("command", true) | ("parameter", true) | ("reset", _)
    ) || (st.source == "hil" && st.field == "watchdog" && !st.accepted)
}

/// One read of the whole recording, every message decoded (as [`RecordedRun::from_bag`] does,
/// so that the same message is the first that fails).
#[derive(Default)]
struct Scan {
    stats: Stats,
    statuses: Timed<m::CommandStatus>,
    events: Timed<m::ParameterEvent>,
}

/// Reads the recording through: the stats of what is logged before `cutoff`, and (`keep`) the
/// controls with their log times. The damage found stays in `run`.
fn scan(
    bag: &Parts,
    options: ReadOptions,
    cutoff: Option<u64>,
    keep: bool,
    run: &mut RecordedRun,
) -> Result<Scan, BagError> {
    let mut s = Scan::default();
    let mut read = bag.read(options);
    for msg in &mut read {
        let msg = msg?;
        let (topic, seq, data, t) = (msg.topic(), msg.sequence, &msg.data[..], msg.log_time);
        let counted = cutoff.is_none_or(|c| t < c);
        let schema = msg.channel.schema_name();
        if counted && let Some(k) = kind(schema) {
            s.stats.totals[k as usize] += 1;
        }
        match schema {
            "flapwing_msgs/msg/CommandStatus" => {
                let st: m::CommandStatus = decode(topic, seq, data)?;
                if counted {
                    s.stats.status(&st);
                }
                if keep && acted_on(&st) {
                    s.statuses.push((t, st));
                }
            }
            "rcl_interfaces/msg/ParameterEvent" => {
                let e: m::ParameterEvent = decode(topic, seq, data)?;
                if keep {
                    s.events.push((t, e));
                }
            }
            "flapwing_msgs/msg/DriveSample" => {
                let d: m::DriveSample = decode(topic, seq, data)?;
                if counted {
                    s.stats.drive(&d);
                }
            }
            "flapwing_msgs/msg/WingState" => {
                let st: m::WingState = decode(topic, seq, data)?;
                if counted {
                    s.stats.state(&st);
                }
            }
            "flapwing_msgs/msg/WingAero" => {
                let a: m::WingAero = decode(topic, seq, data)?;
                if counted {
                    s.stats.aero_stamps.push(&a.header);
                }
            }
            "flapwing_msgs/msg/WingPower" => {
                let p: m::WingPower = decode(topic, seq, data)?;
                if counted {
                    s.stats.power_stamps.push(&p.header);
                }
            }
            "flapwing_msgs/msg/WingbeatSummary" => {
                let w: m::WingbeatSummary = decode(topic, seq, data)?;
                if counted {
                    s.stats.last_wingbeat = Some(w.wingbeat);
                }
            }
            "flapwing_msgs/msg/SensorFrame" => {
                decode::<m::SensorFrame>(topic, seq, data)?;
            }
            _ => {}
        }
    }
    run.data_section = read.data_section()?;
    run.skipped = read.skipped();
    run.lost = read.lost().cloned();
    Ok(s)
}

impl StreamedRun {
    /// Reads a recording made by `flapwing node --record` as [`RecordedRun::from_bag`] does
    /// (the same errors, damage and end of the comparison), keeping its controls only. With a
    /// cutoff (skipped damage, a part left out) the recording is read once more, for what its
    /// outputs before the cutoff are.
    pub fn from_bag(recording: &impl Recording, options: ReadOptions) -> Result<Self, BagError> {
        let parts = recording.parts();
        let bag = &parts;
        let mut run = RecordedRun::default();
        let first = scan(bag, options, None, true, &mut run)?;
        let cutoff = end_of_comparison(bag, &mut run);
        let stats = match cutoff {
            None => first.stats,
            Some(c) => scan(bag, options, Some(c), false, &mut RecordedRun::default())?.stats,
        };
        run.statuses = before(first.statuses, cutoff);
        run.parameter_events = before(first.events, cutoff);
        read_metadata(bag, &mut run)?;
        let plan = stats.plan(!run.skipped.is_empty());
        if let Plan::Memory(why) = &plan {
            log::warn!(
                "{}: {why}; the rerun reads its outputs into memory",
                bag.path().display()
            );
        }
        Ok(Self {
            run,
            facts: stats.facts(),
            options,
            cutoff,
            plan,
        })
    }

    /// Why the rerun reads the outputs into memory (a recording out of the node's order), if
    /// it does.
    pub fn in_memory(&self) -> Option<&str> {
        match &self.plan {
            Plan::Memory(why) => Some(why),
            Plan::Stream { .. } => None,
        }
    }

    /// The rerun (`recording` is the one this was read from), its outputs read a second time as
    /// the engine reaches them.
    pub fn rerun(&self, recording: &impl Recording) -> Result<RerunReport, BagError> {
        let Plan::Stream {
            aero,
            power,
            retain,
            totals,
            drives,
        } = self.plan
        else {
            return rerun(&RecordedRun::from_bag(recording, self.options)?);
        };
        let parts = recording.parts();
        let mut outputs = FileOutputs {
            demux: Demux {
                read: parts.read(self.options),
                cutoff: self.cutoff,
                queues: Default::default(),
                left: totals,
            },
            aero: Partner::new(Kind::Aero, aero, retain, |a: &m::WingAero| &a.header),
            power: Partner::new(Kind::Power, power, retain, |p: &m::WingPower| &p.header),
            next: None,
            counts: Counts::default(),
        };
        let mut drives = FileDrives {
            read: parts.read(self.options),
            cutoff: self.cutoff,
            next: None,
            left: drives,
        };
        rerun_with(&self.run, &self.facts, &mut outputs, &mut drives)
    }
}

/// An output message as read, decoded when it is wanted.
struct Raw<'p> {
    topic: &'p str,
    sequence: u32,
    data: Vec<u8>,
}

impl Raw<'_> {
    fn decode<M: DeserializeOwned>(&self) -> Result<M, BagError> {
        decode(self.topic, self.sequence, &self.data)
    }
}

/// The recording's outputs before the cutoff, one queue of each kind: taking one of a kind
/// reads on to it, keeping the others read past.
struct Demux<'p> {
    read: PartsMessages<'p>,
    cutoff: Option<u64>,
    queues: [VecDeque<Raw<'p>>; KINDS],
    /// Messages of each kind not read yet (none left: no need to read on for one).
    left: [usize; KINDS],
}

impl<'p> Demux<'p> {
    /// The next message of kind `k`: one read already, or (`wait`) the next one at all.
    fn take(&mut self, k: Kind, wait: bool) -> Result<Option<Raw<'p>>, BagError> {
        let k = k as usize;
        loop {
            if let Some(r) = self.queues[k].pop_front() {
                return Ok(Some(r));
            }
            if !wait || self.left[k] == 0 {
                return Ok(None);
            }
            let Some(msg) = self.read.next() else {
                return Ok(None);
            };
            let msg = msg?;
            if self.cutoff.is_some_and(|c| msg.log_time >= c) {
                continue;
            }
            let channel = msg.channel;
            let Some(j) = kind(channel.schema_name()) else {
                continue;
            };
            let j = j as usize;
            self.left[j] = self.left[j].saturating_sub(1);
            self.queues[j].push_back(Raw {
                topic: &channel.topic,
                sequence: msg.sequence,
                data: msg.data,
            });
        }
    }

    /// [`Self::take`], decoded.
    fn take_decoded<M: DeserializeOwned>(
        &mut self,
        k: Kind,
        wait: bool,
    ) -> Result<Option<M>, BagError> {
        self.take(k, wait)?.map(|r| r.decode()).transpose()
    }
}

/// The aero or power messages, paired with the states as they come.
struct Partner<M> {
    kind: Kind,
    pairing: Pairing,
    retain: bool,
    header: fn(&M) -> &m::Header,
    /// By stamp: the next message, read and not yet paired.
    head: Option<M>,
    /// The messages counted as recorded.
    count: usize,
}

impl<M: DeserializeOwned> Partner<M> {
    fn new(kind: Kind, pairing: Pairing, retain: bool, header: fn(&M) -> &m::Header) -> Self {
        Self {
            kind,
            pairing,
            retain,
            header,
            head: None,
            count: 0,
        }
    }

    /// Counted if never paired: by order always, by stamp unless skipped damage leaves it out.
    fn unpaired(&self) -> usize {
        (self.pairing == Pairing::ByOrder || !self.retain) as usize
    }

    /// The message paired with `state` (the next state in recorded order).
    fn of(&mut self, demux: &mut Demux, state: &m::WingState) -> Result<Option<M>, BagError> {
        if self.pairing == Pairing::ByOrder {
            let m = demux
                .take(self.kind, true)?
                .map(|r| r.decode())
                .transpose()?;
            self.count += m.is_some() as usize;
            return Ok(m);
        }
        // Both in stamp order, each stamp once: one before the state's has no state.
        loop {
            if self.head.is_none() {
                self.head = demux
                    .take(self.kind, true)?
                    .map(|r| r.decode())
                    .transpose()?;
            }
            let Some(h) = &self.head else {
                return Ok(None);
            };
            match stamp((self.header)(h)).cmp(&stamp(&state.header)) {
                Ordering::Less => {
                    self.head = None;
                    self.count += self.unpaired();
                }
                Ordering::Equal => {
                    self.count += 1;
                    return Ok(self.head.take());
                }
                Ordering::Greater => return Ok(None),
            }
        }
    }

    /// Counts what is left after the last state.
    fn drain(&mut self, demux: &mut Demux) -> Result<(), BagError> {
        let unpaired = self.unpaired();
        if self.head.take().is_some() {
            self.count += unpaired;
        }
        while demux.take(self.kind, true)?.is_some() {
            self.count += unpaired;
        }
        Ok(())
    }
}

/// The outputs as the second read of the file gives them.
struct FileOutputs<'p> {
    demux: Demux<'p>,
    aero: Partner<m::WingAero>,
    power: Partner<m::WingPower>,
    /// The next sample, read ahead of its step.
    next: Option<Sample>,
    counts: Counts,
}

impl FileOutputs<'_> {
    fn fill(&mut self) -> Result<(), BagError> {
        if self.next.is_some() {
            return Ok(());
        }
        let Some(raw) = self.demux.take(Kind::State, true)? else {
            return Ok(());
        };
        let state: m::WingState = raw.decode()?;
        self.counts.states += 1;
        let aero = self.aero.of(&mut self.demux, &state)?;
        let power = self.power.of(&mut self.demux, &state)?;
        self.next = Some(Sample { state, aero, power });
        Ok(())
    }
}

impl Outputs for FileOutputs<'_> {
    fn next_step(&mut self) -> Result<Option<u64>, BagError> {
        self.fill()?;
        Ok(self.next.as_ref().map(|s| s.state.step))
    }

    fn take_sample(&mut self) -> Result<Option<Sample>, BagError> {
        self.fill()?;
        Ok(self.next.take())
    }

    fn wingbeat(&mut self, wait: bool) -> Result<Option<m::WingbeatSummary>, BagError> {
        let w = self.demux.take_decoded(Kind::Wingbeat, wait)?;
        self.counts.wingbeats += w.is_some() as usize;
        Ok(w)
    }

    fn sensor(&mut self) -> Result<Option<m::SensorFrame>, BagError> {
        let s = self.demux.take_decoded(Kind::Sensor, true)?;
        self.counts.sensors += s.is_some() as usize;
        Ok(s)
    }

    fn counts(&mut self) -> Result<Counts, BagError> {
        while self.take_sample()?.is_some() {}
        self.aero.drain(&mut self.demux)?;
        self.power.drain(&mut self.demux)?;
        while self.wingbeat(true)?.is_some() {}
        while self.sensor()?.is_some() {}
        Ok(Counts {
            aero: self.aero.count,
            power: self.power.count,
            ..self.counts
        })
    }
}

/// A HIL run's drive frames before the cutoff, read from the file as the rig takes them (in
/// recorded order, which [`Stats`] found to be the feeding order).
struct FileDrives<'p> {
    read: PartsMessages<'p>,
    cutoff: Option<u64>,
    /// The next frame, read ahead of its step.
    next: Option<DriveRecord>,
    /// Frames not read yet.
    left: usize,
}

impl FileDrives<'_> {
    fn fill(&mut self) -> Result<(), BagError> {
        while self.next.is_none() && self.left > 0 {
            let Some(msg) = self.read.next() else {
                return Ok(());
            };
            let msg = msg?;
            if self.cutoff.is_some_and(|c| msg.log_time >= c)
                || msg.channel.schema_name() != "flapwing_msgs/msg/DriveSample"
            {
                continue;
            }
            let d: m::DriveSample = decode(msg.topic(), msg.sequence, &msg.data)?;
            self.left -= 1;
            self.next = Some(crate::hil::convert::drive_record(&d));
        }
        Ok(())
    }
}

impl Drives for FileDrives<'_> {
    fn peek(&mut self) -> Result<Option<(u64, i64)>, BagError> {
        self.fill()?;
        Ok(self.next.as_ref().map(drives::key))
    }

    fn take(&mut self) -> Result<Option<DriveRecord>, BagError> {
        self.fill()?;
        Ok(self.next.take())
    }
}
