//! Damage at random offsets of a golden recording (`bags/hover-b3.mcap`): in the header, a
//! chunk's compressed data, a message index, the summary, the footer, or anywhere, with many
//! deterministic seeds. Whatever is hit: no panic; every message any read gives out is one of
//! the undamaged file's, byte for byte; the damage is always reported (an error, a failed CRC,
//! an unusable summary); and a read that skips damage gives exactly the messages of the
//! undamaged chunks, in order. Exported CSV rows are checked against the undamaged file's rows,
//! and a rerun of the readable part reproduces it bit for bit.

mod bag_common;

use bag_common::parse_csv;
use flapwing::bag::BagError;
use flapwing::bag::export;
use flapwing::bag::integrity::CrcCheck;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::reader::Bag;
use flapwing::bag::rerun::{self, RecordedRun};
use rand::{Rng, SeedableRng};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// (topic, sequence, log time, publish time, payload).
type Msg = (String, u32, u64, u64, Vec<u8>);

struct Golden {
    bytes: Vec<u8>,
    /// Chunk record offset -> its messages in file order.
    chunks: BTreeMap<u64, Vec<Msg>>,
    /// Byte ranges of the parts the cases aim at.
    header: (usize, usize),
    bodies: Vec<(usize, usize)>,
    indexes: Vec<(usize, usize)>,
    summary: (usize, usize),
    footer: (usize, usize),
}

fn golden_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("bags/hover-b3.mcap")
}

fn golden() -> Golden {
    let bytes = std::fs::read(golden_path()).expect("golden bag");
    let summary = mcap::Summary::read(&bytes).expect("read").expect("summary");
    let mut chunks = BTreeMap::new();
    let mut bodies = Vec::new();
    let mut indexes = Vec::new();
    for c in &summary.chunk_indexes {
        let msgs: Vec<Msg> = summary
            .stream_chunk(&bytes, c)
            .expect("chunk")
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
        chunks.insert(c.chunk_start_offset, msgs);
        let start = c.compressed_data_offset().expect("offset") as usize;
        bodies.push((start, start + c.compressed_size as usize));
        let at = (c.chunk_start_offset + c.chunk_length) as usize;
        indexes.push((at, at + c.message_index_length as usize));
    }
    let footer = mcap::read::footer(&bytes).expect("footer");
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[9..17]);
    let header_end = 8 + 9 + u64::from_le_bytes(len) as usize;
    let footer_at = bytes.len() - 8 - 29;
    Golden {
        header: (8, header_end),
        bodies,
        indexes,
        summary: (footer.summary_start as usize, footer_at),
        footer: (footer_at, bytes.len()),
        chunks,
        bytes,
    }
}

impl Golden {
    /// The messages of the chunks `keep` accepts, in the order a read gives them: log time,
    /// ties in file order.
    fn expected(&self, keep: impl Fn(u64) -> bool) -> Vec<Msg> {
        let mut all: Vec<Msg> = self
            .chunks
            .iter()
            .filter(|(o, _)| keep(**o))
            .flat_map(|(_, m)| m.iter().cloned())
            .collect();
        all.sort_by_key(|m| m.2);
        all
    }
}

/// Damages `bytes` at a random place in the part `region` names; returns where.
fn damage(g: &Golden, rng: &mut rand_chacha::ChaCha8Rng, region: usize) -> (Vec<u8>, usize) {
    let pick = |rng: &mut rand_chacha::ChaCha8Rng, (a, b): (usize, usize)| rng.random_range(a..b);
    let mut b = g.bytes.clone();
    let at = match region {
        0 => pick(rng, g.header),
        1 => {
            let i = rng.random_range(0..g.bodies.len());
            pick(rng, g.bodies[i])
        }
        2 => {
            let i = rng.random_range(0..g.indexes.len());
            pick(rng, g.indexes[i])
        }
        3 => pick(rng, g.summary),
        4 => pick(rng, g.footer),
        _ => rng.random_range(0..b.len()),
    };
    // The header record is 60 bytes: a byte or two there, so that many cases still open.
    let most = if region == 0 { 2 } else { 64 };
    let n = rng.random_range(1..=most).min(b.len() - at);
    for x in &mut b[at..at + n] {
        // Never the same byte: every case is real damage.
        *x ^= rng.random_range(1..=255u8);
    }
    (b, at)
}

