//! Reading recordings: schema-driven decoding against the typed messages, `inspect` figures,
//! CSV export values, crashed files (every truncation keeps exactly its closed chunks, and
//! `repair` makes them a finished file), and bad files as clear errors, never panics.

mod bag_common;
mod common;

use bag_common::{COMMANDS, DIAGNOSTICS, Fixture, STATES, T0, fixture, parse_csv};
use common::scratch::Scratch;
use flapwing::bag::BagError;
use flapwing::bag::dynamic::Value;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::reader::Bag;
use flapwing::bag::writer::{BagOptions, BagWriter, cdr_bytes, from_cdr};
use flapwing::bag::{export, inspect, repair};
use flapwing::msgs as m;
use rand::{Rng, SeedableRng};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::io::{Cursor, Seek, SeekFrom, Write};
use std::path::Path;
use std::rc::Rc;

fn open(bytes: &[u8]) -> Result<Bag, BagError> {
    Bag::from_bytes(Path::new("test.mcap"), bytes.to_vec())
}

/// (topic, sequence, log time, publish time, data) of what a bag yields.
fn read_all(bag: &Bag) -> Vec<(String, u32, u64, u64, Vec<u8>)> {
    bag.messages()
        .map(|m| {
            let m = m.expect("message");
            (
                m.topic().to_owned(),
                m.sequence,
                m.log_time,
                m.publish_time,
                m.data,
            )
        })
        .collect()
}

fn expected(fx: &Fixture, n: usize) -> Vec<(String, u32, u64, u64, Vec<u8>)> {
    fx.written[..n]
        .iter()
        .map(|w| {
            (
                w.topic.to_owned(),
                w.sequence,
                w.log_time,
                w.publish_time,
                w.data.clone(),
            )
        })
        .collect()
}

fn f64_at(v: &Value, path: &str) -> f64 {
    v.path(path)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("no f64 at {path}"))
}

#[test]
fn messages_come_back_in_log_time_order_with_their_headers() {
    let fx = fixture(40);
    let bag = open(&fx.bytes).expect("open");
    assert!(bag.is_finished());
    assert!(bag.damage().is_none());
    assert_eq!(bag.header().profile, "ros2");
    assert!(bag.header().library.starts_with("flapwing "));
    let n = fx.written.len();
    assert_eq!(n, STATES + DIAGNOSTICS + COMMANDS + 1);
    assert_eq!(bag.message_count(), n as u64);
    assert_eq!(bag.chunk_count(), n.div_ceil(40) as u64);
    assert_eq!(read_all(&bag), expected(&fx, n));
    let topics: Vec<&str> = bag.channels().map(|c| c.topic.as_str()).collect();
    assert_eq!(topics.len(), 4);
    let state = bag.channels_on("/flapwing/state").next().expect("state");
    assert_eq!(state.schema_name(), "flapwing_msgs/msg/WingState");
    assert_eq!(state.message_count, STATES as u64);
    assert_eq!(state.first_log_time, Some(T0));
    assert_eq!(state.last_log_time, Some(T0 + 1_000_000_000));
    assert_eq!(bag.metadata().len(), 1);
    assert_eq!(bag.metadata()[0].name, "flapwing");
    assert_eq!(bag.metadata()[0].entries, fx.metadata);
}

