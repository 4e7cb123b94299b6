//! The recorded wingbeat summaries against the rerun's, by (reset epoch, wingbeat index), as
//! they come: each recorded one, in order, is compared as soon as its counterpart is known, and
//! a rerun wingbeat is kept only while a recorded one still to come may be its counterpart.
//!
//! The rule (docs/model.md §16): a drop in the recorded index means a reset; the counterpart of
//! a recorded wingbeat is the rerun's of the same index in the first epoch, from the recorded
//! one's on, that has it (resets with no wingbeat in between leave no trace in the recording).

use super::outputs::Outputs;
use super::{TopicComparison, compare};
use crate::bag::BagError;
use crate::msgs as m;
use crate::msgs::convert::{self, Frames};
use crate::realtime::WingbeatSummary;
use std::collections::BTreeMap;

pub(super) struct Wingbeats {
    frames: Frames,
    comparison: TopicComparison,
    /// Rerun wingbeats by (epoch, index) that a recorded one still to come may match.
    made: BTreeMap<(u64, u64), WingbeatSummary>,
    /// The recorded wingbeat waiting for its counterpart, and the epochs below which it has none.
    pending: Option<m::WingbeatSummary>,
    searched_below: u64,
    /// The epoch and index of the last recorded wingbeat compared or passed.
    rec_epoch: u64,
    rec_last: Option<u64>,
}

impl Wingbeats {
    pub fn new(frames: Frames) -> Self {
        Self {
            frames,
            comparison: TopicComparison::new("flapwing_msgs/WingbeatSummary", 0),
            made: BTreeMap::new(),
            pending: None,
            searched_below: 0,
            rec_epoch: 0,
            rec_last: None,
        }
    }

    /// The rerun made `w` in `epoch`.
    pub fn made(&mut self, epoch: u64, w: WingbeatSummary) {
        self.made.insert((epoch, w.wingbeat), w);
    }

    /// Compares the recorded wingbeats whose counterparts are known, the rerun being in
    /// `epoch`; `end`: the rerun is over, every recorded one is read and settled (one without a
    /// counterpart is not compared).
    pub fn compare(
        &mut self,
        outputs: &mut dyn Outputs,
        epoch: u64,
        end: bool,
    ) -> Result<(), BagError> {
        loop {
            if self.pending.is_none() {
                self.pending = outputs.wingbeat(end)?;
                self.searched_below = 0;
            }
            let Some(rec) = &self.pending else {
                return Ok(());
            };
            let k = rec.wingbeat;
            let r = if self.rec_last.is_some_and(|l| k <= l) {
                self.rec_epoch + 1
            } else {
                self.rec_epoch
            };
            // Epochs before the rerun's are complete: one without the index never gets it.
            let found =
                (r.max(self.searched_below)..=epoch).find(|e| self.made.contains_key(&(*e, k)));
            match found {
                Some(e) => {
                    if let Some(w) = self.made.get(&(e, k)) {
                        let mut new = convert::wingbeat(w, 0, &self.frames);
                        new.header = rec.header.clone();
                        compare(&mut self.comparison, &format!("wingbeat {k}"), rec, &new);
                    }
                    self.rec_epoch = e;
                }
                None if end => self.rec_epoch = r,
                None => {
                    self.searched_below = epoch.max(r);
                    return Ok(());
                }
            }
            self.rec_last = Some(k);
            self.pending = None;
            // What a later recorded wingbeat can match is after this one.
            let from = match k.checked_add(1) {
                Some(next) => (self.rec_epoch, next),
                None => (self.rec_epoch + 1, 0),
            };
            self.made = self.made.split_off(&from);
        }
    }

    /// The comparison, `recorded` wingbeats in the recording.
    pub fn into_comparison(mut self, recorded: usize) -> TopicComparison {
        self.comparison.recorded = recorded;
        self.comparison
    }
}

#[cfg(test)]
mod tests {
    use super::super::outputs::{Counts, Sample};
    use super::*;
    use crate::model::{WingModel, WingParameters};
    use crate::realtime::{Engine, EngineConfig, StepEvent};
    use proptest::prelude::*;
    use std::collections::HashMap;

    /// The recorded wingbeats, of which the first `available` have been read.
    struct Recorded {
        beats: Vec<m::WingbeatSummary>,
        taken: usize,
        available: usize,
    }

