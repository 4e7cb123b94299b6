//! `flapwing export --csv`: one CSV file per topic, every message a row, every leaf of the
//! decoded message a column, decoded from the file's own schemas (any ROS 2 recording).
//!
//! Columns are the flattened field paths (`header.stamp.sec`, `angular_velocity.x`, array
//! elements by index: `amplitude.0`, `points.3.x`), after `log_time_ns,publish_time_ns,sequence`.
//! Variable-length arrays make the column set vary between messages: the header is the union
//! over the topic's messages, each new column placed after its predecessor in the message that
//! first has it (so `points.5.*` follows `points.4.*`), and a message with fewer elements leaves
//! those cells empty. Finding the union takes a first pass over the file; the column layout of
//! each distinct shape (the lengths of its sequences) is computed once, so the second pass
//! writes cells without building a name per cell.
//!
//! Floats are written with Rust's shortest round-trip form (`{:?}`: `0.1`, `1e-300`, `inf`,
//! `NaN`), so parsing a cell gives back the recorded bits; f32 fields are written as f32.

use super::BagError;
use super::dynamic::{Decoder, Value};
use super::integrity::{CrcCheck, DamagedChunk};
use super::messages::ReadOptions;
use super::parts::{Parts, Recording};
use super::reader::{BagMessage, ChannelInfo, Damage};
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A topic written to a CSV file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ExportedTopic {
    pub topic: String,
    pub type_name: String,
    pub file: PathBuf,
    pub messages: u64,
    /// Field columns (after the three time/sequence columns).
    pub columns: usize,
}

/// A topic that could not be exported (not CDR, no ros2msg schema, unsupported field).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SkippedTopic {
    pub topic: String,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize)]
pub struct ExportReport {
    pub topics: Vec<ExportedTopic>,
    pub skipped: Vec<SkippedTopic>,
    /// Damaged chunks left out (only when asked to skip them).
    pub skipped_chunks: Vec<DamagedChunk>,
    /// The unreadable end of a finished file, left out (only when asked to skip damage).
    pub lost: Option<Damage>,
    /// The data section's CRC, checked after the first pass.
    pub data_section: CrcCheck,
}

/// `/flapwing/state` → `flapwing_state.csv` (characters other than letters, digits, `-` and
/// `_` become `_`).
pub fn csv_file_name(topic: &str) -> String {
    let stem: String = topic
        .trim_start_matches('/')
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{}.csv", if stem.is_empty() { "root" } else { &stem })
}

/// A leaf of a decoded message, in column order.
enum Leaf<'a> {
    V(&'a Value),
    Byte(u8),
}

/// The lengths of the variable-length arrays, in traversal order: messages of one shape have
/// the same columns.
fn shape(v: &Value, out: &mut Vec<u32>) {
    match v {
        Value::Struct(s) => s.fields.iter().for_each(|(_, f)| shape(f, out)),
        Value::Array(items) => items.iter().for_each(|i| shape(i, out)),
        Value::Sequence(items) => {
            out.push(items.len() as u32);
            items.iter().for_each(|i| shape(i, out));
        }
        Value::Bytes(b) => out.push(b.len() as u32),
        _ => {}
    }
}

/// Column names of a message, in traversal order.
fn keys(v: &Value, prefix: &mut String, out: &mut Vec<String>) {
    let mut child = |prefix: &mut String, name: &dyn std::fmt::Display, v: &Value| {
        let len = prefix.len();
        if !prefix.is_empty() {
            prefix.push('.');
        }
        let _ = write!(prefix, "{name}");
        keys(v, prefix, out);
        prefix.truncate(len);
    };
    match v {
        Value::Struct(s) => {
            for (name, f) in &s.fields {
                child(prefix, name, f);
            }
        }
        Value::Array(items) | Value::Sequence(items) => {
            for (i, item) in items.iter().enumerate() {
                child(prefix, &i, item);
            }
        }
        Value::Bytes(b) => {
            for i in 0..b.len() {
                let len = prefix.len();
                let _ = write!(prefix, ".{i}");
                out.push(prefix.clone());
                prefix.truncate(len);
            }
        }
        _ => out.push(prefix.clone()),
    }
}

