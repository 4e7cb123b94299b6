//! The hand-off of completed wingbeats from the real-time loop to the publisher thread, where
//! their Fourier fits are made ([`CompletedWingbeat::summarize`]): the loop copies a wingbeat's
//! figures into one ring and its samples into another (both preallocated, lock-free,
//! single-producer single-consumer), and the publisher side fits them. The loop thread so does
//! the physics only; the summary has the same bits as [`Engine::step`](crate::realtime::Engine)'s.

use super::runtime::Stamped;
use crate::realtime::{CompletedWingbeat, WingbeatSamples, WingbeatSummary};
use rtrb::{Consumer, Producer, RingBuffer};

/// Values per sample in the sample ring: t̂, φ, θ, ψ.
const CHANNELS: usize = 4;

/// The sample ring holds at most this many values (32 MiB), whatever the step count.
const MAX_VALUES: usize = 1 << 22;

/// The loop's end.
pub struct WingbeatSender {
    figures: Producer<Stamped<CompletedWingbeat>>,
    samples: Producer<f64>,
}

/// The publisher's end; the fits' scratch buffers grow to the longest wingbeat and stay.
pub struct WingbeatReceiver {
    figures: Consumer<Stamped<CompletedWingbeat>>,
    samples: Consumer<f64>,
    scratch: [Vec<f64>; CHANNELS],
}

/// Rings for `wingbeats` wingbeats of `samples_per_beat` samples (fewer if that exceeds
/// `MAX_VALUES`, 32 MiB), and never less than twice `margin` samples.
pub fn wingbeat_ring(
    wingbeats: usize,
    samples_per_beat: usize,
    margin: usize,
) -> (WingbeatSender, WingbeatReceiver) {
    let values = (CHANNELS * wingbeats * samples_per_beat)
        .min(MAX_VALUES)
        .max(2 * CHANNELS * margin);
    let (f_tx, f_rx) = RingBuffer::new(wingbeats);
    let (s_tx, s_rx) = RingBuffer::new(values);
    (
        WingbeatSender {
            figures: f_tx,
            samples: s_tx,
        },
        WingbeatReceiver {
            figures: f_rx,
            samples: s_rx,
            scratch: std::array::from_fn(|_| Vec::with_capacity(samples_per_beat)),
        },
    )
}

/// The rings had no room: the wingbeat was not sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Full;

impl WingbeatSender {
    /// Room for `wingbeats` more wingbeats holding `samples` samples in all.
    pub fn has_room(&self, wingbeats: usize, samples: usize) -> bool {
        self.figures.slots() >= wingbeats && self.samples.slots() >= CHANNELS * samples
    }

    /// Sends `wingbeat` with its `samples`, or nothing if they do not fit. Copies only.
    pub fn push(
        &mut self,
        stamp_ns: i64,
        mut wingbeat: CompletedWingbeat,
        samples: WingbeatSamples<'_>,
    ) -> Result<(), Full> {
        let n = samples
            .t
            .len()
            .min(samples.q.iter().map(|q| q.len()).min().unwrap_or(0));
        if !self.has_room(1, n) {
            return Err(Full);
        }
        wingbeat.samples = n;
        for s in [samples.t, samples.q[0], samples.q[1], samples.q[2]] {
            // Cannot fail: the room was checked, and only this thread writes.
            self.samples.push_entire_slice(&s[..n]).map_err(|_| Full)?;
        }
        // The figures last: when the receiver sees them, their samples are in the ring.
        self.figures
            .push(Stamped {
                stamp_ns,
                value: wingbeat,
            })
            .map_err(|_| Full)
    }
}

impl WingbeatReceiver {
    /// Wingbeats waiting.
    pub fn len(&self) -> usize {
        self.figures.slots()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The oldest waiting wingbeat, fitted.
    pub fn pop(&mut self) -> Option<Stamped<WingbeatSummary>> {
        let Stamped { stamp_ns, value } = self.figures.pop().ok()?;
        let n = value.samples;
        for buf in &mut self.scratch {
            buf.resize(n, 0.0);
            if self.samples.pop_entire_slice(buf).is_err() {
                // Not reachable (the sender writes the samples first); fit what there is.
                buf.clear();
            }
        }
        let [t, phi, theta, psi] = &self.scratch;
        let samples = WingbeatSamples {
            t,
            q: [phi, theta, psi],
        };
        Some(Stamped {
            stamp_ns,
            value: value.summarize(samples),
        })
    }

    /// The angles (φ, θ, ψ) of the wingbeat [`Self::pop`] returned last.
    pub fn last_angles(&self) -> [&[f64]; 3] {
        let [_, phi, theta, psi] = &self.scratch;
        [phi, theta, psi]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{WingModel, WingParameters};
    use crate::realtime::{Engine, EngineConfig, StepEvent};

    /// The summaries that cross the rings are those `Engine::step` makes, bit for bit, and a
    /// full ring refuses a wingbeat whole.
    #[test]
    fn wingbeats_cross_unchanged_and_a_full_ring_refuses_whole() {
        let model = WingModel::new(WingParameters::default()).expect("model");
        let mut fitted = Engine::new(model, EngineConfig::default());
        let mut deferred = Engine::new(model, EngineConfig::default());
        let (mut tx, mut rx) = wingbeat_ring(4, 122, 16);
        let mut want = Vec::new();
        let mut got = Vec::new();
        let mut refused = 0;
        for _ in 0..40 * 120 {
            if let StepEvent::Wingbeat(s) = fitted.step() {
                want.push(s);
            }
            if let StepEvent::Wingbeat(c) = deferred.step_unfitted() {
                assert!(c.samples > 100, "{}", c.samples);
                match tx.push(c.wingbeat as i64, c, deferred.completed_samples()) {
                    Ok(()) => {}
                    Err(Full) => {
                        refused += 1;
                        // Refused whole: what is queued still comes out intact.
                        while let Some(s) = rx.pop() {
                            got.push(s);
                        }
                        tx.push(c.wingbeat as i64, c, deferred.completed_samples())
                            .expect("room after draining");
                    }
                }
            }
        }
        while let Some(s) = rx.pop() {
            got.push(s);
        }
        assert!(rx.is_empty());
        assert!(refused > 5, "{refused}");
        assert!(want.len() >= 38, "{}", want.len());
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.stamp_ns, w.wingbeat as i64);
            assert_eq!(&g.value, w);
        }
    }
}
