//! `replay --to-node` reads the recorded outputs as the engine reaches them
//! (`rerun::StreamedRun`); it must report exactly what the rerun of the recording held in memory
//! (`RecordedRun`) reports: on the sample recordings, on damaged copies of one (chunks skipped,
//! the file cut as by a crash), and on recordings of the node's shape spoiled in each way the
//! matching rules deal with (docs/model.md §16); with a board in the loop too (the drive frames
//! read as the rig reaches their steps, or held when they are out of that order).

mod bag_common;

use bag_common::hil_like::{self, HilLike};
use bag_common::node_like::{self, NodeLike};
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::parts::Recording;
use flapwing::bag::reader::Bag;
use flapwing::bag::rerun::{self, RecordedRun, StreamedRun};
use flapwing::bag::writer::Compression;
use flapwing::hil::Mode;
use rand::{Rng, SeedableRng};
use std::error::Error;
use std::path::Path;

fn error(e: &dyn Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(c) = source {
        s += &format!(": {c}");
        source = c.source();
    }
    s
}

/// Everything the command prints of a rerun with the recording held: the report and what the
/// read found, or the error.
fn held(bag: &impl Recording, options: ReadOptions) -> String {
    match RecordedRun::from_bag(bag, options) {
        Ok(run) => format!(
            "{:#?}",
            (
                rerun::rerun(&run).map_err(|e| error(&e)),
                &run.truncated,
                &run.skipped,
                &run.lost,
                &run.data_section
            )
        ),
        Err(e) => format!("error {}", error(&e)),
    }
}

/// The same with the recording read as the rerun goes.
fn streamed(bag: &impl Recording, options: ReadOptions) -> String {
    match StreamedRun::from_bag(bag, options) {
        Ok(s) => format!(
            "{:#?}",
            (
                s.rerun(bag).map_err(|e| error(&e)),
                &s.run.truncated,
                &s.run.skipped,
                &s.run.lost,
                &s.run.data_section
            )
        ),
        Err(e) => format!("error {}", error(&e)),
    }
}

fn same(what: &str, bag: &impl Recording, options: ReadOptions) -> String {
    let (a, b) = (held(bag, options), streamed(bag, options));
    assert_eq!(a, b, "{what}: held (left) and streamed (right) differ");
    a
}

