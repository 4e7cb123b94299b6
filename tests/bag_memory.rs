//! Reading a recording costs memory bounded by a chunk, not by the file: a 200 MB recording of
//! the node's shape (state, aero, power, /tf at 1 kHz, uncompressed so that it is quick to write
//! and read here) is read by `inspect --verify` and `export --csv` (all topics), each in a child
//! process whose peak resident set size (`wait4`'s rusage) must stay under half the file's size.
//! A reader that held the file would need more than the file. No wall-clock bound: the time is
//! printed only (benches/long_recording.sh measures the 2 GB case). `replay --to-node` of a
//! node-shaped recording (a real engine run, tests/bag_common/node_like.rs) eight times longer
//! than another costs about the same memory, far below the file's size; so does the rerun of a
//! HIL run (tests/bag_common/hil_like.rs: a drive frame and a sensor frame every 1 ms tick) eight
//! times longer than another, far below what holding its drive frames would take.

mod bag_common;

use flapwing::bag::writer::{BagOptions, BagWriter, Compression, cdr_bytes};
use flapwing::model::{WingModel, WingParameters};
use flapwing::msgs::convert::{self, Frames};
use flapwing::msgs::streams::Stream;
use flapwing::realtime::{Engine, EngineConfig};
use std::path::Path;
use std::process::Command;

const MB: u64 = 1 << 20;
const SIZE: u64 = 200 * MB;

/// Writes `SIZE` bytes of recording: a pool of samples encoded once, written with advancing
/// times, a chunk closed every 100 samples (100 ms, as the recorder's flush timer does).
fn write_recording(path: &Path) -> u64 {
    const POOL: usize = 500;
    let streams = [Stream::State, Stream::Aero, Stream::Power, Stream::Tf];
    let mut engine = Engine::new(
        WingModel::new(WingParameters::default()).expect("model"),
        EngineConfig::default(),
    );
    let frames = Frames::new("flapwing");
    let pool: Vec<[Vec<u8>; 4]> = (0..POOL)
        .map(|i| {
            for _ in 0..48 {
                engine.step();
            }
            let s = engine.sample();
            let ns = i as i64 * 1_000_000;
            [
                cdr_bytes(&convert::wing_state(&s, ns, &frames)).expect("cdr"),
                cdr_bytes(&convert::wing_aero(&s, ns, &frames)).expect("cdr"),
                cdr_bytes(&convert::wing_power(&s, ns, &frames)).expect("cdr"),
                cdr_bytes(&convert::transform(&s, ns, &frames)).expect("cdr"),
            ]
        })
        .collect();
    let file = std::fs::File::create(path).expect("create");
    let options = BagOptions {
        compression: Compression::None,
        ..BagOptions::default()
    };
    let mut w =
        BagWriter::new(std::io::BufWriter::with_capacity(1 << 20, file), options).expect("writer");
    let ids: Vec<_> = streams
        .iter()
        .map(|s| {
            w.add_topic(&s.topic("/flapwing"), s.type_name(), s.qos())
                .expect("topic")
        })
        .collect();
    let t0 = 1_797_000_000_000_000_000u64;
    let (mut sample, mut written) = (0u64, 0u64);
    while written < SIZE {
        let t = t0 + sample * 1_000_000;
        for (k, data) in pool[sample as usize % POOL].iter().enumerate() {
            w.write(ids[k], t, t, data).expect("write");
        }
        sample += 1;
        if sample.is_multiple_of(100) {
            w.flush().expect("flush");
        }
        if sample.is_multiple_of(1000) {
            written = std::fs::metadata(path).expect("size").len();
        }
    }
    w.finish().expect("finish");
    sample * 4
}