#[test]
fn decoded_values_equal_the_typed_values() {
    let fx = fixture(64);
    let bag = open(&fx.bytes).expect("open");
    let decoders = bag.decoders();
    let mut seen = BTreeMap::<String, usize>::new();
    for msg in bag.messages() {
        let msg = msg.expect("message");
        let d = decoders[&msg.channel.id].as_ref().expect("decoder");
        let v = d.decode(&msg.data).expect("decode");
        // Re-encoding through serde gives back the recorded bytes.
        let body = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&v).expect("encode");
        assert_eq!(msg.data[4..], body[..], "{} {}", msg.topic(), msg.sequence);
        let i = msg.sequence as usize;
        match msg.topic() {
            "/flapwing/state" => {
                let s = &fx.states[i];
                assert_eq!(from_cdr::<m::WingState>(&msg.data).expect("typed"), *s);
                for (path, want) in [
                    ("stroke", s.stroke),
                    ("deviation", s.deviation),
                    ("rotation", s.rotation),
                    ("stroke_rate", s.stroke_rate),
                    ("deviation_rate", s.deviation_rate),
                    ("rotation_rate", s.rotation_rate),
                    ("angular_velocity.x", s.angular_velocity.x),
                    ("angular_velocity.y", s.angular_velocity.y),
                    ("angular_velocity.z", s.angular_velocity.z),
                    ("stroke_cycle", s.stroke_cycle),
                ] {
                    assert_eq!(f64_at(&v, path).to_bits(), want.to_bits(), "{path}");
                }
                assert_eq!(v.path("step"), Some(&Value::U64(s.step)));
                assert_eq!(v.path("wingbeat"), Some(&Value::U64(s.wingbeat)));
                assert_eq!(
                    v.path("header.stamp.sec"),
                    Some(&Value::I32(s.header.stamp.sec))
                );
                assert_eq!(
                    v.path("header.stamp.nanosec"),
                    Some(&Value::U32(s.header.stamp.nanosec))
                );
                assert_eq!(
                    v.path("header.frame_id").and_then(Value::as_str),
                    Some("flapwing/wing")
                );
            }
            "/diagnostics" => {
                let want = &fx.diagnostics[i];
                let status = v.path("status").and_then(Value::items).expect("status");
                assert_eq!(status.len(), want.status.len());
                for (k, s) in want.status.iter().enumerate() {
                    let got = &status[k];
                    assert_eq!(got.path("level"), Some(&Value::U8(s.level)));
                    assert_eq!(
                        got.path("message").and_then(Value::as_str),
                        Some(s.message.as_str())
                    );
                    let values = got.path("values").and_then(Value::items).expect("values");
                    assert_eq!(values.len(), s.values.len());
                    for (j, kv) in s.values.iter().enumerate() {
                        assert_eq!(
                            values[j].path("key").and_then(Value::as_str),
                            Some(kv.key.as_str())
                        );
                        assert_eq!(
                            values[j].path("value").and_then(Value::as_str),
                            Some(kv.value.as_str())
                        );
                    }
                }
            }
            "/flapwing/command" => {
                let c = &fx.commands[i];
                assert_eq!(f64_at(&v, "k_phi"), c.k_phi);
                assert_eq!(f64_at(&v, "k_psi"), c.k_psi);
            }
            "/flapwing/marker" => {
                let mk = &fx.marker;
                assert_eq!(v.path("type"), Some(&Value::I32(mk.marker_type)));
                assert_eq!(v.path("color.g"), Some(&Value::F32(mk.color.g)));
                assert_eq!(v.path("color.b"), Some(&Value::F32(1.0 / 3.0)));
                assert_eq!(
                    v.path("points").and_then(Value::items).map(<[Value]>::len),
                    Some(4)
                );
                assert_eq!(f64_at(&v, "points.3.x"), mk.points[3].x);
                assert_eq!(v.path("texture.data"), Some(&Value::Bytes(Vec::new())));
                assert_eq!(v.path("frame_locked"), Some(&Value::Bool(false)));
            }
            other => panic!("unexpected topic {other}"),
        }
        *seen.entry(msg.topic().to_owned()).or_default() += 1;
    }
    assert_eq!(seen["/flapwing/state"], STATES);
    assert_eq!(seen["/diagnostics"], DIAGNOSTICS);
    assert_eq!(seen["/flapwing/command"], COMMANDS);
    assert_eq!(seen["/flapwing/marker"], 1);
}

