//! A recording of the node's shape for the rerun tests: a real engine run sampled as the node's
//! loop samples it (state, aero and power from one sample every `every` steps, each wingbeat
//! summary as it completes, a status for each reset), with the `flapwing` metadata record, so
//! that `replay --to-node` reproduces it exactly; and ways to spoil it.

use flapwing::bag::RUN_METADATA;
use flapwing::bag::writer::{BagOptions, BagWriter, Compression, cdr_bytes};
use flapwing::model::{WingModel, WingParameters};
use flapwing::msgs as m;
use flapwing::msgs::convert::{self, Frames};
use flapwing::msgs::run_info::{RunInfo, run_metadata};
use flapwing::msgs::streams::Stream;
use flapwing::realtime::{Engine, EngineConfig, StepEvent};
use std::io::{Seek, Write};

/// 2027-01-01T00:00:00Z.
const T0: i64 = 1_798_761_600_000_000_000;

/// What to write, and what to spoil.
#[derive(Debug, Clone)]
pub struct NodeLike {
    pub steps: u64,
    /// A sample every this many steps.
    pub every: u64,
    /// Steps after which the wing is reset (a `reset` status recorded).
    pub resets: Vec<u64>,
    /// Every sample stamped alike (stamps that repeat: aero and power pair by order).
    pub same_stamp: bool,
    /// Samples whose aero (or power) message is not written, by sample number.
    pub drop_aero: Vec<usize>,
    pub drop_power: Vec<usize>,
    /// Wingbeat summaries not written, by index (as a full ring drops them).
    pub drop_wingbeats: Vec<u64>,
    /// Samples written one after the other swapped (states out of step order).
    pub swap: Option<usize>,
    /// A sample whose stroke is off by this much.
    pub off: Option<(usize, f64)>,
    /// Chunks closed every this many samples.
    pub chunk_every: usize,
    pub compression: Compression,
}

impl Default for NodeLike {
    fn default() -> Self {
        Self {
            steps: 6000,
            every: 48,
            resets: Vec::new(),
            same_stamp: false,
            drop_aero: Vec::new(),
            drop_power: Vec::new(),
            drop_wingbeats: Vec::new(),
            swap: None,
            off: None,
            chunk_every: 20,
            compression: Compression::Zstd,
        }
    }
}

/// Writes the recording; the number of messages written.
pub fn write<W: Write + Seek>(w: W, o: &NodeLike) -> usize {
    let params = WingParameters::default();
    let config = EngineConfig::default();
    let mut engine = Engine::new(WingModel::new(params).expect("model"), config);
    let frames = Frames::new("flapwing");
    let options = BagOptions {
        compression: o.compression,
        ..BagOptions::default()
    };
    let mut bag = BagWriter::new(w, options).expect("writer");
    let info = RunInfo {
        source: "node",
        node: "/flapwing",
        params: &params,
        engine: Some(&config),
        extra: Vec::new(),
    };
    bag.write_metadata(RUN_METADATA, run_metadata(&info))
        .expect("metadata");
    let streams = [
        Stream::State,
        Stream::Aero,
        Stream::Power,
        Stream::Wingbeat,
        Stream::CommandStatus,
    ];
    let ids: Vec<_> = streams
        .iter()
        .map(|s| {
            bag.add_topic(&s.topic("/flapwing"), s.type_name(), s.qos())
                .expect("topic")
        })
        .collect();
    let mut t = T0;
    let mut written = 0;
    let mut samples = 0usize;
    let mut held: Option<Vec<(usize, Vec<u8>)>> = None;
    let mut emit = |bag: &mut BagWriter<W>, msgs: Vec<(usize, Vec<u8>)>, t: i64| {
        for (k, data) in msgs {
            bag.write(ids[k], t as u64, t as u64, &data).expect("write");
            written += 1;
        }
    };
    while engine.step_index() < o.steps {
        t += 250_000;
        if let StepEvent::Wingbeat(w) = engine.step()
            && !o.drop_wingbeats.contains(&w.wingbeat)
        {
            let msg = convert::wingbeat(&w, t, &frames);
            emit(&mut bag, vec![(3, cdr_bytes(&msg).expect("cdr"))], t);
        }
        let step = engine.step_index();
        if step.is_multiple_of(o.every) {
            let s = engine.sample();
            let ns = if o.same_stamp { T0 } else { t };
            let mut state = convert::wing_state(&s, ns, &frames);
            if let Some((k, d)) = o.off
                && k == samples
            {
                state.stroke += d;
            }
            let mut msgs = vec![(0, cdr_bytes(&state).expect("cdr"))];
            if !o.drop_aero.contains(&samples) {
                msgs.push((
                    1,
                    cdr_bytes(&convert::wing_aero(&s, ns, &frames)).expect("cdr"),
                ));
            }
            if !o.drop_power.contains(&samples) {
                msgs.push((
                    2,
                    cdr_bytes(&convert::wing_power(&s, ns, &frames)).expect("cdr"),
                ));
            }
            if o.swap == Some(samples) {
                held = Some(msgs);
            } else {
                emit(&mut bag, msgs, t);
                if let Some(h) = held.take() {
                    emit(&mut bag, h, t);
                }
            }
            samples += 1;
            if samples.is_multiple_of(o.chunk_every) {
                bag.flush().expect("flush");
            }
        }
        if o.resets.contains(&step) {
            engine.reset();
            let st = m::CommandStatus {
                accepted: true,
                source: "reset".into(),
                applied_at_step: step,
                coefficients: engine.coefficients().into(),
                ..Default::default()
            };
            emit(&mut bag, vec![(4, cdr_bytes(&st).expect("cdr"))], t);
        }
    }
    bag.finish().expect("finish");
    written
}

/// The recording in memory.
pub fn bytes(o: &NodeLike) -> Vec<u8> {
    let mut c = std::io::Cursor::new(Vec::new());
    write(&mut c, o);
    c.into_inner()
}
