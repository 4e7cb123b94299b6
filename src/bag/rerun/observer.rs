//! What the rerun compares as it goes: the recorded samples as the engine reaches their steps,
//! the wingbeats and sensor frames it makes against the recorded ones.

use super::outputs::Outputs;
use super::wingbeats::Wingbeats;
use super::{TopicComparison, compare};
use crate::bag::BagError;
use crate::msgs::convert::{self, Frames};
use crate::realtime::wingbeat::CompletedWingbeat;
use crate::realtime::{Engine, StepEvent};

pub(super) struct Observer<'o> {
    outputs: &'o mut dyn Outputs,
    frames: Frames,
    states: TopicComparison,
    aero: TopicComparison,
    power: TopicComparison,
    sensors: TopicComparison,
    sensors_made: usize,
    beats: Wingbeats,
    /// The index of the last recorded wingbeat, and whether the rerun has made it in this epoch.
    last_wingbeat: Option<u64>,
    made_last: bool,
    epoch: u64,
    last_index: Option<u64>,
    divergences: usize,
    /// The first error reading the recorded outputs: the rerun stops at it.
    error: Option<BagError>,
}

impl<'o> Observer<'o> {
    pub fn new(outputs: &'o mut dyn Outputs, last_wingbeat: Option<u64>) -> Self {
        let frames = Frames::new("flapwing");
        Self {
            outputs,
            states: TopicComparison::new("flapwing_msgs/WingState", 0),
            aero: TopicComparison::new("flapwing_msgs/WingAero", 0),
            power: TopicComparison::new("flapwing_msgs/WingPower", 0),
            sensors: TopicComparison::new("flapwing_msgs/SensorFrame", 0),
            sensors_made: 0,
            beats: Wingbeats::new(frames.clone()),
            frames,
            last_wingbeat,
            made_last: false,
            epoch: 0,
            last_index: None,
            divergences: 0,
            error: None,
        }
    }

    /// The error that stopped the comparison, if any.
    pub fn failed(&mut self) -> Result<(), BagError> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn keep<T>(&mut self, r: Result<T, BagError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.error.get_or_insert(e);
                None
            }
        }
    }

    /// Compares the samples recorded at the engine's step, if any (a sample is taken after a
    /// step, before the next tick's controls).
    pub fn observe(&mut self, engine: &Engine) {
        if self.error.is_some() {
            return;
        }
        let idx = engine.step_index();
        let mut sample = None;
        loop {
            let next = self.outputs.next_step();
            if self.keep(next).flatten() != Some(idx) {
                return;
            }
            let taken = self.outputs.take_sample();
            let Some(rec) = self.keep(taken).flatten() else {
                return;
            };
            let sample = sample.get_or_insert_with(|| engine.sample());
            let f = &self.frames;
            let mut new = convert::wing_state(sample, 0, f);
            new.header = rec.state.header.clone();
            compare(
                &mut self.states,
                &format!("state at step {idx}"),
                &rec.state,
                &new,
            );
            if let Some(rec) = &rec.aero {
                let mut new = convert::wing_aero(sample, 0, f);
                new.header = rec.header.clone();
                compare(&mut self.aero, &format!("aero at step {idx}"), rec, &new);
            }
            if let Some(rec) = &rec.power {
                let mut new = convert::wing_power(sample, 0, f);
                new.header = rec.header.clone();
                compare(&mut self.power, &format!("power at step {idx}"), rec, &new);
            }
        }
    }

    /// The wing went back to rest (a reset or a divergence): a new epoch of wingbeat indices.
    pub fn new_epoch(&mut self) {
        self.epoch += 1;
        self.last_index = None;
        self.made_last = false;
    }

    pub fn event(&mut self, e: StepEvent) {
        match e {
            StepEvent::Wingbeat(w) => {
                // A drop in the index is a reset this rerun did not see as one (a board's
                // restart frame).
                if self.last_index.is_some_and(|l| w.wingbeat <= l) {
                    self.epoch += 1;
                    self.made_last = false;
                }
                self.last_index = Some(w.wingbeat);
                if self.last_wingbeat == Some(w.wingbeat) {
                    self.made_last = true;
                }
                self.beats.made(self.epoch, w);
                if self.error.is_none() {
                    let r = self.beats.compare(self.outputs, self.epoch, false);
                    self.keep(r);
                }
            }
            StepEvent::Diverged { .. } => {
                self.divergences += 1;
                self.new_epoch();
            }
            StepEvent::Nothing => {}
        }
    }

    /// A step's event of an engine that hands out wingbeats unfitted.
    pub fn unfitted(&mut self, e: StepEvent<CompletedWingbeat>, engine: &Engine) {
        self.event(e.map_wingbeat(|c| c.summarize(engine.completed_samples())));
        self.observe(engine);
    }

    /// The last recorded wingbeat has its counterpart.
    pub fn beats_done(&self) -> bool {
        self.last_wingbeat.is_none() || self.made_last
    }

    pub fn divergences(&self) -> usize {
        self.divergences
    }

    /// The rerun's sensor frame against the recorded one of the same rank, byte for byte (the
    /// header aside: its stamp is the wall clock outside lockstep).
    pub fn sensor(&mut self, f: &crate::hil::SensorFrame) {
        if self.error.is_none() {
            let next = self.outputs.sensor();
            if let Some(rec) = self.keep(next).flatten() {
                let mut new = crate::hil::convert::sensor_msg(f, 0, &rec.header.frame_id);
                new.header = rec.header.clone();
                let what = format!("sensor frame {} (tick {})", self.sensors_made, f.tick);
                compare(&mut self.sensors, &what, &rec, &new);
            }
        }
        self.sensors_made += 1;
    }

    pub fn sensors_made(&self) -> usize {
        self.sensors_made
    }

    /// The comparisons of states, aero, power and wingbeats, and of sensor frames, with the
    /// recorded counts (what is left of the recording read to its end).
    pub fn finish(mut self) -> Result<(Vec<TopicComparison>, TopicComparison), BagError> {
        self.failed()?;
        self.beats.compare(self.outputs, self.epoch, true)?;
        let counts = self.outputs.counts()?;
        self.states.recorded = counts.states;
        self.aero.recorded = counts.aero;
        self.power.recorded = counts.power;
        self.sensors.recorded = counts.sensors;
        let beats = self.beats.into_comparison(counts.wingbeats);
        Ok((
            vec![self.states, self.aero, self.power, beats],
            self.sensors,
        ))
    }
}
