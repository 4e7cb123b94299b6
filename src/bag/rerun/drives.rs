//! What the rerun of a HIL run feeds the rig, in the order the loop took it: the recorded drive
//! frames by (arrival step, arrival time), a stable order, and the wall-clock watchdog's trips
//! merged in at theirs (a trip after the frames stamped alike). [`Held`] gives the frames from a
//! [`super::RecordedRun`]'s list; the file read as the rig goes gives them in [`super::stream`].

use crate::bag::BagError;
use crate::hil::runtime::DriveRecord;
use crate::msgs as m;

/// The order the frames are fed in.
pub(super) fn key(r: &DriveRecord) -> (u64, i64) {
    (r.step, r.arrival_ns)
}

/// The recorded drive frames in feeding order.
pub(super) trait Drives {
    /// The (step, arrival time) of the next frame, None after the last.
    fn peek(&mut self) -> Result<Option<(u64, i64)>, BagError>;
    /// Takes the next frame.
    fn take(&mut self) -> Result<Option<DriveRecord>, BagError>;
}

/// The frames of a list, sorted (stable: frames alike stay in recorded order).
pub(super) struct Held {
    records: std::iter::Peekable<std::vec::IntoIter<DriveRecord>>,
}

impl Held {
    pub fn new(drives: &[m::DriveSample]) -> Self {
        let mut records: Vec<DriveRecord> = drives
            .iter()
            .map(crate::hil::convert::drive_record)
            .collect();
        records.sort_by_key(key);
        Self {
            records: records.into_iter().peekable(),
        }
    }
}

impl Drives for Held {
    fn peek(&mut self) -> Result<Option<(u64, i64)>, BagError> {
        Ok(self.records.peek().map(key))
    }

    fn take(&mut self) -> Result<Option<DriveRecord>, BagError> {
        Ok(self.records.next())
    }
}

/// One thing the rig is fed.
pub(super) enum HilInput {
    Frame(DriveRecord),
    Trip,
}

/// The drive frames and the recorded trips, merged.
pub(super) struct Inputs<'d> {
    drives: &'d mut dyn Drives,
    trips: std::iter::Peekable<std::vec::IntoIter<(u64, i64)>>,
}

impl<'d> Inputs<'d> {
    /// `statuses`: the recorded ones; a rejected `hil` `watchdog` status is a trip at its step.
    pub fn new(drives: &'d mut dyn Drives, statuses: &[m::CommandStatus]) -> Self {
        let mut trips: Vec<(u64, i64)> = statuses
            .iter()
            .filter(|st| st.source == "hil" && st.field == "watchdog" && !st.accepted)
            .map(|st| {
                let t = &st.header.stamp;
                let ns = i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec);
                (st.applied_at_step, ns)
            })
            .collect();
        trips.sort();
        Self {
            drives,
            trips: trips.into_iter().peekable(),
        }
    }

    /// Whether the next input is a frame (at a tie with a trip, the frame: it was recorded
    /// first of the two).
    fn frame_first(&mut self) -> Result<Option<bool>, BagError> {
        Ok(match (self.drives.peek()?, self.trips.peek()) {
            (Some(d), Some(t)) => Some(d <= *t),
            (Some(_), None) => Some(true),
            (None, Some(_)) => Some(false),
            (None, None) => None,
        })
    }

    /// The step of the next input, None after the last.
    pub fn peek_step(&mut self) -> Result<Option<u64>, BagError> {
        Ok(match self.frame_first()? {
            Some(true) => self.drives.peek()?.map(|(s, _)| s),
            Some(false) => self.trips.peek().map(|(s, _)| *s),
            None => None,
        })
    }

    /// Takes the next input, with its step.
    pub fn take(&mut self) -> Result<Option<(u64, HilInput)>, BagError> {
        Ok(match self.frame_first()? {
            Some(true) => self.drives.take()?.map(|r| (r.step, HilInput::Frame(r))),
            Some(false) => self.trips.next().map(|(s, _)| (s, HilInput::Trip)),
            None => None,
        })
    }
}
