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