#[test]
fn inspect_reports_counts_rates_and_duration() {
    let fx = fixture(50);
    let dir = Scratch::new("bag-inspect");
    let path = dir.join("rec.mcap");
    std::fs::write(&path, &fx.bytes).expect("write");
    let info = inspect::inspect(&path, false).expect("inspect");
    assert!(info.finished);
    assert!(info.damage.is_none());
    assert_eq!(info.size_bytes, fx.bytes.len() as u64);
    assert_eq!(info.header.profile, "ros2");
    assert_eq!(info.compression, ["zstd"]);
    assert_eq!(info.chunks, fx.written.len().div_ceil(50) as u64);
    assert_eq!(info.messages, fx.written.len() as u64);
    assert_eq!(info.readable_messages, info.messages);
    assert_eq!(info.start_ns, Some(T0));
    assert_eq!(info.end_ns, Some(T0 + 1_000_000_000));
    assert_eq!(info.duration_ns, 1_000_000_000);
    assert_eq!(
        info.start_utc.as_deref(),
        Some("2023-11-14T22:13:20.000000000Z")
    );
    assert_eq!(
        info.end_utc.as_deref(),
        Some("2023-11-14T22:13:21.000000000Z")
    );
    let topic = |name: &str| info.topics.iter().find(|t| t.name == name).expect(name);
    let state = topic("/flapwing/state");
    assert_eq!(state.type_name, "flapwing_msgs/msg/WingState");
    assert_eq!(state.messages, STATES as u64);
    assert_eq!(state.serialization_format, "cdr");
    let rate = state.rate_hz.expect("rate");
    assert!((rate - 240.0).abs() < 1e-9, "{rate}");
    assert_eq!(state.qos_summary(), "best effort, keep last 10, volatile");
    let diag = topic("/diagnostics");
    assert_eq!(diag.messages, DIAGNOSTICS as u64);
    let rate = diag.rate_hz.expect("rate");
    assert!((rate - 10.0).abs() < 1e-9, "{rate}");
    assert_eq!(diag.qos_summary(), "reliable, keep last 10, volatile");
    let marker = topic("/flapwing/marker");
    assert_eq!(marker.rate_hz, None, "one message has no rate");
    assert_eq!(
        marker.qos_summary(),
        "reliable, keep last 1, transient local"
    );
    assert_eq!(topic("/flapwing/command").messages, COMMANDS as u64);
    assert_eq!(info.metadata.len(), 1);
    assert_eq!(info.metadata[0].entries, fx.metadata);
    let names: Vec<&str> = info.topics.iter().map(|t| t.name.as_str()).collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(names, sorted);
}

/// RFC 4180 rows (quoted cells may hold commas, quotes and newlines).
fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut rows = parse_csv(&text);
    let header = rows.remove(0);
    for r in &rows {
        assert_eq!(r.len(), header.len(), "every row has every column");
    }
    (header, rows)
}