/// Leaves of a message, in the order of [`keys`].
fn leaves<'a>(v: &'a Value, out: &mut Vec<Leaf<'a>>) {
    match v {
        Value::Struct(s) => s.fields.iter().for_each(|(_, f)| leaves(f, out)),
        Value::Array(items) | Value::Sequence(items) => items.iter().for_each(|i| leaves(i, out)),
        Value::Bytes(b) => out.extend(b.iter().map(|&x| Leaf::Byte(x))),
        leaf => out.push(Leaf::V(leaf)),
    }
}

/// Writes one cell; strings are quoted when they need it (RFC 4180).
fn cell(out: &mut String, leaf: &Leaf) {
    let _ = match leaf {
        Leaf::Byte(b) => write!(out, "{b}"),
        Leaf::V(v) => match v {
            Value::Bool(x) => write!(out, "{x}"),
            Value::I8(x) => write!(out, "{x}"),
            Value::U8(x) => write!(out, "{x}"),
            Value::I16(x) => write!(out, "{x}"),
            Value::U16(x) => write!(out, "{x}"),
            Value::I32(x) => write!(out, "{x}"),
            Value::U32(x) => write!(out, "{x}"),
            Value::I64(x) => write!(out, "{x}"),
            Value::U64(x) => write!(out, "{x}"),
            Value::F32(x) => write!(out, "{x:?}"),
            Value::F64(x) => write!(out, "{x:?}"),
            Value::String(s) => {
                if s.contains([',', '"', '\n', '\r']) {
                    write!(out, "\"{}\"", s.replace('"', "\"\""))
                } else {
                    write!(out, "{s}")
                }
            }
            // Containers never reach a leaf.
            _ => Ok(()),
        },
    };
}

/// The column union of one channel while the first pass runs.
#[derive(Default)]
struct Columns {
    names: Vec<String>,
    at: HashMap<String, usize>,
    /// Each shape seen, with its keys.
    shapes: HashMap<Vec<u32>, Vec<String>>,
}

impl Columns {
    fn add_shape(&mut self, shape: Vec<u32>, v: &Value) {
        if self.shapes.contains_key(&shape) {
            return;
        }
        let mut ks = Vec::new();
        keys(v, &mut String::new(), &mut ks);
        let mut prev: Option<usize> = None;
        for k in &ks {
            match self.at.get(k) {
                Some(&p) => prev = Some(p),
                None => {
                    let p = prev.map_or(0, |p| p + 1);
                    self.names.insert(p, k.clone());
                    for (i, n) in self.names.iter().enumerate().skip(p) {
                        self.at.insert(n.clone(), i);
                    }
                    prev = Some(p);
                }
            }
        }
        self.shapes.insert(shape, ks);
    }

    /// Shape → the column of each leaf.
    fn layouts(self) -> (Vec<String>, HashMap<Vec<u32>, Vec<usize>>) {
        let at = self.at;
        let layouts = self
            .shapes
            .into_iter()
            .map(|(s, ks)| (s, ks.iter().map(|k| at[k]).collect()))
            .collect();
        (self.names, layouts)
    }
}

struct Job<'a> {
    channel: &'a ChannelInfo,
    decoder: Decoder,
    file: PathBuf,
    columns: Columns,
    messages: u64,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl Job<'_> {
    /// Decodes one message of this job's channel; an error names the topic, the sequence number
    /// and the log time.
    fn decode(&self, m: &BagMessage) -> Result<Value, BagError> {
        self.decoder.decode(&m.data).map_err(|e| {
            BagError::Format(format!(
                "{}: message {} (log time {} ns): {e}",
                m.channel.topic, m.sequence, m.log_time
            ))
        })
    }
}