    impl Outputs for Recorded {
        fn next_step(&mut self) -> Result<Option<u64>, BagError> {
            Ok(None)
        }
        fn take_sample(&mut self) -> Result<Option<Sample>, BagError> {
            Ok(None)
        }
        fn wingbeat(&mut self, wait: bool) -> Result<Option<m::WingbeatSummary>, BagError> {
            if !wait && self.taken >= self.available {
                return Ok(None);
            }
            let w = self.beats.get(self.taken).cloned();
            self.taken += w.is_some() as usize;
            Ok(w)
        }
        fn sensor(&mut self) -> Result<Option<m::SensorFrame>, BagError> {
            Ok(None)
        }
        fn counts(&mut self) -> Result<Counts, BagError> {
            Ok(Counts::default())
        }
    }

    fn one_wingbeat() -> WingbeatSummary {
        let mut engine = Engine::new(
            WingModel::new(WingParameters::default()).expect("model"),
            EngineConfig::default(),
        );
        loop {
            if let StepEvent::Wingbeat(w) = engine.step() {
                return w;
            }
        }
    }

    /// The rule over the whole lists, as the rerun applied it before it read as it goes.
    fn over_whole_lists(
        made: &[(u64, WingbeatSummary)],
        recorded: &[m::WingbeatSummary],
        frames: &Frames,
    ) -> TopicComparison {
        let beats: HashMap<(u64, u64), &WingbeatSummary> =
            made.iter().map(|(e, w)| ((*e, w.wingbeat), w)).collect();
        let last_epoch = made.last().map_or(0, |(e, _)| *e);
        let mut c = TopicComparison::new("flapwing_msgs/WingbeatSummary", recorded.len());
        let (mut rec_epoch, mut last_index) = (0u64, None::<u64>);
        for rec in recorded {
            if last_index.is_some_and(|l| rec.wingbeat <= l) {
                rec_epoch += 1;
            }
            last_index = Some(rec.wingbeat);
            let found = (rec_epoch..=last_epoch)
                .find_map(|e| beats.get(&(e, rec.wingbeat)).map(|w| (e, w)));
            if let Some((e, w)) = found {
                rec_epoch = e;
                let mut new = convert::wingbeat(w, 0, frames);
                new.header = rec.header.clone();
                compare(&mut c, &format!("wingbeat {}", rec.wingbeat), rec, &new);
            }
        }
        c
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        /// Rerun wingbeats in epochs (a step up of the index, or a reset), recorded ones taken
        /// from them with some left out, some changed and some made up, read at any pace: the
        /// same comparison as over the whole lists.
        #[test]
        fn matching_as_they_come_is_matching_over_the_whole_lists(
            ops in proptest::collection::vec((0u8..10, 0u64..4, 0u8..10, 0usize..3), 0..120),
        ) {
            let base = one_wingbeat();
            let frames = Frames::new("flapwing");
            let mut made = Vec::new();
            let mut recorded = Vec::new();
            // When each rerun wingbeat is made, how many recorded ones have been read.
            let mut read_at = Vec::new();
            let (mut epoch, mut next) = (0u64, 0u64);
            for (op, jump, fate, lag) in ops {
                if op == 0 {
                    epoch += 1;
                    next = 0;
                    continue;
                }
                let mut w = base;
                w.wingbeat = next + if op == 1 { jump } else { 0 };
                next = w.wingbeat + 1;
                w.lift_to_weight = (epoch * 1000 + w.wingbeat) as f64;
                let mut rec = convert::wingbeat(&w, 7, &frames);
                match fate {
                    0 => {}
                    1 => rec.lift_to_weight += 0.5,
                    2 => rec.wingbeat += jump,
                    _ => recorded.push(rec.clone()),
                }
                if fate != 0 {
                    recorded.push(rec);
                }
                made.push((epoch, w));
                read_at.push(recorded.len().saturating_sub(lag));
            }
            let want = over_whole_lists(&made, &recorded, &frames);

            let mut beats = Wingbeats::new(frames.clone());
            let mut outputs = Recorded { beats: recorded.clone(), taken: 0, available: 0 };
            let mut epoch_now = 0;
            for ((e, w), avail) in made.into_iter().zip(read_at) {
                outputs.available = outputs.available.max(avail);
                epoch_now = e;
                beats.made(e, w);
                beats.compare(&mut outputs, e, false).expect("compare");
            }
            beats.compare(&mut outputs, epoch_now, true).expect("compare");
            let got = beats.into_comparison(recorded.len());
            prop_assert_eq!(got, want);
        }
    }
}