#[test]
fn export_writes_exact_values_and_the_column_union() {
    let fx = fixture(70);
    let bag = open(&fx.bytes).expect("open");
    let scratch = Scratch::new("bag-export");
    let dir = scratch.join("out");
    let report = export::export_csv(&bag, &dir, None, ReadOptions::default()).expect("export");
    assert!(report.skipped.is_empty());
    let counts: BTreeMap<&str, u64> = report
        .topics
        .iter()
        .map(|t| (t.topic.as_str(), t.messages))
        .collect();
    assert_eq!(counts["/flapwing/state"], STATES as u64);
    assert_eq!(counts["/diagnostics"], DIAGNOSTICS as u64);

    let (header, rows) = table(&dir.join("flapwing_state.csv"));
    let want_header = [
        "log_time_ns",
        "publish_time_ns",
        "sequence",
        "header.stamp.sec",
        "header.stamp.nanosec",
        "header.frame_id",
        "stroke",
        "deviation",
        "rotation",
        "stroke_rate",
        "deviation_rate",
        "rotation_rate",
        "angular_velocity.x",
        "angular_velocity.y",
        "angular_velocity.z",
        "stroke_cycle",
        "wingbeat",
        "step",
    ];
    assert_eq!(header, want_header);
    assert_eq!(rows.len(), STATES);
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let written: Vec<_> = fx
        .written
        .iter()
        .filter(|w| w.topic == "/flapwing/state")
        .collect();
    for (i, r) in rows.iter().enumerate() {
        let s = &fx.states[i];
        assert_eq!(r[0].parse::<u64>().expect("log"), written[i].log_time);
        assert_eq!(r[1].parse::<u64>().expect("pub"), written[i].publish_time);
        assert_eq!(r[2].parse::<u32>().expect("seq"), i as u32);
        for (name, want) in [
            ("stroke", s.stroke),
            ("deviation", s.deviation),
            ("rotation", s.rotation),
            ("stroke_rate", s.stroke_rate),
            ("deviation_rate", s.deviation_rate),
            ("angular_velocity.x", s.angular_velocity.x),
            ("angular_velocity.z", s.angular_velocity.z),
            ("stroke_cycle", s.stroke_cycle),
        ] {
            let got: f64 = r[col(name)].parse().expect(name);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{name} row {i}: {}",
                r[col(name)]
            );
        }
        assert_eq!(r[col("step")].parse::<u64>().expect("step"), s.step);
        assert_eq!(
            r[col("header.stamp.sec")].parse::<i32>().expect("sec"),
            s.header.stamp.sec
        );
        assert_eq!(r[col("header.frame_id")], "flapwing/wing");
    }

    // Variable-length arrays: the union of columns, in element order, empty cells below it.
    let (header, rows) = table(&dir.join("diagnostics.csv"));
    assert_eq!(rows.len(), DIAGNOSTICS);
    let col = |name: &str| header.iter().position(|h| h == name);
    assert!(col("status.1.values.2.value").is_some(), "{header:?}");
    assert!(col("status.2.level").is_none(), "at most two statuses");
    let order = |a: &str, b: &str| col(a).expect(a) < col(b).expect(b);
    assert!(order("status.0.values.2.value", "status.1.level"));
    assert!(order("status.1.level", "status.1.name"));
    for (i, r) in rows.iter().enumerate() {
        let d = &fx.diagnostics[i];
        for k in 0..2 {
            let level = &r[col(&format!("status.{k}.level")).expect("level")];
            let message = &r[col(&format!("status.{k}.message")).expect("message")];
            match d.status.get(k) {
                Some(s) => {
                    assert_eq!(level.parse::<u8>().expect("level"), s.level);
                    assert_eq!(
                        *message, s.message,
                        "quoted cell with comma, quote, newline"
                    );
                    for j in 0..3 {
                        let cell =
                            col(&format!("status.{k}.values.{j}.value")).map(|c| r[c].clone());
                        assert_eq!(
                            cell,
                            Some(s.values.get(j).map_or(String::new(), |kv| kv.value.clone()))
                        );
                    }
                }
                None => assert!(level.is_empty() && message.is_empty(), "row {i}"),
            }
        }
    }

    let (header, rows) = table(&dir.join("flapwing_marker.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    assert_eq!(rows[0][col("color.g")].parse::<f32>().expect("f32"), 0.7f32);
    assert_eq!(rows[0][col("color.g")], "0.7", "f32 written as f32");
    assert_eq!(rows[0][col("points.3.z")].parse::<f64>().expect("z"), -3.0);
    assert!(
        !header.iter().any(|h| h.starts_with("colors.")),
        "empty sequences make no column"
    );

    // --topics, an unknown topic, a file in the way.
    let only = Scratch::new("bag-export-only");
    let r = export::export_csv(
        &bag,
        &only,
        Some(&["flapwing/command".to_owned()]),
        ReadOptions::default(),
    )
    .expect("one");
    assert_eq!(r.topics.len(), 1);
    let files: Vec<_> = std::fs::read_dir(&only).expect("dir").collect();
    assert_eq!(files.len(), 1);
    let (header, rows) = table(&only.join("flapwing_command.csv"));
    assert_eq!(rows.len(), COMMANDS);
    let k_psi = header.iter().position(|h| h == "k_psi").expect("k_psi");
    assert_eq!(
        rows[2][k_psi].parse::<f64>().expect("k_psi"),
        fx.commands[2].k_psi
    );
    let e = export::export_csv(
        &bag,
        &only,
        Some(&["/nope".to_owned()]),
        ReadOptions::default(),
    )
    .expect_err("unknown");
    assert!(
        e.to_string().contains("no topic /nope") && e.to_string().contains("/flapwing/state"),
        "{e}"
    );
    let file = only.join("flapwing_command.csv");
    let e = export::export_csv(&bag, &file, None, ReadOptions::default()).expect_err("a file");
    assert!(e.to_string().contains("not a directory"), "{e}");
}

/// Byte ranges of the chunks of a finished file and their message counts, in file order.
fn chunks(bytes: &[u8]) -> Vec<(usize, usize, usize)> {
    let summary = mcap::Summary::read(bytes).expect("read").expect("summary");
    let mut out: Vec<(usize, usize, usize)> = summary
        .chunk_indexes
        .iter()
        .map(|c| {
            let n = summary.stream_chunk(bytes, c).expect("chunk").count();
            let start = c.chunk_start_offset as usize;
            (start, start + c.chunk_length as usize, n)
        })
        .collect();
    out.sort();
    out
}

/// End of the header record (where the data records begin).
fn header_end(bytes: &[u8]) -> usize {
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[9..17]);
    8 + 9 + u64::from_le_bytes(len) as usize
}

