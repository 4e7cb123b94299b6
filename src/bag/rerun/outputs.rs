//! The recorded outputs as the rerun meets them: the samples in step order (each state with the
//! aero and power message of the same sample), the wingbeat summaries and the sensor frames in
//! recorded order. [`Memory`] gives them from a [`RecordedRun`]'s lists; the file read as the
//! rerun goes gives them in [`super::stream`].

use super::RecordedRun;
use crate::bag::BagError;
use crate::msgs as m;
use std::collections::{BTreeMap, HashMap, HashSet};

/// One recorded sample: a state and the aero and power messages paired with it.
pub(super) struct Sample {
    pub state: m::WingState,
    pub aero: Option<m::WingAero>,
    pub power: Option<m::WingPower>,
}

/// The recorded messages of each kind the comparison counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Counts {
    pub states: usize,
    pub aero: usize,
    pub power: usize,
    pub wingbeats: usize,
    pub sensors: usize,
}

pub(super) trait Outputs {
    /// The step of the next sample (in step order), None after the last.
    fn next_step(&mut self) -> Result<Option<u64>, BagError>;
    /// Takes the next sample.
    fn take_sample(&mut self) -> Result<Option<Sample>, BagError>;
    /// Takes the next recorded wingbeat summary: one at hand, or (`wait`) the next one at all.
    fn wingbeat(&mut self, wait: bool) -> Result<Option<m::WingbeatSummary>, BagError>;
    /// Takes the next recorded sensor frame.
    fn sensor(&mut self) -> Result<Option<m::SensorFrame>, BagError>;
    /// The counts of the whole recording (what is left read to the end, uncompared).
    fn counts(&mut self) -> Result<Counts, BagError>;
}

/// A [`RecordedRun`]'s outputs.
pub(super) struct Memory<'a> {
    run: &'a RecordedRun,
    /// The states' indexes in step order (equal steps in recorded order).
    order: Vec<usize>,
    at: usize,
    aero_of: Vec<Option<usize>>,
    power_of: Vec<Option<usize>>,
    beats: usize,
    sensors: usize,
}

impl<'a> Memory<'a> {
    pub fn new(run: &'a RecordedRun) -> Self {
        let mut by_step: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
        for (i, s) in run.states.iter().enumerate() {
            by_step.entry(s.step).or_default().push(i);
        }
        Self {
            run,
            order: by_step.into_values().flatten().collect(),
            at: 0,
            aero_of: pair(&run.states, &run.aero, |a| &a.header),
            power_of: pair(&run.states, &run.power, |p| &p.header),
            beats: 0,
            sensors: 0,
        }
    }
}

impl Outputs for Memory<'_> {
    fn next_step(&mut self) -> Result<Option<u64>, BagError> {
        Ok(self.order.get(self.at).map(|&i| self.run.states[i].step))
    }

    fn take_sample(&mut self) -> Result<Option<Sample>, BagError> {
        let Some(&i) = self.order.get(self.at) else {
            return Ok(None);
        };
        self.at += 1;
        let run = self.run;
        Ok(Some(Sample {
            state: run.states[i].clone(),
            aero: self.aero_of[i].and_then(|k| run.aero.get(k)).cloned(),
            power: self.power_of[i].and_then(|k| run.power.get(k)).cloned(),
        }))
    }

    fn wingbeat(&mut self, _wait: bool) -> Result<Option<m::WingbeatSummary>, BagError> {
        let w = self.run.wingbeats.get(self.beats).cloned();
        self.beats += w.is_some() as usize;
        Ok(w)
    }

    fn sensor(&mut self) -> Result<Option<m::SensorFrame>, BagError> {
        let s = self.run.sensors.get(self.sensors).cloned();
        self.sensors += s.is_some() as usize;
        Ok(s)
    }

    fn counts(&mut self) -> Result<Counts, BagError> {
        let run = self.run;
        Ok(Counts {
            states: run.states.len(),
            aero: run.aero.len(),
            power: run.power.len(),
            wingbeats: run.wingbeats.len(),
            sensors: run.sensors.len(),
        })
    }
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
        .collect::<HashSet<_>>()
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
