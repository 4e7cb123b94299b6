//! Recording throughput: node-shaped messages (WingState, WingAero, WingPower, /tf in turn, as the
//! node publishes them) through the MCAP writer into memory, zstd and lz4 against uncompressed
//! writing in the same run; and the recorder thread end to end (queue, write, timed flushes,
//! finish) into a file; and the publisher thread's side, the sink API's fan-out against encoding
//! alone. Messages per second = elements per second in criterion's report.
//!
//! `cargo bench --bench record`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use flapwing::bag::recorder::{Recorder, RecorderConfig};
use flapwing::bag::writer::{BagOptions, BagWriter, Compression, cdr_bytes};
use flapwing::model::{WingModel, WingParameters};
use flapwing::msgs::convert::{self, Frames};
use flapwing::msgs::sink::{Fanout, Record, Sink};
use flapwing::msgs::streams::Stream;
use flapwing::realtime::{Engine, EngineConfig};
use std::hint::black_box;
use std::io::Cursor;
use std::sync::Arc;
use std::time::Duration;

const N: usize = 20_000;

/// `n` samples of a steady R3 run with their stamps (ns).
fn samples(n: usize) -> Vec<(flapwing::realtime::Sample, i64)> {
    let mut e = Engine::new(
        WingModel::new(WingParameters::default()).expect("model"),
        EngineConfig::default(),
    );
    let mut t = 1_797_000_000_000_000_000i64;
    (0..n)
        .map(|_| {
            for _ in 0..48 {
                e.step();
            }
            t += 1_000_000;
            (e.sample(), t)
        })
        .collect()
}

/// The recorder tap's encoding before the sink API: the body, then a copy behind the header.
fn tap_encode<M: serde::Serialize>(msg: &M) -> Vec<u8> {
    let body = cdr_encoding::to_vec::<M, byteorder::LittleEndian>(msg).expect("cdr");
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&[0, 1, 0, 0]);
    out.extend_from_slice(&body);
    out
}

/// A sink that looks at what it is offered and keeps nothing.
struct Look;
impl Sink for Look {
    fn name(&self) -> &str {
        "look"
    }
    fn offer(&self, r: &Record) -> bool {
        black_box(&r.data);
        true
    }
}

/// N encoded messages of a steady R3 run: (stream, log ns, CDR).
fn messages() -> Vec<(Stream, u64, Vec<u8>)> {
    let mut e = Engine::new(
        WingModel::new(WingParameters::default()).expect("model"),
        EngineConfig::default(),
    );
    let f = Frames::new("flapwing");
    let mut out = Vec::with_capacity(N);
    let mut t = 1_797_000_000_000_000_000u64;
    while out.len() < N {
        for _ in 0..48 {
            e.step();
        }
        let s = e.sample();
        t += 1_000_000;
        let ns = t as i64;
        out.push((
            Stream::State,
            t,
            cdr_bytes(&convert::wing_state(&s, ns, &f)).expect("cdr"),
        ));
        out.push((
            Stream::Aero,
            t,
            cdr_bytes(&convert::wing_aero(&s, ns, &f)).expect("cdr"),
        ));
        out.push((
            Stream::Power,
            t,
            cdr_bytes(&convert::wing_power(&s, ns, &f)).expect("cdr"),
        ));
        out.push((
            Stream::Tf,
            t,
            cdr_bytes(&convert::transform(&s, ns, &f)).expect("cdr"),
        ));
    }
    out.truncate(N);
    out
}

fn write_all(msgs: &[(Stream, u64, Vec<u8>)], compression: Compression) -> usize {
    let options = BagOptions {
        compression,
        ..BagOptions::default()
    };
    let mut w = BagWriter::new(Cursor::new(Vec::with_capacity(8 << 20)), options).expect("writer");
    let ids: Vec<_> = Stream::ALL
        .iter()
        .map(|s| {
            w.add_topic(&s.topic("/flapwing"), s.type_name(), s.qos())
                .expect("topic")
        })
        .collect();
    for (s, t, data) in msgs {
        w.write(ids[s.index()], *t, *t, data).expect("write");
    }
    let (_, cursor) = w.finish().expect("finish");
    cursor.into_inner().len()
}

fn bench(c: &mut Criterion) {
    let msgs = messages();
    let raw: usize = msgs.iter().map(|m| m.2.len()).sum();
    for comp in [Compression::None, Compression::Zstd, Compression::Lz4] {
        eprintln!(
            "{comp:?}: {N} messages, {raw} bytes of CDR -> {} bytes of MCAP",
            write_all(&msgs, comp)
        );
    }
    let mut g = c.benchmark_group("write_node_messages");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("none", |b| {
        b.iter(|| write_all(black_box(&msgs), Compression::None))
    });
    g.bench_function("zstd", |b| {
        b.iter(|| write_all(black_box(&msgs), Compression::Zstd))
    });
    g.bench_function("lz4", |b| {
        b.iter(|| write_all(black_box(&msgs), Compression::Lz4))
    });
    g.finish();

    // The publisher thread's side of recording, per message: encode the message for the sinks
    // and hand the bytes over (to a sink that only looks at them). Baseline: the same encoding
    // alone, as the recorder tap did it before the sink API (body, then a copy behind the header).
    let samples = samples(N / 4);
    let mut g = c.benchmark_group("sink_path");
    g.throughput(Throughput::Elements((4 * samples.len()) as u64));
    let f = Frames::new("flapwing");
    g.bench_function("encode_only", |b| {
        b.iter(|| {
            for (s, ns) in &samples {
                black_box(tap_encode(&convert::wing_state(s, *ns, &f)));
                black_box(tap_encode(&convert::wing_aero(s, *ns, &f)));
                black_box(tap_encode(&convert::wing_power(s, *ns, &f)));
                black_box(tap_encode(&convert::transform(s, *ns, &f)));
            }
        })
    });
    let fanout = Fanout::new();
    fanout.subscribe(Arc::new(Look));
    g.bench_function("fanout_one_sink", |b| {
        b.iter(|| {
            for (s, ns) in &samples {
                fanout.record(Stream::State, &convert::wing_state(s, *ns, &f), *ns, *ns);
                fanout.record(Stream::Aero, &convert::wing_aero(s, *ns, &f), *ns, *ns);
                fanout.record(Stream::Power, &convert::wing_power(s, *ns, &f), *ns, *ns);
                fanout.record(Stream::Tf, &convert::transform(s, *ns, &f), *ns, *ns);
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("recorder_thread_to_file");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(20);
    let path = std::env::temp_dir().join(format!("flapwing-bench-{}.mcap", std::process::id()));
    let shared: Vec<(Stream, u64, Arc<[u8]>)> = msgs
        .iter()
        .map(|(s, t, d)| (*s, *t, Arc::from(&d[..])))
        .collect();
    g.bench_function("zstd_flush_100ms", |b| {
        b.iter(|| {
            let config = RecorderConfig {
                path: path.clone(),
                options: BagOptions::default(),
                flush_interval: Duration::from_millis(100),
                split: Default::default(),
            };
            let topics: Vec<_> = Stream::ALL
                .iter()
                .map(|s| (s.topic("/flapwing"), s.type_name(), s.qos()))
                .collect();
            let (rec, ids) = Recorder::start(config, &topics, &[]).expect("start");
            let h = rec.handle();
            // Shared bytes, as the node's sinks get them (a clone is a reference count).
            for (s, t, data) in &shared {
                h.record(ids[s.index()], *t, *t, data.clone());
            }
            drop(h);
            black_box(rec.finish())
        })
    });
    g.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots().measurement_time(Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