/// A repaired file: finished, the first `n` messages written, the metadata record if `metadata`.
fn check_repaired(out: &[u8], fx: &Fixture, n: usize, metadata: bool) {
    let summary = mcap::Summary::read(out)
        .expect("read")
        .expect("a finished file");
    let stats = summary.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, n as u64);
    let msgs: Vec<_> = mcap::MessageStream::new(out)
        .expect("stream")
        .map(|m| {
            let m = m.expect("message");
            (
                m.channel.topic.clone(),
                m.sequence,
                m.log_time,
                m.publish_time,
                m.data.to_vec(),
            )
        })
        .collect();
    assert_eq!(msgs, expected(fx, n));
    assert_eq!(summary.metadata_indexes.len(), usize::from(metadata));
    if metadata {
        let meta = mcap::read::metadata(out, &summary.metadata_indexes[0]).expect("metadata");
        assert_eq!(
            (meta.name.as_str(), &meta.metadata),
            ("flapwing", &fx.metadata)
        );
    }
    match mcap::read::LinearReader::new(out).expect("reader").next() {
        Some(Ok(mcap::records::Record::Header(h))) => assert_eq!(h.profile, "ros2"),
        other => panic!("no header: {other:?}"),
    }
    let original = mcap::Summary::read(&fx.bytes)
        .expect("read")
        .expect("summary");
    for (id, c) in &summary.channels {
        let o = &original.channels[id];
        assert_eq!(
            (&c.topic, &c.metadata, &c.message_encoding),
            (&o.topic, &o.metadata, &o.message_encoding)
        );
        assert_eq!(
            c.schema.as_ref().map(|s| &s.data),
            o.schema.as_ref().map(|s| &s.data)
        );
    }
    // The first chunk holds messages (rosbag2's C++ reader needs it).
    if n > 0 {
        assert!(!summary.chunk_indexes[0].message_index_offsets.is_empty());
    }
}

#[test]
fn truncated_files_keep_exactly_their_closed_chunks() {
    let fx = fixture(25);
    let bytes = &fx.bytes;
    let chunks = chunks(bytes);
    assert_eq!(chunks.len(), fx.written.len().div_ceil(25));
    let footer = mcap::read::footer(bytes).expect("footer");
    let start = header_end(bytes);
    let mut cuts: Vec<usize> = (start..bytes.len()).step_by(bytes.len() / 150).collect();
    for &(a, b, _) in &chunks {
        cuts.extend([a - 1, a, a + 1, a + 20, (a + b) / 2, b - 1, b, b + 1]);
    }
    let s = footer.summary_start as usize;
    cuts.extend([start, s - 1, s, s + 1, bytes.len() - 1]);
    cuts.retain(|&c| c >= start && c < bytes.len());
    cuts.sort();
    cuts.dedup();
    let dir = Scratch::new("bag-truncated");
    let mut repaired = 0;
    for (k, &cut) in cuts.iter().enumerate() {
        let bag = open(&bytes[..cut]).unwrap_or_else(|e| panic!("cut {cut}: {e}"));
        assert!(!bag.is_finished(), "cut {cut}");
        let n: usize = chunks.iter().filter(|c| c.1 <= cut).map(|c| c.2).sum();
        assert_eq!(bag.message_count(), n as u64, "cut {cut}");
        assert_eq!(read_all(&bag), expected(&fx, n), "cut {cut}");
        let inside = chunks.iter().any(|&(a, b, _)| a < cut && cut < b);
        if cut < s {
            let d = bag
                .damage()
                .unwrap_or_else(|| panic!("cut {cut}: no damage reported"));
            assert_eq!(d.in_chunk, inside, "cut {cut}: {}", d.reason);
            assert_eq!(d.offset + d.unreadable_bytes, cut as u64);
            if inside {
                assert!(d.reason.contains("chunk"), "{}", d.reason);
            }
        } else {
            assert!(
                bag.damage().is_none(),
                "cut {cut} in the summary: data complete"
            );
        }
        let info = inspect::info(&bag);
        assert!(!info.finished);
        assert_eq!(info.readable_messages, n as u64);
        if k % 8 == 0 || inside && k % 3 == 0 {
            let out = dir.join(format!("r{cut}.mcap"));
            let r = repair::repair_bag(&bag, &out).expect("repair");
            assert_eq!(r.messages, n as u64);
            assert!(!r.input_finished);
            assert_eq!(r.start_ns.is_some(), n > 0);
            let metadata = cut >= chunks[0].0;
            assert_eq!(bag.metadata().len(), usize::from(metadata), "cut {cut}");
            check_repaired(&std::fs::read(&out).expect("read"), &fx, n, metadata);
            repaired += 1;
        }
    }
    assert!(repaired >= 10, "{repaired}");
    // A finished file repairs to the same messages, nothing lost.
    let bag = open(bytes).expect("open");
    let out = dir.join("whole.mcap");
    let r = repair::repair_bag(&bag, &out).expect("repair");
    assert!(r.input_finished && r.damage.is_none());
    assert_eq!(r.lost(), "nothing");
    check_repaired(
        &std::fs::read(&out).expect("read"),
        &fx,
        fx.written.len(),
        true,
    );
    // Cut inside the magic or the header record: not a readable MCAP file.
    for cut in [0, 3, 8, 12, start - 1] {
        match open(&bytes[..cut]) {
            Err(BagError::NotMcap { reason, .. }) => assert!(!reason.is_empty()),
            Err(e) => panic!("cut {cut}: {e}"),
            Ok(_) => panic!("cut {cut}: opened"),
        }
    }
}

