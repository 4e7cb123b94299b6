//! Writes a recording of the node's shape, as long as asked, for measuring what reading a long
//! recording costs (`benches/long_recording.sh`): state, aero, power and /tf at 1 kHz (the
//! node's default publish rate) from a steady R3 run, in zstd chunks closed every 100 ms of log
//! time as the recorder's flush timer closes them. A pool of 6000 samples is encoded once and
//! written again and again with advancing times, so that gigabytes take seconds to write.
//!
//! `cargo run --release --example long_recording -- OUT.mcap SIZE_MB`

use flapwing::bag::writer::{BagOptions, BagWriter, cdr_bytes};
use flapwing::model::{WingModel, WingParameters};
use flapwing::msgs::convert::{self, Frames};
use flapwing::msgs::streams::Stream;
use flapwing::realtime::{Engine, EngineConfig};
use std::collections::BTreeMap;
use std::io::BufWriter;

const POOL: usize = 6000;
const STREAMS: [Stream; 4] = [Stream::State, Stream::Aero, Stream::Power, Stream::Tf];

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(out), Some(mb)) = (args.get(1), args.get(2)) else {
        anyhow::bail!("usage: long_recording OUT.mcap SIZE_MB");
    };
    let target: u64 = mb.parse::<u64>()? << 20;
    let mut engine = Engine::new(
        WingModel::new(WingParameters::default())?,
        EngineConfig::default(),
    );
    let frames = Frames::new("flapwing");
    let mut pool: Vec<[Vec<u8>; 4]> = Vec::with_capacity(POOL);
    for i in 0..POOL {
        for _ in 0..48 {
            engine.step();
        }
        let s = engine.sample();
        let ns = i as i64 * 1_000_000;
        pool.push([
            cdr_bytes(&convert::wing_state(&s, ns, &frames))?,
            cdr_bytes(&convert::wing_aero(&s, ns, &frames))?,
            cdr_bytes(&convert::wing_power(&s, ns, &frames))?,
            cdr_bytes(&convert::transform(&s, ns, &frames))?,
        ]);
    }
    let file = std::fs::File::create(out)?;
    let mut w = BagWriter::new(
        BufWriter::with_capacity(1 << 20, file),
        BagOptions::default(),
    )?;
    w.write_metadata(
        "flapwing",
        BTreeMap::from([
            ("source".to_owned(), "examples/long_recording.rs".to_owned()),
            ("version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
        ]),
    )?;
    let ids = STREAMS
        .iter()
        .map(|s| w.add_topic(&s.topic("/flapwing"), s.type_name(), s.qos()))
        .collect::<Result<Vec<_>, _>>()?;
    let t0 = 1_797_000_000_000_000_000u64;
    let mut written = 0u64;
    let mut sample = 0u64;
    while written < target {
        let t = t0 + sample * 1_000_000;
        for (k, data) in pool[(sample as usize) % POOL].iter().enumerate() {
            w.write(ids[k], t, t, data)?;
        }
        sample += 1;
        if sample.is_multiple_of(100) {
            w.flush()?;
        }
        if sample.is_multiple_of(1000) {
            written = std::fs::metadata(out)?.len();
        }
    }
    w.finish()?;
    println!(
        "{out}: {} samples ({:.1} s of log time), {} bytes",
        sample,
        sample as f64 * 1e-3,
        std::fs::metadata(out)?.len()
    );
    Ok(())
}
