//! `flapwing inspect`, `export` and `repair` as a user runs them: what they print, the files they
//! write, and bad input as one line on stderr with exit code 2.

mod bag_common;
mod common;

use bag_common::{COMMANDS, DIAGNOSTICS, STATES, fixture};
use common::scratch::Scratch;
use common::{assert_rejected, flapwing};
use std::path::{Path, PathBuf};
use std::process::Output;

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Rejected with exactly one line on stderr.
fn rejected_in_one_line(out: &Output, needles: &[&str]) {
    assert_rejected(out, needles);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A finished recording and the same file cut inside its third chunk, with the messages of the
/// two closed chunks.
fn recordings(tag: &str) -> (Scratch, PathBuf, PathBuf, usize) {
    let fx = fixture(60);
    let dir = Scratch::new(&format!("bag-{tag}"));
    let whole = dir.join("whole.mcap");
    std::fs::write(&whole, &fx.bytes).expect("write");
    let summary = mcap::Summary::read(&fx.bytes)
        .expect("read")
        .expect("summary");
    let mut starts: Vec<u64> = summary
        .chunk_indexes
        .iter()
        .map(|c| c.chunk_start_offset)
        .collect();
    starts.sort();
    let cut = starts[2] as usize + 40;
    let crashed = dir.join("crashed.mcap");
    std::fs::write(&crashed, &fx.bytes[..cut]).expect("write");
    (dir, whole, crashed, 120)
}

#[test]
fn inspect_prints_the_recording_and_its_json() {
    let (_dir, whole, _, _) = recordings("cli-inspect");
    let text = ok(&flapwing(&["inspect", s(&whole)]));
    for needle in [
        "State:             finished",
        "Profile:           ros2",
        "compression zstd",
        "Duration:          1.000000000 s",
        "Start:             2023-11-14T22:13:20.000000000Z (1700000000000000000 ns)",
        "End:               2023-11-14T22:13:21.000000000Z (1700000001000000000 ns)",
        "Topics:            4",
        "flapwing_msgs/msg/WingState",
        "240.000 Hz",
        "best effort, keep last 10, volatile",
        "reliable, keep last 1, transient local",
        "version: 0.1.0",
        "parameters: flapwing:  [66 bytes, 4 lines]",
    ] {
        assert!(text.contains(needle), "`{needle}` missing:\n{text}");
    }
    let state_line = text
        .lines()
        .find(|l| l.contains("/flapwing/state"))
        .expect("state line");
    assert!(
        state_line.contains(&format!("{STATES} msgs")),
        "{state_line}"
    );
    let total = STATES + DIAGNOSTICS + COMMANDS + 1;
    assert!(
        text.contains(&format!("Messages:          {total}\n")),
        "{text}"
    );

    let v: serde_json::Value =
        serde_json::from_str(&ok(&flapwing(&["inspect", s(&whole), "--json"]))).expect("json");
    assert_eq!(v["finished"], true);
    assert_eq!(v["messages"], total);
    assert_eq!(v["profile"], "ros2");
    assert_eq!(v["duration_ns"], 1_000_000_000u64);
    assert_eq!(v["metadata"][0]["entries"]["version"], "0.1.0");
    let topics = v["topics"].as_array().expect("topics");
    let state = topics
        .iter()
        .find(|t| t["name"] == "/flapwing/state")
        .expect("state");
    assert_eq!(state["messages"], STATES);
    assert_eq!(state["type"], "flapwing_msgs/msg/WingState");
    assert!((state["rate_hz"].as_f64().expect("rate") - 240.0).abs() < 1e-9);
    assert_eq!(state["qos"]["reliability"], "best_effort");
}

#[test]
fn inspect_of_a_crashed_file_tells_what_is_readable_and_to_repair() {
    let (_dir, _, crashed, readable) = recordings("cli-crashed");
    let text = ok(&flapwing(&["inspect", s(&crashed)]));
    assert!(text.contains("UNFINISHED"), "{text}");
    assert!(
        text.contains(&format!("{readable} messages readable")),
        "{text}"
    );
    assert!(text.contains("flapwing repair"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&ok(&flapwing(&["inspect", "--json", s(&crashed)]))).expect("json");
    assert_eq!(v["finished"], false);
    assert_eq!(v["readable_messages"], readable);
    assert_eq!(v["damage"]["in_chunk"], true);
}

#[test]
fn export_writes_one_csv_per_topic() {
    let (_dir, whole, _, _) = recordings("cli-export");
    let dir = whole.with_file_name("csv");
    let text = ok(&flapwing(&["export", s(&whole), "--csv", s(&dir)]));
    assert!(
        text.contains(&format!(
            "/flapwing/state  flapwing_msgs/msg/WingState  {STATES} messages"
        )),
        "{text}"
    );
    assert!(
        text.contains(&format!(
            "/diagnostics  diagnostic_msgs/msg/DiagnosticArray  {DIAGNOSTICS} messages"
        )),
        "{text}"
    );
    assert!(text.contains("exported 4 topic(s)"), "{text}");
    let csv = std::fs::read_to_string(dir.join("flapwing_state.csv")).expect("csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(
        &header[..4],
        [
            "log_time_ns",
            "publish_time_ns",
            "sequence",
            "header.stamp.sec"
        ]
    );
    let stroke = header.iter().position(|h| *h == "stroke").expect("stroke");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), STATES);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            r[stroke].parse::<f64>().expect("f64"),
            bag_common::state(i).stroke
        );
    }

    let only = whole.with_file_name("only");
    let text = ok(&flapwing(&[
        "export",
        s(&whole),
        "--csv",
        s(&only),
        "--topics",
        "/flapwing/command,/diagnostics",
    ]));
    assert_eq!(text.lines().count(), 3, "{text}");
    let mut files: Vec<String> = std::fs::read_dir(&only)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["diagnostics.csv", "flapwing_command.csv"]);
}