#[test]
fn a_finished_file_with_a_corrupt_chunk_repairs_without_that_chunk() {
    let fx = fixture(25);
    let chunks = chunks(&fx.bytes);
    let (a, b, held) = chunks[3];
    let mut bytes = fx.bytes.clone();
    // Inside the compressed data, past the chunk header.
    bytes[(a + b) / 2] ^= 0x5a;
    let bag = open(&bytes).expect("open");
    assert!(bag.is_finished(), "the summary is intact");
    match bag.messages().find_map(Result::err) {
        Some(BagError::DamagedChunk { chunk, .. }) => {
            assert_eq!((chunk.offset, chunk.length), (a as u64, (b - a) as u64));
            assert_eq!(chunk.messages, Some(held as u64));
        }
        other => panic!("reading meets the bad chunk: {other:?}"),
    }
    let before: usize = chunks[..3].iter().map(|c| c.2).sum();
    let scratch = Scratch::new("bag-corrupt");
    let out = scratch.join("repaired.mcap");
    let r = repair::repair_bag(&bag, &out).expect("repair");
    assert_eq!(r.messages, (fx.written.len() - held) as u64);
    assert!(r.input_finished && !r.whole());
    assert_eq!(r.dropped_chunks.len(), 1);
    assert_eq!(r.dropped_chunks[0].offset, a as u64);
    assert!(
        r.lost().contains(&format!("damaged chunk at byte {a} ")),
        "{}",
        r.lost()
    );
    // The repaired file holds every message but those of the dropped chunk, in order.
    let out = std::fs::read(&out).expect("read");
    let got: Vec<_> = mcap::MessageStream::new(&out)
        .expect("stream")
        .map(|m| m.expect("message").data.to_vec())
        .collect();
    let want: Vec<_> = fx
        .written
        .iter()
        .enumerate()
        .filter(|(i, _)| *i < before || *i >= before + held)
        .map(|(_, w)| w.data.clone())
        .collect();
    assert_eq!(got, want);
}

/// A `Write + Seek` whose bytes stay readable after the writer is gone.
#[derive(Clone, Default)]
struct Shared(Rc<RefCell<Cursor<Vec<u8>>>>);

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Shared {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.0.borrow_mut().seek(pos)
    }
}

