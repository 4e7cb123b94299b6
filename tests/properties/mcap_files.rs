//! The MCAP reader ([`Bag`]) on mutated files: the recordings of bags/ and small files written
//! by our own writer (zstd, lz4 and uncompressed chunks), with bits flipped, cut short, and
//! with pieces of another file spliced in (a chunk of one recording inside another). Opening,
//! `inspect` (info and `--verify`), reading the messages (stopping at damage and skipping it)
//! and `export` give an error or a result, never a panic; what they allocate is bounded by the
//! file: linear in its length, plus one chunk as large as the reader's own plausibility rule
//! lets a chunk's declared compression expand (`bag::chunk::plausible`).

use super::alloc::peak;
use flapwing::bag::chunk::MAX_CHUNK_BYTES;
use flapwing::bag::export;
use flapwing::bag::inspect;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::reader::Bag;
use flapwing::bag::writer::{BagOptions, BagWriter, Compression, cdr_bytes};
use flapwing::model::{WingModel, WingParameters};
use flapwing::msgs::convert::{self, Frames};
use flapwing::msgs::streams::Stream;
use flapwing::realtime::{Engine, EngineConfig};
use proptest::collection::vec;
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// What any read may hold besides (decoders, the report's texts, the CSV writers' buffers).
const BASE_BYTES: usize = 16 << 20;
/// Bytes held per byte of the file: the index of every chunk and message, the summary.
const BYTES_PER_FILE_BYTE: usize = 16;

struct Source {
    name: &'static str,
    bytes: Vec<u8>,
    /// The largest expansion a chunk of this file's compressions may declare (chunk.rs).
    max_ratio: usize,
}

/// A recording of the node's shape written by our writer, in small chunks.
fn written(compression: Compression) -> Vec<u8> {
    let mut engine = Engine::new(
        WingModel::new(WingParameters::default()).expect("the default wing"),
        EngineConfig::default(),
    );
    let frames = Frames::new("flapwing");
    let options = BagOptions {
        compression,
        chunk_size: 2048,
    };
    let mut w = BagWriter::new(Cursor::new(Vec::new()), options).expect("writer");
    w.write_metadata(
        "flapwing",
        BTreeMap::from([(
            "source".to_owned(),
            "tests/properties/mcap_files.rs".to_owned(),
        )]),
    )
    .expect("metadata");
    let streams = [Stream::State, Stream::Aero, Stream::Power, Stream::Tf];
    let ids: Vec<_> = streams
        .iter()
        .map(|s| {
            w.add_topic(&s.topic("/flapwing"), s.type_name(), s.qos())
                .expect("topic")
        })
        .collect();
    for i in 0..60u64 {
        for _ in 0..48 {
            engine.step();
        }
        let s = engine.sample();
        let ns = i as i64 * 1_000_000;
        let payloads = [
            cdr_bytes(&convert::wing_state(&s, ns, &frames)).expect("cdr"),
            cdr_bytes(&convert::wing_aero(&s, ns, &frames)).expect("cdr"),
            cdr_bytes(&convert::wing_power(&s, ns, &frames)).expect("cdr"),
            cdr_bytes(&convert::transform(&s, ns, &frames)).expect("cdr"),
        ];
        for (id, p) in ids.iter().zip(&payloads) {
            w.write(*id, ns as u64, ns as u64, p).expect("write");
        }
        if i % 20 == 19 {
            w.flush().expect("flush");
        }
    }
    w.finish().expect("finish").1.into_inner()
}