#[test]
fn repair_writes_a_finished_copy_of_the_closed_chunks() {
    let (_dir, _, crashed, readable) = recordings("cli-repair");
    let out = crashed.with_file_name("repaired.mcap");
    let text = ok(&flapwing(&["repair", s(&crashed), s(&out)]));
    assert!(
        text.contains(&format!("{readable} messages recovered")),
        "{text}"
    );
    assert!(text.contains("2023-11-14T22:13:20.000000000Z"), "{text}");
    let lost = text
        .lines()
        .find(|l| l.trim_start().starts_with("lost:"))
        .expect("lost line");
    assert!(lost.contains("chunk"), "{lost}");
    let bytes = std::fs::read(&out).expect("repaired");
    let summary = mcap::Summary::read(&bytes)
        .expect("read")
        .expect("a finished file");
    assert_eq!(summary.stats.expect("stats").message_count, readable as u64);
    let text = ok(&flapwing(&["inspect", s(&out)]));
    assert!(text.contains("State:             finished"), "{text}");
    assert!(!out.with_file_name("repaired.mcap.repair-partial").exists());
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let (_dir, whole, crashed, _) = recordings("cli-bad");
    let dir = whole.parent().expect("dir").to_path_buf();
    rejected_in_one_line(
        &flapwing(&["inspect", "no/such/rec.mcap"]),
        &["no/such/rec.mcap"],
    );
    let text = dir.join("notes.txt");
    std::fs::write(&text, "not a recording\n").expect("write");
    rejected_in_one_line(
        &flapwing(&["inspect", s(&text)]),
        &["notes.txt", "not an MCAP file"],
    );
    let cut = dir.join("cut-header.mcap");
    let bytes = std::fs::read(&whole).expect("read");
    std::fs::write(&cut, &bytes[..12]).expect("write");
    rejected_in_one_line(
        &flapwing(&["inspect", s(&cut)]),
        &["not an MCAP file", "header"],
    );
    rejected_in_one_line(
        &flapwing(&["export", s(&whole), "--csv", s(&text)]),
        &["not a directory"],
    );
    rejected_in_one_line(
        &flapwing(&[
            "export",
            s(&whole),
            "--csv",
            s(&dir.join("x")),
            "--topics",
            "/nope",
        ]),
        &["no topic /nope", "/flapwing/state"],
    );
    rejected_in_one_line(
        &flapwing(&["export", s(&text), "--csv", s(&dir.join("y"))]),
        &["not an MCAP file"],
    );
    rejected_in_one_line(
        &flapwing(&["repair", s(&crashed), s(&crashed)]),
        &["different file"],
    );
    let dotted = dir.join(".").join("crashed.mcap");
    rejected_in_one_line(
        &flapwing(&["repair", s(&crashed), s(&dotted)]),
        &["different file"],
    );
    rejected_in_one_line(
        &flapwing(&["repair", "no/such/in.mcap", s(&dir.join("o.mcap"))]),
        &["no/such/in.mcap"],
    );
    rejected_in_one_line(
        &flapwing(&["repair", s(&cut), s(&dir.join("o.mcap"))]),
        &["not an MCAP file"],
    );
    assert!(!dir.join("o.mcap").exists());
    let out = flapwing(&["inspect"]);
    assert_eq!(out.status.code(), Some(2));
}