#[test]
fn a_writer_killed_with_a_chunk_open_loses_only_that_chunk() {
    let sink = Shared::default();
    let mut w = BagWriter::new(sink.clone(), BagOptions::default()).expect("writer");
    let t = w
        .add_topic(
            "/flapwing/state",
            "flapwing_msgs/WingState",
            flapwing::bag::qos::OfferedQos {
                reliable: false,
                depth: 10,
                transient_local: false,
            },
        )
        .expect("topic");
    let payloads: Vec<Vec<u8>> = (0..3000)
        .map(|i| cdr_bytes(&bag_common::state(i)).expect("cdr"))
        .collect();
    for (i, p) in payloads[..1000].iter().enumerate() {
        w.write(t, T0 + i as u64, T0, p).expect("write");
    }
    w.flush().expect("flush");
    for (i, p) in payloads[1000..].iter().enumerate() {
        w.write(t, T0 + 1000 + i as u64, T0, p).expect("write");
    }
    // SIGKILL: no finish, no drop.
    std::mem::forget(w);
    let bytes = sink.0.borrow().get_ref().clone();
    let bag = open(&bytes).expect("open");
    assert!(!bag.is_finished());
    assert_eq!(bag.message_count(), 1000);
    let d = bag.damage().expect("damage");
    assert!(
        d.in_chunk && d.reason.contains("never closed"),
        "{}",
        d.reason
    );
    let got: Vec<Vec<u8>> = bag.messages().map(|m| m.expect("message").data).collect();
    assert_eq!(got, payloads[..1000]);
    let scratch = Scratch::new("bag-killed");
    let out = scratch.join("repaired.mcap");
    let r = repair::repair_bag(&bag, &out).expect("repair");
    assert_eq!(r.messages, 1000);
    assert_eq!((r.start_ns, r.end_ns), (Some(T0), Some(T0 + 999)));
    assert!(r.lost().contains("never closed"), "{}", r.lost());
    let out = std::fs::read(&out).expect("read");
    let summary = mcap::Summary::read(&out).expect("read").expect("summary");
    assert_eq!(summary.stats.expect("stats").message_count, 1000);
}

#[test]
fn messages_outside_chunks_are_read_in_file_order() {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .use_chunks(false)
        .create(Cursor::new(Vec::new()))
        .expect("writer");
    let schema = flapwing::bag::schema::schema("flapwing_msgs/WingCommand").expect("schema");
    let sid = w
        .add_schema(
            "flapwing_msgs/msg/WingCommand",
            "ros2msg",
            schema.as_bytes(),
        )
        .expect("schema");
    let cid = w
        .add_channel(sid, "/cmd", "cdr", &BTreeMap::new())
        .expect("channel");
    let cmds: Vec<Vec<u8>> = (0..5)
        .map(|i| {
            cdr_bytes(&m::WingCommand {
                k_psi: i as f64,
                ..Default::default()
            })
            .expect("cdr")
        })
        .collect();
    for (i, c) in cmds.iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: cid,
            sequence: i as u32,
            log_time: 100 - i as u64,
            publish_time: 0,
        };
        w.write_to_known_channel(&header, c).expect("write");
    }
    w.finish().expect("finish");
    let bytes = w.into_inner().into_inner();
    let bag = open(&bytes).expect("open");
    assert!(bag.is_finished());
    assert_eq!(bag.chunk_count(), 0);
    let got: Vec<(u32, u64, Vec<u8>)> = bag
        .messages()
        .map(|m| {
            m.map(|m| (m.sequence, m.log_time, m.data))
                .expect("message")
        })
        .collect();
    let want: Vec<(u32, u64, Vec<u8>)> = cmds
        .iter()
        .enumerate()
        .map(|(i, c)| (i as u32, 100 - i as u64, c.clone()))
        .collect();
    assert_eq!(got, want);
    let d = bag
        .channels()
        .next()
        .expect("channel")
        .decoder()
        .expect("decoder");
    assert_eq!(
        d.decode(&cmds[3]).expect("decode").path("k_psi"),
        Some(&Value::F64(3.0))
    );
    // Cut in the middle of the third message record: two remain.
    let third = bytes
        .windows(cmds[2].len())
        .position(|w| w == cmds[2].as_slice())
        .expect("third");
    let bag = open(&bytes[..third + 3]).expect("open cut");
    assert_eq!(bag.messages().count(), 2);
    assert!(
        bag.damage()
            .expect("damage")
            .reason
            .contains("message record")
    );
}