/// Selects the channels to export: all, or those of the named topics (a missing leading `/`
/// is tolerated); an unknown topic is an error naming the topics there are.
fn select<'a>(bag: &'a Parts, topics: Option<&[String]>) -> Result<Vec<&'a ChannelInfo>, BagError> {
    let Some(wanted) = topics else {
        return Ok(bag.channels().collect());
    };
    let mut out: Vec<&ChannelInfo> = Vec::new();
    for t in wanted {
        let found: Vec<&ChannelInfo> = bag
            .channels()
            .filter(|c| c.topic == *t || c.topic.strip_prefix('/') == Some(t.as_str()))
            .collect();
        if found.is_empty() {
            let mut all: Vec<&str> = bag.channels().map(|c| c.topic.as_str()).collect();
            all.sort();
            all.dedup();
            return Err(BagError::Format(format!(
                "no topic {t} in {} (its topics: {})",
                bag.path().display(),
                if all.is_empty() {
                    "none".to_owned()
                } else {
                    all.join(", ")
                }
            )));
        }
        for c in found {
            if !out.iter().any(|o| o.id == c.id) {
                out.push(c);
            }
        }
    }
    Ok(out)
}

/// Writes one CSV per selected topic into `dir` (created if missing). A damaged chunk (or a
/// data section that fails its CRC) stops the export before any CSV file is written, unless
/// `options` skip damage: then the report lists what was left out. The parts of a bag folder
/// are exported as one recording, into one CSV per topic.
pub fn export_csv(
    recording: &impl Recording,
    dir: &Path,
    topics: Option<&[String]>,
    options: ReadOptions,
) -> Result<ExportReport, BagError> {
    if dir.exists() && !dir.is_dir() {
        return Err(BagError::Format(format!(
            "{} exists and is not a directory",
            dir.display()
        )));
    }
    let parts = recording.parts();
    let bag = &parts;
    let channels = select(bag, topics)?;

    let mut report = ExportReport::default();
    let mut jobs: BTreeMap<u16, Job> = BTreeMap::new();
    let mut used_names: Vec<String> = Vec::new();
    for c in channels {
        let decoder = match c.decoder() {
            Ok(d) => d,
            Err(e) => {
                report.skipped.push(SkippedTopic {
                    topic: c.topic.clone(),
                    reason: e.to_string(),
                });
                continue;
            }
        };
        let mut name = csv_file_name(&c.topic);
        let mut n = 2;
        while used_names.contains(&name) {
            name = format!(
                "{}_{n}.csv",
                csv_file_name(&c.topic).trim_end_matches(".csv")
            );
            n += 1;
        }
        used_names.push(name.clone());
        jobs.insert(
            c.id,
            Job {
                channel: c,
                decoder,
                file: dir.join(name),
                columns: Columns::default(),
                messages: 0,
            },
        );
    }

    // Pass 1: the column union of each topic, and every CRC checked.
    let mut sh = Vec::new();
    let mut read = bag.read(options);
    for m in &mut read {
        let m = m?;
        let Some(job) = jobs.get_mut(&m.channel.id) else {
            continue;
        };
        let v = job.decode(&m)?;
        sh.clear();
        shape(&v, &mut sh);
        job.columns.add_shape(sh.clone(), &v);
    }
    report.data_section = read.data_section()?;
    std::fs::create_dir_all(dir).map_err(io_error(dir))?;

    // Pass 2: the rows.
    struct Out {
        writer: std::io::BufWriter<std::fs::File>,
        layouts: HashMap<Vec<u32>, Vec<usize>>,
        width: usize,
    }
    let mut outs: BTreeMap<u16, Out> = BTreeMap::new();
    for (id, job) in jobs.iter_mut() {
        let (names, layouts) = std::mem::take(&mut job.columns).layouts();
        let file = std::fs::File::create(&job.file).map_err(io_error(&job.file))?;
        let mut writer = std::io::BufWriter::with_capacity(1 << 16, file);
        let mut head = String::from("log_time_ns,publish_time_ns,sequence");
        for n in &names {
            head.push(',');
            head.push_str(n);
        }
        head.push('\n');
        writer
            .write_all(head.as_bytes())
            .map_err(io_error(&job.file))?;
        outs.insert(
            *id,
            Out {
                writer,
                layouts,
                width: names.len(),
            },
        );
    }
    let mut cells: Vec<String> = Vec::new();
    let mut row = String::new();
    let mut read = bag.read(options);
    for m in &mut read {
        let m = m?;
        let (Some(job), Some(out)) = (jobs.get_mut(&m.channel.id), outs.get_mut(&m.channel.id))
        else {
            continue;
        };
        let v = job.decode(&m)?;
        sh.clear();
        shape(&v, &mut sh);
        let layout = out.layouts.get(&sh).ok_or_else(|| {
            BagError::Format(format!(
                "{}: message {} changed between the two passes over the file",
                m.channel.topic, m.sequence
            ))
        })?;
        let mut ls = Vec::with_capacity(layout.len());
        leaves(&v, &mut ls);
        cells.resize(out.width, String::new());
        cells.iter_mut().for_each(String::clear);
        for (leaf, &col) in ls.iter().zip(layout) {
            cell(&mut cells[col], leaf);
        }
        row.clear();
        let _ = write!(row, "{},{},{}", m.log_time, m.publish_time, m.sequence);
        for c in &cells[..out.width] {
            row.push(',');
            row.push_str(c);
        }
        row.push('\n');
        out.writer
            .write_all(row.as_bytes())
            .map_err(io_error(&job.file))?;
        job.messages += 1;
    }
    report.skipped_chunks = read.skipped().to_vec();
    report.lost = read.lost().cloned();
    for (id, job) in jobs {
        if let Some(mut out) = outs.remove(&id) {
            out.writer.flush().map_err(io_error(&job.file))?;
            report.topics.push(ExportedTopic {
                topic: job.channel.topic.clone(),
                type_name: job.channel.schema_name().to_owned(),
                file: job.file,
                messages: job.messages,
                columns: out.width,
            });
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bag::dynamic::Struct;

    fn s(fields: Vec<(&'static str, Value)>) -> Value {
        Value::Struct(Struct {
            type_name: "t/T",
            fields,
        })
    }

    #[test]
    fn names_and_union_of_columns() {
        assert_eq!(csv_file_name("/flapwing/state"), "flapwing_state.csv");
        assert_eq!(csv_file_name("/a b/c.d"), "a_b_c_d.csv");
        let msg = |n: usize| {
            s(vec![
                ("a", Value::I32(1)),
                (
                    "p",
                    Value::Sequence(
                        (0..n)
                            .map(|i| s(vec![("x", Value::F64(i as f64))]))
                            .collect(),
                    ),
                ),
                ("z", Value::Bytes(vec![7; n])),
            ])
        };
        let mut cols = Columns::default();
        for n in [1, 0, 3, 1] {
            let mut sh = Vec::new();
            shape(&msg(n), &mut sh);
            cols.add_shape(sh, &msg(n));
        }
        assert_eq!(cols.shapes.len(), 3);
        let (names, layouts) = cols.layouts();
        assert_eq!(names, ["a", "p.0.x", "p.1.x", "p.2.x", "z.0", "z.1", "z.2"]);
        let mut sh = Vec::new();
        shape(&msg(1), &mut sh);
        assert_eq!(layouts[&sh], [0, 1, 4]);

        let mut out = String::new();
        cell(&mut out, &Leaf::V(&Value::String("a,\"b\"".into())));
        assert_eq!(out, "\"a,\"\"b\"\"\"");
        out.clear();
        cell(&mut out, &Leaf::V(&Value::F32(0.1)));
        assert_eq!(out, "0.1");
        out.clear();
        cell(&mut out, &Leaf::V(&Value::F64(-1e-300)));
        assert_eq!(out.parse::<f64>().ok(), Some(-1e-300));
    }
}