/// Exit code 1 and stderr naming the damaged chunk.
fn damaged(out: &Output, offset: u64) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("damaged chunk at byte {offset} ")) && err.contains("CRC fails"),
        "{err}"
    );
    err
}

#[test]
fn a_damaged_chunk_is_named_and_only_skipped_when_asked() {
    // The case: 64 random bytes over the middle of the sample recording.
    let dir = Scratch::new("bag-cli-damage");
    let src = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("bags/hover-b3.mcap"))
        .expect("bag");
    let summary = mcap::Summary::read(&src).expect("read").expect("summary");
    let mid = src.len() / 2;
    let chunk = summary
        .chunk_indexes
        .iter()
        .find(|c| {
            c.chunk_start_offset as usize <= mid
                && mid < (c.chunk_start_offset + c.chunk_length) as usize
        })
        .expect("the middle is in a chunk")
        .chunk_start_offset;
    let mut bytes = src.clone();
    for (i, b) in bytes[mid..mid + 64].iter_mut().enumerate() {
        *b ^= (i as u8).wrapping_mul(37) | 1;
    }
    let bad = dir.join("bad.mcap");
    std::fs::write(&bad, &bytes).expect("write");

    // inspect stays on the summary; --verify reads every chunk.
    let text = ok(&flapwing(&["inspect", s(&bad)]));
    assert!(text.contains("State:             finished") && text.contains("--verify"));
    let out = flapwing(&["inspect", "--verify", s(&bad)]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!(
            "Damaged:           damaged chunk at byte {chunk} "
        )),
        "{text}"
    );
    assert!(
        text.contains("Verified:          DAMAGED: 1 damaged chunk(s)"),
        "{text}"
    );
    let out = flapwing(&["inspect", "--verify", "--json", s(&bad)]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(json["verification"]["damaged_chunks"][0]["offset"], chunk);
    assert_eq!(json["verification"]["data_section_crc"]["crc"], "invalid");
    let good = ok(&flapwing(&["inspect", "--verify", "bags/hover-b3.mcap"]));
    assert!(good.contains("Verified:          whole"), "{good}");

    // export: exit 1 before writing anything, or every other chunk with --skip-damaged.
    let csv = dir.join("csv");
    damaged(&flapwing(&["export", s(&bad), "--csv", s(&csv)]), chunk);
    assert!(!csv.exists());
    let out = flapwing(&["export", s(&bad), "--csv", s(&csv), "--skip-damaged"]);
    let text = ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("skipped damaged chunk at byte {chunk} ")),
        "{err}"
    );
    assert!(err.contains("1 damaged chunk(s) skipped"), "{err}");
    assert!(text.contains("exported 7 topic(s)"), "{text}");

    // replay --to-node: damage, not a physics difference; with --skip-damaged the rest reruns.
    let out = flapwing(&["replay", "--to-node", s(&bad)]);
    let err = damaged(&out, chunk);
    assert!(
        !String::from_utf8_lossy(&out.stdout).contains("DIFFERS"),
        "{err}"
    );
    let out = flapwing(&["replay", "--to-node", "--skip-damaged", s(&bad)]);
    let text = ok(&out);
    assert!(!text.contains("DIFFERS"), "{text}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("skipped damaged chunk"));

    // repair drops it and says so; the copy is whole.
    let fixed = dir.join("fixed.mcap");
    let text = ok(&flapwing(&["repair", s(&bad), s(&fixed)]));
    assert!(
        text.contains(&format!("damaged chunk at byte {chunk} ")),
        "{text}"
    );
    let text = ok(&flapwing(&["inspect", "--verify", s(&fixed)]));
    assert!(text.contains("Verified:          whole"), "{text}");
}