#[test]
fn chunks_out_of_time_order_come_in_log_time_and_the_section_crc_still_holds() {
    // One message per chunk, log times falling then rising: the read visits the chunks out of
    // file order, so the data section's CRC is hashed again at the end instead of on the way.
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .chunk_size(Some(1))
        .create(Cursor::new(Vec::new()))
        .expect("writer");
    let cid = w
        .add_channel(0, "/raw", "raw", &BTreeMap::new())
        .expect("channel");
    w.write_metadata(&mcap::records::Metadata {
        name: "m".into(),
        metadata: BTreeMap::from([("key".into(), "value-1".into())]),
    })
    .expect("metadata");
    let times = [50u64, 40, 30, 60, 10, 70];
    for (i, t) in times.iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: cid,
            sequence: i as u32,
            log_time: *t,
            publish_time: *t,
        };
        w.write_to_known_channel(&header, &[i as u8; 16])
            .expect("write");
    }
    w.finish().expect("finish");
    let bytes = w.into_inner().into_inner();
    let dir = Scratch::new("bag-out-of-order");
    let path = dir.join("o.mcap");
    std::fs::write(&path, &bytes).expect("write");
    let bag = Bag::open(&path).expect("open");
    assert!(bag.chunk_count() >= times.len() as u64);
    let ch = bag.channels().next().expect("channel");
    assert_eq!((ch.first_log_time, ch.last_log_time), (Some(10), Some(70)));
    let mut read = bag.messages();
    let got: Vec<u64> = (&mut read).map(|m| m.expect("message").log_time).collect();
    assert_eq!(got, [10, 30, 40, 50, 60, 70]);
    assert_eq!(
        read.data_section().expect("crc"),
        flapwing::bag::integrity::CrcCheck::Valid
    );
    // A digit of the metadata record changed: every chunk is whole, the section is not.
    let at = bytes
        .windows(7)
        .position(|w| w == b"value-1")
        .expect("metadata");
    let mut bad = bytes.clone();
    bad[at + 6] = b'2';
    std::fs::write(&path, &bad).expect("write");
    let bag = Bag::open(&path).expect("open");
    let mut read = bag.messages();
    assert_eq!((&mut read).filter(Result::is_ok).count(), times.len());
    assert!(matches!(
        read.data_section(),
        Err(BagError::DataSection { chunks, .. }) if chunks >= 6
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_files_are_clear_errors_and_never_panic() {
    let e = Bag::open(Path::new("no/such/recording.mcap"))
        .err()
        .expect("missing");
    assert!(matches!(e, BagError::Io { .. }));
    assert!(e.to_string().contains("no/such/recording.mcap"), "{e}");
    let cases: [(&[u8], &str); 5] = [
        (b"", "0 bytes"),
        (b"\x89MC", "cut inside the magic"),
        (
            b"hello, world: this is a text file",
            "does not start with the MCAP magic",
        ),
        (mcap::MAGIC, "header"),
        (b"\x89MCAP0\r\n\x01\x40\x00", "header"),
    ];
    for (bytes, needle) in cases {
        match open(bytes) {
            Err(e @ BagError::NotMcap { .. }) => {
                let text = e.to_string();
                assert!(
                    text.contains("not an MCAP file") && text.contains(needle),
                    "{text}"
                );
                assert!(!text.contains('\n'));
            }
            Err(e) => panic!("{needle}: {e}"),
            Ok(_) => panic!("{needle}: opened"),
        }
    }
    let fx = fixture(30);
    let mut garbage = fx.bytes[..header_end(&fx.bytes)].to_vec();
    garbage.extend((0..5000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8));
    let bag = open(&garbage).expect("a header then garbage");
    assert_eq!(bag.message_count(), 0);
    assert!(bag.damage().is_some());

    // Random damage anywhere (chunks, indexes, summary, footer): an error or fewer messages.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let mut opened = 0;
    for round in 0..600 {
        let mut b = fx.bytes.clone();
        for _ in 0..rng.random_range(1..5) {
            let i = rng.random_range(0..b.len());
            b[i] = if round % 3 == 0 { 0xff } else { rng.random() };
        }
        if round % 5 == 0 {
            let cut = rng.random_range(0..b.len());
            b.truncate(cut);
        }
        let Ok(bag) = open(&b) else { continue };
        opened += 1;
        let decoders = bag.decoders();
        for msg in bag.messages() {
            let Ok(msg) = msg else { break };
            if let Some(Ok(d)) = decoders.get(&msg.channel.id) {
                let _ = d.decode(&msg.data);
            }
        }
        let _ = inspect::info(&bag);
    }
    assert!(opened > 300, "{opened}");
}
