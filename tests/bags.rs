//! The sample recordings in bags/ as golden files: the node's recordings rerun bit for bit
//! (`replay --to-node`), and `simulate --mcap` remakes the offline one byte for byte. A change
//! to the physics, the messages or the writer shows here first; if it is intended, remake the
//! files with `scripts/make-bags.sh` and say why in the commit.

mod common;

use common::flapwing;
use common::scratch::Scratch;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::reader::Bag;
use flapwing::bag::rerun::{self, RecordedRun};

fn bag(name: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("bags")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn rerun_exactly(name: &str, min_controls: usize) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("bags")
        .join(name);
    let bag = Bag::open(&path).expect("opens");
    let run = RecordedRun::from_bag(&bag, ReadOptions::default()).expect("a node recording");
    assert!(run.truncated.is_none(), "{name} is a finished file");
    let r = rerun::rerun(&run).expect("rerun");
    for t in &r.topics {
        println!(
            "{name}: {} {} recorded, {} identical, max |diff| {:e}",
            t.type_name, t.recorded, t.identical, t.max_abs_diff
        );
        assert!(t.recorded > 0, "{name}: no {}", t.type_name);
        assert!(
            t.reproduced(0.0),
            "{name}: {} not reproduced: {:?}\n(if the physics changed on purpose, remake bags/ with scripts/make-bags.sh)",
            t.type_name,
            t.first_mismatch
        );
    }
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert!(
        r.controls_applied >= min_controls,
        "{} controls",
        r.controls_applied
    );
}

#[test]
fn hover_b3_reruns_bit_for_bit() {
    rerun_exactly("hover-b3.mcap", 0);
}

#[test]
fn live_tuning_reruns_bit_for_bit() {
    // Five golden-section commands, the best put in force, a parameter change, a reset.
    rerun_exactly("live-tuning.mcap", 8);
}

#[test]
fn simulate_b3_is_remade_byte_for_byte() {
    let scratch = Scratch::new("bags");
    let out = scratch.join("simulate-b3.mcap");
    let o = flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--beats",
        "8",
        "--eval-beats",
        "2",
        "--mcap",
        out.to_str().expect("path"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fresh = std::fs::read(&out).expect("read");
    assert!(
        fresh == bag("simulate-b3.mcap"),
        "bags/simulate-b3.mcap differs from what simulate writes now ({} vs {} bytes); if intended, run scripts/make-bags.sh",
        fresh.len(),
        bag("simulate-b3.mcap").len()
    );
}

/// What `replay` hands the raw publisher for every message of every sample recording (all
/// topics, the whole span) is the recorded bytes: the schema-driven re-encoding is exact.
#[test]
fn replay_sends_the_recorded_bytes() {
    use flapwing::bag::playlist::{Playlist, Selection};
    for name in ["hover-b3.mcap", "live-tuning.mcap", "simulate-b3.mcap"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("bags")
            .join(name);
        let bag = Bag::open(&path).expect("opens");
        let topics: Vec<String> = bag.channels().map(|c| c.topic.clone()).collect();
        let all = Selection {
            topics: Some(topics),
            ..Selection::default()
        };
        let list = Playlist::new(&bag, &all).expect("a playlist");
        let in_file = bag.messages().filter(|m| m.is_ok()).count();
        assert_eq!(list.count, in_file as u64, "{name}");
        assert!(list.truncated.is_none(), "{name}");
        let channels = list.ros_channels().expect("DDS channels");
        let mut played = 0;
        for m in list.read() {
            let m = m.expect("message");
            played += 1;
            let ch = &channels[&m.channel.id];
            let sent = ch.cdr(&m.data).expect("re-encodes");
            assert!(
                sent == m.data,
                "{name}: {} message {} re-encodes differently",
                ch.topic,
                m.sequence
            );
        }
        assert_eq!(
            played, in_file,
            "{name}: each play reads the messages again"
        );
        let default = Playlist::new(&bag, &Selection::default()).expect("a playlist");
        assert!(
            default
                .channels
                .values()
                .all(|c| !c.topic.ends_with("/command") && c.topic != "/parameter_events"),
            "{name}: by default the received topics are left out"
        );
        println!(
            "{name}: {} messages on {} channels replay as recorded",
            list.count,
            list.channels.len()
        );
    }
}