fn sample(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("bags")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_sample_recordings_report_alike() {
    for name in ["hover-b3.mcap", "live-tuning.mcap", "simulate-b3.mcap"] {
        let bag = Bag::from_bytes(Path::new(name), sample(name)).expect("opens");
        let r = same(name, &bag, ReadOptions::default());
        if name == "simulate-b3.mcap" {
            assert!(r.contains("error") && r.contains("simulate"), "{r}");
        } else {
            assert!(r.contains("problems: []") && r.contains("Valid"), "{r}");
        }
    }
}

/// Copies of `golden` with one or two chunks damaged, and cut as by a crash, each read with
/// and without skipping damage: held and streamed alike. How many copies skipped a chunk.
fn damaged_and_cut_report_alike(golden: &[u8], seed: u64, copies: usize) -> usize {
    let summary = mcap::Summary::read(golden).expect("read").expect("summary");
    let bodies: Vec<(usize, usize)> = summary
        .chunk_indexes
        .iter()
        .map(|c| {
            let at = c.compressed_data_offset().expect("offset") as usize;
            (at, at + c.compressed_size as usize)
        })
        .collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut skipped_some = 0;
    for copy in 0..copies {
        // One or two chunks damaged.
        let mut b = golden.to_vec();
        for _ in 0..1 + copy % 2 {
            let (s, e) = bodies[rng.random_range(0..bodies.len())];
            let at = rng.random_range(s..e);
            b[at] ^= 1 << rng.random_range(0..8);
        }
        let what = format!("damage {copy}");
        let bag = Bag::from_bytes(Path::new("damaged.mcap"), b).expect("opens");
        same(&what, &bag, ReadOptions::default());
        let r = same(&what, &bag, ReadOptions::skipping(true));
        skipped_some += r.contains("DamagedChunk") as usize;
        // Cut as by a crash.
        let cut = rng.random_range(golden.len() / 10..golden.len());
        let bag = Bag::from_bytes(Path::new("cut.mcap"), golden[..cut].to_vec()).expect("opens");
        same(&format!("cut at {cut}"), &bag, ReadOptions::default());
        same(&format!("cut at {cut}"), &bag, ReadOptions::skipping(true));
    }
    skipped_some
}

#[test]
fn damaged_and_cut_copies_report_alike() {
    let skipped_some = damaged_and_cut_report_alike(&sample("hover-b3.mcap"), 15, 24);
    assert!(
        skipped_some >= 12,
        "{skipped_some} damaged copies skipped a chunk"
    );
}

#[test]
fn spoiled_node_recordings_report_alike() {
    let cases = [
        ("as recorded", NodeLike::default()),
        (
            "stamps that repeat",
            NodeLike {
                same_stamp: true,
                ..NodeLike::default()
            },
        ),
        (
            "resets, two without a wingbeat between",
            NodeLike {
                resets: vec![1200, 2400, 2410, 4800],
                ..NodeLike::default()
            },
        ),
        (
            "aero, power and wingbeats missing",
            NodeLike {
                drop_aero: vec![0, 5, 6, 40],
                drop_power: vec![7, 100],
                drop_wingbeats: vec![0, 3, 4, 20],
                resets: vec![3000],
                ..NodeLike::default()
            },
        ),
        (
            "missing and stamps that repeat",
            NodeLike {
                same_stamp: true,
                drop_aero: vec![2, 50],
                ..NodeLike::default()
            },
        ),
        (
            "states out of step order",
            NodeLike {
                swap: Some(30),
                ..NodeLike::default()
            },
        ),
        (
            "a stroke off",
            NodeLike {
                off: Some((33, 1e-9)),
                ..NodeLike::default()
            },
        ),
        (
            "uncompressed, a chunk per sample",
            NodeLike {
                chunk_every: 1,
                compression: Compression::None,
                resets: vec![2000],
                ..NodeLike::default()
            },
        ),
    ];
    for (what, o) in &cases {
        let bag = Bag::from_bytes(Path::new("node.mcap"), node_like::bytes(o)).expect("opens");
        let r = same(what, &bag, ReadOptions::default());
        // Repeated stamps pair by order: a missing aero message shifts the rest.
        let exact = o.off.is_none() && (!o.same_stamp || o.drop_aero.is_empty());
        assert_eq!(
            r.contains("first_mismatch: Some"),
            !exact,
            "{what}: a difference found where there is one, and only there\n{r}"
        );
        assert!(!r.contains("error"), "{what}: {r}");
    }
}

/// Both HIL modes, each with frames that did not decode and a reset; wall clock also with a
/// quiet spell, a watchdog trip in it and frames arriving within their ticks.
fn hil_recordings() -> Vec<(&'static str, HilLike)> {
    vec![
        (
            "lockstep",
            HilLike {
                malformed: vec![3, 400, 401],
                resets: vec![700],
                ..HilLike::default()
            },
        ),
        (
            "wall clock",
            HilLike {
                mode: Mode::WallClock,
                malformed: vec![5, 200],
                silent: (300..330).collect(),
                trips: vec![325],
                resets: vec![900],
                ..HilLike::default()
            },
        ),
    ]
}

#[test]
fn hil_recordings_report_alike() {
    let mut cases = Vec::new();
    for (mode, o) in hil_recordings() {
        cases.push((format!("{mode}, as recorded"), o.clone()));
        // Held in memory: the rerun sorts them back into step order.
        for swap in [0, 42, 401, 1200] {
            cases.push((
                format!("{mode}, drive frames {swap} and {} swapped", swap + 1),
                HilLike {
                    swap: Some(swap),
                    ..o.clone()
                },
            ));
        }
        cases.push((
            format!("{mode}, uncompressed, a chunk per tick"),
            HilLike {
                chunk_every: 1,
                compression: Compression::None,
                ..o.clone()
            },
        ));
    }
    for (what, o) in &cases {
        let bag = Bag::from_bytes(Path::new("hil.mcap"), hil_like::bytes(o)).expect("opens");
        let r = same(what, &bag, ReadOptions::default());
        let streamed = StreamedRun::from_bag(&bag, ReadOptions::default()).expect("reads");
        assert_eq!(
            streamed.in_memory().is_some(),
            o.swap.is_some(),
            "{what}: drive frames read as the rig goes unless out of order"
        );
        assert!(
            r.contains("problems: []") && !r.contains("first_mismatch: Some"),
            "{what}: reproduced\n{r}"
        );
        assert!(
            r.contains("SensorFrame") && r.contains("Valid"),
            "{what}: {r}"
        );
    }
}

#[test]
fn damaged_and_cut_hil_recordings_report_alike() {
    for (seed, (mode, o)) in hil_recordings().into_iter().enumerate() {
        let skipped = damaged_and_cut_report_alike(&hil_like::bytes(&o), 16 + seed as u64, 12);
        assert!(
            skipped >= 6,
            "{mode}: {skipped} damaged copies skipped a chunk"
        );
    }
}
