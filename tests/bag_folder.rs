//! A split recording read as one: the same run recorded into one file and into a bag folder
//! (`--record-split-duration`'s recorder) gives the same messages, the same CSV export, the same
//! rerun, the same playlist and the same messages served to Foxglove; `inspect` sums the files;
//! a missing or damaged part is an error naming its file, or is left out with `--skip-damaged`.

mod common;

use common::flapwing;
use flapwing::bag::folder::BagSet;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::parts::Recording;
use flapwing::bag::playlist::{Playlist, Selection};
use flapwing::bag::reader::Bag;
use flapwing::bag::recorder::{Recorder, RecorderConfig, Split, TopicSpec};
use flapwing::bag::rerun::{self, RecordedRun};
use flapwing::bag::writer::BagOptions;
use flapwing::foxglove::ServerConfig;
use flapwing::foxglove::replay as fox_replay;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// (topic, sequence, log time, publish time, payload).
type Msg = (String, u32, u64, u64, Vec<u8>);

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flapwing-folder-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn messages(r: &impl Recording) -> Vec<Msg> {
    let parts = r.parts();
    parts
        .read(ReadOptions::default())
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

/// Records the messages of `source` again through the node's recorder, at `path`, split into a
/// folder when `split` is active; returns the files written.
fn record_again(source: &Bag, path: &Path, split: Split) -> Vec<PathBuf> {
    let mut channels: Vec<_> = source.channels().collect();
    channels.sort_by_key(|c| c.id);
    let topics: Vec<TopicSpec> = channels
        .iter()
        .map(|c| {
            let (pkg, ty) = c.schema_name().split_once("/msg/").expect("pkg/msg/Type");
            let type_name: &'static str = Box::leak(format!("{pkg}/{ty}").into_boxed_str());
            let qos = c.qos().expect("recorded QoS");
            (c.topic.clone(), type_name, qos)
        })
        .collect();
    let meta: Vec<(String, BTreeMap<String, String>)> = source
        .metadata()
        .iter()
        .map(|m| (m.name.clone(), m.entries.clone()))
        .collect();
    let config = RecorderConfig {
        path: path.to_path_buf(),
        options: BagOptions::default(),
        flush_interval: Duration::from_millis(5),
        split,
    };
    let (rec, ids) = Recorder::start(config, &topics, &meta).expect("recorder");
    let h = rec.handle();
    for m in source.messages() {
        let m = m.expect("message");
        let i = channels
            .iter()
            .position(|c| c.id == m.channel.id)
            .expect("channel");
        assert!(h.record(ids[i], m.log_time, m.publish_time, m.data));
    }
    drop(h);
    let report = rec.finish();
    assert_eq!(report.error, None);
    assert_eq!(report.lost, 0);
    report.files
}

struct Recorded {
    dir: PathBuf,
    file: PathBuf,
    folder: PathBuf,
    parts: Vec<PathBuf>,
}

/// bags/live-tuning.mcap (commands, a parameter change, a reset) recorded again whole and in
/// parts of a quarter of its span.
fn recorded(tag: &str) -> Recorded {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("bags/live-tuning.mcap");
    let bag = Bag::open(&source).expect("sample recording");
    let (a, b) = bag.time_span().expect("messages");
    let dir = dir(tag);
    let file = dir.join("whole.mcap");
    let folder = dir.join("run");
    record_again(&bag, &file, Split::default());
    let parts = record_again(
        &bag,
        &folder,
        Split {
            max_bytes: None,
            max_duration: Some(Duration::from_nanos((b - a) / 4 + 1)),
        },
    );
    assert!(parts.len() >= 4, "{} parts", parts.len());
    Recorded {
        dir,
        file,
        folder,
        parts,
    }
}

#[test]
fn a_folder_reads_as_the_unsplit_recording() {
    let r = recorded("same");
    let whole = Bag::open(&r.file).expect("whole");
    let set = BagSet::open(&r.folder, false).expect("folder");
    assert_eq!(set.bags().len(), r.parts.len());
    assert_eq!(
        set.listing().map(|l| l.from_metadata_yaml),
        Some(true),
        "the recorder's metadata.yaml gives the order"
    );
    let (one, split) = (messages(&whole), messages(&set));
    assert_eq!(one.len() as u64, whole.message_count());
    assert!(one == split, "the folder's messages differ from the file's");
    let source = Bag::open(&Path::new(env!("CARGO_MANIFEST_DIR")).join("bags/live-tuning.mcap"))
        .expect("source");
    assert!(messages(&source) == split, "recorded again as recorded");

    // The same topics, counts and spans.
    let (p1, p2) = (whole.parts(), set.parts());
    let table = |p: &flapwing::bag::parts::Parts| -> Vec<_> {
        p.channels()
            .map(|c| {
                (
                    c.topic.clone(),
                    c.schema_name().to_owned(),
                    c.message_count,
                    c.first_log_time,
                    c.last_log_time,
                )
            })
            .collect()
    };
    assert_eq!(table(&p1), table(&p2));
    assert_eq!(p1.time_span(), p2.time_span());

    // Exported: the same CSV files, byte for byte.
    let (e1, e2) = (r.dir.join("csv-whole"), r.dir.join("csv-folder"));
    let a = flapwing::bag::export::export_csv(&whole, &e1, None, ReadOptions::default())
        .expect("export file");
    let b = flapwing::bag::export::export_csv(&set, &e2, None, ReadOptions::default())
        .expect("export folder");
    assert_eq!(a.topics.len(), b.topics.len());
    assert!(!a.topics.is_empty());
    for (x, y) in a.topics.iter().zip(&b.topics) {
        assert_eq!(
            (&x.topic, x.messages, x.columns),
            (&y.topic, y.messages, y.columns)
        );
        let (fx, fy) = (
            std::fs::read(&x.file).expect("csv"),
            std::fs::read(&y.file).expect("csv"),
        );
        assert!(fx == fy, "{}: the CSV files differ", x.topic);
    }

    // Rerun: the run recorded across parts reruns bit for bit, as the one file does.
    let run1 = RecordedRun::from_bag(&whole, ReadOptions::default()).expect("run");
    let run2 = RecordedRun::from_bag(&set, ReadOptions::default()).expect("run");
    assert!(run2.truncated.is_none());
    let (r1, r2) = (
        rerun::rerun(&run1).expect("rerun"),
        rerun::rerun(&run2).expect("rerun"),
    );
    assert_eq!(r1, r2);
    assert!(r2.reproduced(0.0), "{r2:?}");
    assert!(r2.controls_applied >= 8, "{} controls", r2.controls_applied);

    // Replay: the same messages in the same order, on the same channels.
    let all = Selection {
        topics: Some(p1.channels().map(|c| c.topic.clone()).collect()),
        ..Selection::default()
    };
    let (l1, l2) = (
        Playlist::new(&whole, &all).expect("playlist"),
        Playlist::new(&set, &all).expect("playlist"),
    );
    assert_eq!((l1.count, l1.first), (l2.count, l2.first));
    let played = |l: &Playlist| -> Vec<(String, u64, Vec<u8>)> {
        let channels = l.ros_channels().expect("DDS channels");
        l.read()
            .map(|m| {
                let m = m.expect("message");
                let ch = &channels[&m.channel.id];
                (ch.topic.clone(), m.log_time, ch.cdr(&m.data).expect("cdr"))
            })
            .collect()
    };
    assert!(played(&l1) == played(&l2), "the replays differ");
    let _ = std::fs::remove_dir_all(&r.dir);
}

#[test]
fn inspect_sums_the_files_and_verifies_each() {
    let r = recorded("inspect");
    let whole = Bag::open(&r.file).expect("whole");
    let folder = r.folder.to_str().expect("path");
    let o = flapwing(&["inspect", "--verify", "--json", folder]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["messages"].as_u64(), Some(whole.message_count()));
    assert_eq!(
        v["metadata_yaml_messages"].as_u64(),
        Some(whole.message_count())
    );
    assert_eq!(v["order"], "metadata.yaml");
    let files = v["files"].as_array().expect("files");
    assert_eq!(files.len(), r.parts.len());
    for (f, p) in files.iter().zip(&r.parts) {
        assert_eq!(f["file"].as_str(), p.to_str());
        assert_eq!(f["finished"], true);
        assert!(f["verification"]["chunks_whole"].as_u64() > Some(0));
    }
    let info = flapwing::bag::inspect::info(&whole);
    let topics = v["topics"].as_array().expect("topics");
    assert_eq!(topics.len(), info.topics.len());
    for (t, u) in topics.iter().zip(&info.topics) {
        assert_eq!(t["name"].as_str(), Some(u.name.as_str()));
        assert_eq!(t["messages"].as_u64(), Some(u.messages));
    }
    let text = flapwing(&["inspect", folder]);
    let out = String::from_utf8_lossy(&text.stdout);
    assert!(out.contains("(as metadata.yaml says)"), "{out}");
    for p in &r.parts {
        assert!(out.contains(p.to_str().expect("path")), "{out}");
    }
    let _ = std::fs::remove_dir_all(&r.dir);
}

#[test]
fn a_missing_or_damaged_part_is_named() {
    let r = recorded("missing");
    let folder = r.folder.to_str().expect("path");
    let gone = &r.parts[1];
    std::fs::rename(gone, r.dir.join("aside.mcap")).expect("move a part away");
    let name = gone.file_name().and_then(|n| n.to_str()).expect("name");
    for args in [
        vec!["inspect", folder],
        vec![
            "export",
            folder,
            "--csv",
            r.dir.join("x").to_str().expect("p"),
        ],
        vec!["replay", "--to-node", folder],
    ] {
        let o = flapwing(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(name) && err.contains("listed in") && err.contains("missing"),
            "{args:?}: {err}"
        );
    }
    // Damaged (not an MCAP file any more): named, and left out with --skip-damaged.
    std::fs::write(gone, b"not an mcap file").expect("write");
    let o = flapwing(&["replay", "--to-node", folder]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(name));
    let set = BagSet::open(&r.folder, true).expect("skipping");
    assert_eq!(set.left_out().len(), 1);
    assert!(set.left_out()[0].file.ends_with(name));
    let run = RecordedRun::from_bag(&set, ReadOptions::skipping(true)).expect("run");
    assert!(
        run.truncated
            .as_deref()
            .is_some_and(|t| t.contains("left out")),
        "{:?}",
        run.truncated
    );
    let report = rerun::rerun(&run).expect("rerun");
    assert!(
        report.reproduced(0.0),
        "what comes before the gap reruns: {report:?}"
    );
    let o = flapwing(&["replay", "--to-node", "--skip-damaged", folder]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("skipped") && err.contains(name), "{err}");
    let _ = std::fs::remove_dir_all(&r.dir);
}

#[test]
fn without_metadata_yaml_the_files_are_read_in_name_order() {
    let r = recorded("noyaml");
    let whole = Bag::open(&r.file).expect("whole");
    std::fs::remove_file(r.folder.join("metadata.yaml")).expect("remove");
    let set = BagSet::open(&r.folder, false).expect("folder");
    assert_eq!(set.listing().map(|l| l.from_metadata_yaml), Some(false));
    let files: Vec<&Path> = set.bags().iter().map(|b| b.path()).collect();
    assert_eq!(
        files,
        r.parts.iter().map(|p| p.as_path()).collect::<Vec<_>>()
    );
    assert!(messages(&whole) == messages(&set));
    let empty = r.dir.join("empty");
    std::fs::create_dir_all(&empty).expect("dir");
    let o = flapwing(&["inspect", empty.to_str().expect("p")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("neither a metadata.yaml nor .mcap"));
    let _ = std::fs::remove_dir_all(&r.dir);
}

/// Every message `replay --foxglove` serves from `recording`, as (topic, log time, payload), in
/// the order received, a client subscribed to every channel until the server closes.
fn served(recording: &(impl Recording + Sync)) -> Vec<(String, u64, Vec<u8>)> {
    use futures::{SinkExt, StreamExt};
    use tokio_tungstenite::tungstenite::Message;
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    let config = fox_replay::ReplayConfig {
        rate: 20.0,
        repeat: false,
        topics: None,
        start: 0.0,
        duration: None,
        delay: 0.0,
        wait_subscriber: true,
        read: ReadOptions::default(),
        server: ServerConfig {
            addr: "127.0.0.1:0".parse().expect("addr"),
            // The whole recording: nothing is dropped however busy the machine is.
            queue: 1 << 20,
            ..ServerConfig::default()
        },
    };
    let stop = AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|s| {
        let replay = s.spawn(|| {
            fox_replay::run(recording, &config, &stop, move |a| {
                let _ = tx.send(a);
            })
        });
        let addr = rx.recv_timeout(Duration::from_secs(60)).expect("serving");
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime");
        let got = rt.block_on(async {
            let mut req = format!("ws://{addr}")
                .into_client_request()
                .expect("request");
            req.headers_mut().insert(
                "sec-websocket-protocol",
                "foxglove.websocket.v1".parse().expect("header"),
            );
            let (mut ws, _) = tokio_tungstenite::connect_async(req)
                .await
                .expect("connects");
            let mut topics: BTreeMap<u64, String> = BTreeMap::new();
            let mut got = Vec::new();
            while let Some(m) = ws.next().await {
                match m.expect("no error") {
                    Message::Text(t) => {
                        let v: serde_json::Value = serde_json::from_str(&t).expect("json");
                        if v["op"] != "advertise" {
                            continue;
                        }
                        let mut subs = Vec::new();
                        for c in v["channels"].as_array().expect("channels") {
                            let id = c["id"].as_u64().expect("id");
                            topics.insert(id, c["topic"].as_str().expect("topic").to_owned());
                            subs.push(serde_json::json!({"id": id, "channelId": id}));
                        }
                        let sub = serde_json::json!({"op": "subscribe", "subscriptions": subs});
                        ws.send(Message::Text(sub.to_string().into()))
                            .await
                            .expect("send");
                    }
                    Message::Binary(b) if b.first() == Some(&0x01) => {
                        let sub = u32::from_le_bytes(b[1..5].try_into().expect("4"));
                        let log_time = u64::from_le_bytes(b[5..13].try_into().expect("8"));
                        got.push((topics[&(sub as u64)].clone(), log_time, b[13..].to_vec()));
                    }
                    Message::Close(_) => break,
                    _ => {}
                }
            }
            got
        });
        let summary = replay.join().expect("replay thread").expect("replay");
        assert_eq!(
            summary.played as usize,
            got.len(),
            "every played message arrived"
        );
        assert_eq!(summary.clients.dropped, 0);
        got
    })
}

#[test]
fn replay_foxglove_serves_a_folder_as_the_unsplit_recording() {
    let r = recorded("foxglove");
    let whole = served(&Bag::open(&r.file).expect("file"));
    let split = served(&BagSet::open(&r.folder, false).expect("folder"));
    assert!(whole.len() > 1000, "{} messages", whole.len());
    // What the node received is not served by default; what it published all is.
    assert!(whole.iter().all(|(t, _, _)| !t.ends_with("/command")));
    assert_eq!(split, whole);
    let _ = std::fs::remove_dir_all(&r.dir);
}