fn read(bag: &Bag, options: ReadOptions) -> (Vec<Msg>, Option<BagError>, Vec<u64>) {
    let mut out = Vec::new();
    let mut it = bag.read(options);
    let mut error = None;
    for m in &mut it {
        match m {
            Ok(m) => out.push((
                m.topic().to_owned(),
                m.sequence,
                m.log_time,
                m.publish_time,
                m.data,
            )),
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    let skipped = it.skipped().iter().map(|c| c.offset).collect();
    if error.is_none()
        && let Err(e) = it.data_section()
    {
        error = Some(e);
    }
    (out, error, skipped)
}

/// Per CSV file: its rows as column -> cell, keyed by (log time, publish time, sequence).
type Rows = BTreeMap<String, BTreeMap<Vec<String>, BTreeMap<String, String>>>;

fn csv_rows(dir: &Path) -> Rows {
    let mut out = Rows::new();
    for e in std::fs::read_dir(dir).expect("dir") {
        let p = e.expect("entry").path();
        let mut rows = parse_csv(&std::fs::read_to_string(&p).expect("csv"));
        let header = rows.remove(0);
        let name = p.file_name().expect("name").to_string_lossy().into_owned();
        let table = out.entry(name).or_default();
        for r in rows {
            let cells: BTreeMap<String, String> = header.iter().cloned().zip(r.clone()).collect();
            table.insert(r[..3].to_vec(), cells);
        }
    }
    out
}

#[test]
fn damage_anywhere_is_reported_and_never_read_as_data() {
    let g = golden();
    let all = g.expected(|_| true);
    let known: HashSet<&Msg> = all.iter().collect();
    let dir = std::env::temp_dir().join(format!("flapwing-bag-damage-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let whole_bag = Bag::from_bytes(&golden_path(), g.bytes.clone()).expect("open");
    export::export_csv(&whole_bag, &dir.join("whole"), None, ReadOptions::default())
        .expect("export");
    let whole_rows = csv_rows(&dir.join("whole"));

    let mut by_region = [0usize; 6];
    let mut stopped = 0;
    for seed in 0..360u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let region = (seed % 6) as usize;
        let (bytes, at) = damage(&g, &mut rng, region);
        let what = format!("seed {seed}, region {region}, byte {at}");
        // Odd seeds read from a file, as the commands do; even ones from memory.
        let opened = if seed % 2 == 1 {
            std::fs::create_dir_all(&dir).expect("dir");
            let file = dir.join("damaged.mcap");
            std::fs::write(&file, &bytes).expect("write");
            Bag::open(&file)
        } else {
            Bag::from_bytes(Path::new("damaged.mcap"), bytes)
        };
        let bag = match opened {
            Ok(bag) => bag,
            Err(e) => {
                // Not openable at all: the header record was hit, and said so.
                assert!(matches!(e, BagError::NotMcap { .. }), "{what}: {e}");
                assert_eq!(region.min(1), 0, "{what}: {e}");
                continue;
            }
        };
        by_region[region] += 1;
        let _ = flapwing::bag::inspect::info(&bag);

        // Stopping at damage: what was given out is the file's own, and the read is stopped
        // or the damage is reported otherwise.
        let (msgs, error, _) = read(&bag, ReadOptions::default());
        assert!(
            msgs.iter().all(|m| known.contains(m)),
            "{what}: a message not in the file"
        );
        let reported = error.is_some()
            || bag.summary_error().is_some()
            || !bag.is_finished()
            || !bag.damaged_chunks().is_empty()
            || bag.data_section_crc().is_invalid()
            || bag.summary_crc().is_invalid();
        assert!(reported, "{what}: damage not reported");
        if let Some(e) = &error {
            stopped += 1;
            let text = e.to_string();
            assert!(e.is_damage(), "{what}: {text}");
            assert!(!text.contains('\n'), "{what}: {text}");
            if let BagError::DamagedChunk { chunk, .. } = e {
                assert!(g.chunks.contains_key(&chunk.offset), "{what}: {chunk}");
            }
        } else {
            assert_eq!(msgs, all, "{what}: a clean read must give every message");
        }
        if region == 1 {
            // A chunk's data hit: the read stops at that chunk, never decodes it.
            let chunk = *g.chunks.range(..=at as u64).next_back().expect("chunk").0;
            match &error {
                Some(BagError::DamagedChunk { chunk: c, .. }) => assert_eq!(c.offset, chunk),
                other => panic!("{what}: {other:?}"),
            }
        }

        // Skipping damage: exactly the messages of the chunks not skipped (and before an
        // unreadable end), in order.
        let mut it = bag.read(ReadOptions::skipping(true));
        let got: Vec<Msg> = (&mut it)
            .map(|m| {
                let m = m.unwrap_or_else(|e| panic!("{what}: {e}"));
                (
                    m.topic().to_owned(),
                    m.sequence,
                    m.log_time,
                    m.publish_time,
                    m.data,
                )
            })
            .collect();
        let skipped: HashSet<u64> = it.skipped().iter().map(|c| c.offset).collect();
        let end = it.lost().or(bag.damage()).map_or(u64::MAX, |d| d.offset);
        assert!(it.data_section().is_ok());
        let want = g.expected(|o| !skipped.contains(&o) && o < end);
        assert_eq!(got.len(), want.len(), "{what}");
        assert!(got == want, "{what}: the undamaged chunks differ");
        if region == 1 {
            assert_eq!(skipped.len(), 1, "{what}");
        }

        if seed % 12 == 1 {
            // Export with and without skipping: no row that is not the undamaged file's.
            let out = dir.join(format!("s{seed}"));
            let stop = export::export_csv(&bag, &out, None, ReadOptions::default());
            assert_eq!(stop.is_err(), error.is_some(), "{what}");
            if stop.is_err() {
                assert!(!out.exists(), "{what}: a stopped export wrote files");
            }
            let r = export::export_csv(&bag, &out, None, ReadOptions::skipping(true))
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            let rows = csv_rows(&out);
            let n: usize = rows.values().map(BTreeMap::len).sum();
            assert_eq!(n, want.len(), "{what}");
            // Every cell is the undamaged file's (a column only longer messages had is empty).
            for (f, table) in &rows {
                for (key, cells) in table {
                    let whole = &whole_rows[f][key];
                    for (col, v) in cells {
                        assert_eq!(
                            whole.get(col).map_or("", String::as_str),
                            v,
                            "{what}: {f} {key:?} {col}"
                        );
                    }
                }
            }
            assert_eq!(r.skipped_chunks.len(), skipped.len());
            let _ = std::fs::remove_dir_all(&out);
        }
        if seed % 30 == 7 {
            // The readable part reruns bit for bit.
            let run = RecordedRun::from_bag(&bag, ReadOptions::skipping(true))
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            let report = rerun::rerun(&run).expect("rerun");
            assert!(report.reproduced(0.0), "{what}: {report:?}");
            assert!(report.topics.iter().all(|t| t.compared == t.recorded));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(by_region[0] >= 10, "{by_region:?}");
    assert!(by_region[1..].iter().all(|&n| n >= 55), "{by_region:?}");
    assert!(stopped > 150, "{stopped}");
}

#[test]
fn section_crcs_are_checked() {
    let g = golden();
    let bag = Bag::from_bytes(&golden_path(), g.bytes.clone()).expect("open");
    assert_eq!(bag.summary_crc(), CrcCheck::Valid);
    assert_eq!(bag.data_section_crc(), CrcCheck::Valid);
    // A metadata record's value changed: only the data section's CRC covers it, and a rerun
    // takes its parameters from it, so a read stops.
    let at = g
        .bytes
        .windows(9)
        .position(|w| w == b"\"k_theta\"")
        .expect("wing parameters in the metadata");
    let mut b = g.bytes.clone();
    let digit = b[at + 10..]
        .iter()
        .position(u8::is_ascii_digit)
        .expect("digit")
        + at
        + 10;
    b[digit] = if b[digit] == b'9' { b'8' } else { b[digit] + 1 };
    let bag = Bag::from_bytes(Path::new("meta.mcap"), b).expect("open");
    assert!(bag.is_finished());
    assert!(bag.data_section_crc().is_invalid());
    match RecordedRun::from_bag(&bag, ReadOptions::default()) {
        Err(e @ BagError::DataSection { .. }) => {
            assert!(e.to_string().contains("metadata"), "{e}");
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    // Asked to go on, it reads every message and says the CRC fails.
    let run = RecordedRun::from_bag(&bag, ReadOptions::skipping(true)).expect("skip");
    assert!(run.data_section.is_invalid() && run.skipped.is_empty());

    // The summary's CRC fails: the file is read record by record, every message still there.
    let mut b = g.bytes.clone();
    b[g.summary.0 + 40] ^= 0x10;
    let bag = Bag::from_bytes(Path::new("summary.mcap"), b).expect("open");
    assert!(bag.summary_crc().is_invalid());
    assert!(!bag.is_finished() && bag.has_footer());
    assert!(bag.summary_error().is_some_and(|e| e.contains("CRC")));
    let (msgs, error, _) = read(&bag, ReadOptions::default());
    assert!(error.is_none(), "{error:?}");
    assert_eq!(msgs, g.expected(|_| true));
}