/// Runs `flapwing ARGS` to the end; its peak resident set size in bytes. Linux keeps the
/// high-water mark of the address space an exec replaces, so this includes the test process's
/// own peak at the spawn: no test here holds much memory.
fn peak_rss(args: &[&str]) -> u64 {
    let child = Command::new(env!("CARGO_BIN_EXE_flapwing"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn flapwing");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage (integers and timevals) is a valid value.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for our own child, which std has not waited for (the Child is forgotten
    // after, so it never waits again); both pointers are to live locals.
    let got = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    std::mem::forget(child);
    assert_eq!(got, pid, "wait4: {}", std::io::Error::last_os_error());
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "flapwing {args:?} failed ({status})"
    );
    // Linux gives ru_maxrss in KiB.
    usage.ru_maxrss as u64 * 1024
}

#[test]
fn inspect_verify_and_export_of_a_200_mb_recording_stay_under_half_its_size() {
    let dir = std::env::temp_dir().join(format!("flapwing-memory-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("long.mcap");
    let messages = write_recording(&file);
    let size = std::fs::metadata(&file).expect("size").len();
    let f = file.to_str().expect("path");
    let csv = dir.join("csv");
    let c = csv.to_str().expect("path");
    for args in [
        vec!["inspect", "--verify", f],
        vec!["export", f, "--csv", c],
    ] {
        let t = std::time::Instant::now();
        let peak = peak_rss(&args);
        println!(
            "{args:?}: {:.1} MB peak resident on a {:.1} MB file ({messages} messages), {:.1} s",
            peak as f64 / MB as f64,
            size as f64 / MB as f64,
            t.elapsed().as_secs_f64()
        );
        assert!(
            peak < size / 2,
            "{args:?}: {peak} bytes resident at peak, for a {size}-byte file"
        );
    }
    // Counted line by line: a child's peak includes this process's own (see `peak_rss`).
    let csv_file = std::fs::File::open(csv.join("flapwing_state.csv")).expect("csv");
    let rows = std::io::BufRead::lines(std::io::BufReader::new(csv_file)).count() as u64 - 1;
    assert_eq!(rows, messages / 4, "every state exported");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_to_node_of_a_recording_eight_times_longer_costs_about_the_same_memory() {
    use bag_common::node_like::{self, NodeLike};
    let dir = std::env::temp_dir().join(format!("flapwing-rerun-memory-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let mut peaks = Vec::new();
    for (name, steps) in [("short", 1_200_000u64), ("long", 9_600_000)] {
        let file = dir.join(format!("{name}.mcap"));
        let o = NodeLike {
            steps,
            resets: vec![steps / 3, steps / 3 + 10],
            chunk_every: 100,
            compression: Compression::None,
            ..NodeLike::default()
        };
        let w = std::fs::File::create(&file).expect("create");
        let messages = node_like::write(std::io::BufWriter::with_capacity(1 << 20, w), &o);
        let size = std::fs::metadata(&file).expect("size").len();
        let t = std::time::Instant::now();
        // Exit code 0: every message reproduced.
        let peak = peak_rss(&["replay", "--to-node", file.to_str().expect("path")]);
        println!(
            "replay --to-node, {name}: {:.1} MB peak resident on a {:.1} MB file ({messages} messages), {:.1} s",
            peak as f64 / MB as f64,
            size as f64 / MB as f64,
            t.elapsed().as_secs_f64()
        );
        peaks.push((peak, size));
    }
    let ((short, _), (long, size)) = (peaks[0], peaks[1]);
    // Held in memory, the outputs alone take more than a quarter of the (uncompressed) file.
    assert!(
        long < size / 4,
        "{long} bytes resident at peak, for a {size}-byte file"
    );
    assert!(
        long < 2 * short + 32 * MB,
        "{long} bytes at peak for the long recording, {short} for one eight times shorter"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_to_node_of_a_hil_run_eight_times_longer_costs_about_the_same_memory() {
    use bag_common::hil_like::{self, HilLike};
    let dir = std::env::temp_dir().join(format!("flapwing-hil-memory-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let mut peaks = Vec::new();
    for (name, ticks) in [("short", 100_000u64), ("long", 800_000)] {
        let file = dir.join(format!("{name}.mcap"));
        let o = HilLike {
            ticks,
            every: 40,
            chunk_every: 100,
            ..HilLike::default()
        };
        let w = std::fs::File::create(&file).expect("create");
        let messages = hil_like::write(std::io::BufWriter::with_capacity(1 << 20, w), &o);
        let size = std::fs::metadata(&file).expect("size").len();
        let t = std::time::Instant::now();
        // Exit code 0: every message reproduced.
        let peak = peak_rss(&["replay", "--to-node", file.to_str().expect("path")]);
        println!(
            "replay --to-node, HIL {name}: {:.1} MB peak resident on a {:.1} MB file ({messages} messages, {ticks} drive frames), {:.1} s",
            peak as f64 / MB as f64,
            size as f64 / MB as f64,
            t.elapsed().as_secs_f64()
        );
        peaks.push((peak, ticks));
    }
    let ((short, short_ticks), (long, long_ticks)) = (peaks[0], peaks[1]);
    // Held, the long run's drive frames alone would take this much more than the short's.
    let held = (long_ticks - short_ticks) * size_of::<flapwing::msgs::DriveSample>() as u64;
    assert!(
        long < short + held / 2,
        "{long} bytes at peak for the long HIL run, {short} for one eight times shorter: \
         its {long_ticks} drive frames are held ({held} bytes more held)"
    );
    assert!(
        long < 2 * short + 32 * MB,
        "{long} bytes at peak for the long HIL run, {short} for one eight times shorter"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