fn sources() -> &'static [Source] {
    static S: OnceLock<Vec<Source>> = OnceLock::new();
    S.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("bags");
        let mut out: Vec<Source> = ["hover-b3.mcap", "live-tuning.mcap", "simulate-b3.mcap"]
            .into_iter()
            .map(|name| Source {
                name,
                bytes: std::fs::read(dir.join(name)).expect("a recording of bags/"),
                max_ratio: 65_536,
            })
            .collect();
        for (name, c, max_ratio) in [
            ("written-zstd", Compression::Zstd, 65_536),
            ("written-lz4", Compression::Lz4, 256),
            ("written-none", Compression::None, 1),
        ] {
            out.push(Source {
                name,
                bytes: written(c),
                max_ratio,
            });
        }
        out
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Flip bit `.1` of the byte at `.0` (modulo the length).
    Flip(usize, u8),
    /// Keep the first `.0` bytes (modulo the length).
    Truncate(usize),
    /// Replace `len` bytes at `at` by `len` bytes of source `from` at `from_at`.
    Splice {
        at: usize,
        from: usize,
        from_at: usize,
        len: usize,
    },
    /// Insert `len` bytes of source `from` at `from_at` before `at`.
    Insert {
        at: usize,
        from: usize,
        from_at: usize,
        len: usize,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0u8..8).prop_map(|(a, b)| Mutation::Flip(a, b)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
        2 => (any::<usize>(), any::<usize>(), any::<usize>(), 1usize..4096)
            .prop_map(|(at, from, from_at, len)| Mutation::Splice { at, from, from_at, len }),
        1 => (any::<usize>(), any::<usize>(), any::<usize>(), 1usize..4096)
            .prop_map(|(at, from, from_at, len)| Mutation::Insert { at, from, from_at, len }),
    ]
}

fn apply(mut b: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    let all = sources();
    for m in mutations {
        if b.is_empty() {
            break;
        }
        match *m {
            Mutation::Flip(at, bit) => {
                let n = b.len();
                b[at % n] ^= 1 << bit;
            }
            Mutation::Truncate(at) => b.truncate(at % b.len()),
            Mutation::Splice {
                at,
                from,
                from_at,
                len,
            }
            | Mutation::Insert {
                at,
                from,
                from_at,
                len,
            } => {
                let src = &all[from % all.len()].bytes;
                let s = from_at % src.len();
                let piece = &src[s..(s + len).min(src.len())];
                let at = at % b.len();
                if matches!(m, Mutation::Splice { .. }) {
                    let end = (at + piece.len()).min(b.len());
                    b.splice(at..end, piece.iter().copied());
                } else {
                    b.splice(at..at, piece.iter().copied());
                }
            }
        }
    }
    b
}

fn scratch() -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    std::env::temp_dir().join(format!(
        "flapwing-prop-mcap-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Everything the commands do with a file, from memory: open, inspect, verify, read (stopping
/// and skipping), export. Returns whether it opened.
fn read_everything(bytes: Vec<u8>, out: &Path) -> bool {
    let Ok(bag) = Bag::from_bytes(Path::new("mutated.mcap"), bytes) else {
        return false;
    };
    let _ = inspect::info(&bag);
    let _ = inspect::verify(&bag);
    for skip in [false, true] {
        let mut it = bag.read(ReadOptions::skipping(skip));
        for m in it.by_ref() {
            if m.is_err() {
                break;
            }
        }
        let _ = it.data_section();
    }
    let _ = export::export_csv(&bag, out, None, ReadOptions::skipping(true));
    true
}

fn check(source: usize, mutations: &[Mutation]) -> Result<(), TestCaseError> {
    let src = &sources()[source % sources().len()];
    let bytes = apply(src.bytes.clone(), mutations);
    let len = bytes.len();
    let out = scratch();
    let (_, held) = peak(|| read_everything(bytes, &out));
    let _ = std::fs::remove_dir_all(&out);
    let chunk_allowance = (src.max_ratio.saturating_mul(len)).min(MAX_CHUNK_BYTES as usize);
    let bound = BASE_BYTES + BYTES_PER_FILE_BYTE * len + chunk_allowance;
    prop_assert!(
        held <= bound,
        "{}: {} bytes after {:?}: {} bytes held, bound {}",
        src.name,
        len,
        mutations,
        held,
        bound
    );
    Ok(())
}

#[test]
fn the_sources_read_whole() {
    for s in sources() {
        let bag = Bag::from_bytes(Path::new(s.name), s.bytes.clone()).expect("opens");
        assert!(bag.is_finished(), "{}", s.name);
        assert!(inspect::verify(&bag).whole(), "{}", s.name);
        assert!(bag.messages().all(|m| m.is_ok()), "{}", s.name);
    }
}

proptest! {
    // The recordings of bags/ are up to 1.4 MB: each case reads one five times over.
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn mutated_recordings_give_an_error_or_a_result(source in 0usize..3, mutations in vec(mutation(), 1..4)) {
        check(source, &mutations)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn mutated_files_of_our_writer_give_an_error_or_a_result(source in 3usize..6, mutations in vec(mutation(), 1..4)) {
        check(source, &mutations)?;
    }
}
