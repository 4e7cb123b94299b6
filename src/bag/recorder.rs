//! The recorder: a [`BagWriter`] on its own thread, fed through an unbounded channel (nothing is
//! dropped: a slow disk shows as a growing backlog, reported), closing the open chunk on a timer
//! so that a crash loses at most about one flush interval. The file is created when the recorder
//! starts, so an unwritable path is reported at once; a write error later (a full disk) is
//! reported the moment it happens, and the messages after it are counted as lost, never blocking
//! the sender.

use super::BagError;
use super::qos::OfferedQos;
use super::writer::{BagOptions, BagWriter, TopicCount, TopicId};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// One message to record.
#[derive(Debug)]
pub struct Entry {
    pub topic: TopicId,
    pub log_ns: u64,
    pub publish_ns: u64,
    /// CDR with its encapsulation header (shared with the node's other sinks).
    pub data: Arc<[u8]>,
}

/// What travels to the writer thread.
#[derive(Debug)]
enum Item {
    Message(Entry),
    /// A metadata record (closes the open chunk): for summaries at the end of a run.
    Metadata(String, BTreeMap<String, String>),
    /// Finish the file now (what is sent after it is counted as lost).
    Finish,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RecorderConfig {
    /// The file, or with `split`, the bag folder (created; its files `NAME_0.mcap`, ...).
    pub path: PathBuf,
    pub options: BagOptions,
    /// The open chunk is closed and written at least this often (while messages arrive).
    pub flush_interval: Duration,
    pub split: Split,
}

/// When a recording goes on in a new file, as `ros2 bag record -b/-d` split: each file a
/// finished MCAP that stands alone (header, metadata records, its own summary), listed in the
/// folder's rosbag2 `metadata.yaml`, rewritten after each file is finished.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Split {
    /// A file is finished at the first flush after it reaches this size.
    pub max_bytes: Option<u64>,
    /// A file is finished before a message logged this long after its first.
    pub max_duration: Option<Duration>,
}

impl Split {
    pub fn is_active(&self) -> bool {
        self.max_bytes.is_some() || self.max_duration.is_some()
    }
}

/// The name of part `i` of the bag folder `folder`: `FOLDER-NAME_i.mcap`.
pub fn part_path(folder: &Path, i: usize) -> PathBuf {
    let name = folder
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "bag".into());
    folder.join(format!("{name}_{i}.mcap"))
}

/// Counters shared between the senders and the writer thread.
#[derive(Debug, Default)]
struct Shared {
    queued: AtomicU64,
    written: AtomicU64,
    /// Messages written as of the last flush: in the file, whatever happens to the process.
    flushed: AtomicU64,
    lost: AtomicU64,
    flushes: AtomicU64,
    failed: AtomicBool,
    error: Mutex<Option<String>>,
}

/// A cheap, cloneable sender into the recorder.
#[derive(Debug, Clone)]
pub struct RecordHandle {
    tx: mpsc::Sender<Item>,
    shared: Arc<Shared>,
}

impl RecordHandle {
    /// Queues one message; never blocks. False if the recorder has stopped (the message is
    /// counted as lost).
    pub fn record(
        &self,
        topic: TopicId,
        log_ns: u64,
        publish_ns: u64,
        data: impl Into<Arc<[u8]>>,
    ) -> bool {
        self.shared.queued.fetch_add(1, Ordering::Relaxed);
        let ok = self
            .tx
            .send(Item::Message(Entry {
                topic,
                log_ns,
                publish_ns,
                data: data.into(),
            }))
            .is_ok();
        if !ok {
            self.shared.lost.fetch_add(1, Ordering::Relaxed);
        }
        ok
    }

    /// Counts a message that could not even be queued (it failed to encode).
    pub fn count_lost(&self) {
        self.shared.queued.fetch_add(1, Ordering::Relaxed);
        self.shared.lost.fetch_add(1, Ordering::Relaxed);
    }

    /// Queues a metadata record (written in order with the messages).
    pub fn metadata(&self, name: &str, entries: BTreeMap<String, String>) -> bool {
        self.tx
            .send(Item::Metadata(name.to_owned(), entries))
            .is_ok()
    }

    /// Messages queued but not yet written (or lost).
    pub fn backlog(&self) -> u64 {
        let s = &self.shared;
        s.queued
            .load(Ordering::Relaxed)
            .saturating_sub(s.written.load(Ordering::Relaxed) + s.lost.load(Ordering::Relaxed))
    }

    pub fn written(&self) -> u64 {
        self.shared.written.load(Ordering::Relaxed)
    }

    /// Messages in the file as of the last flush: a SIGKILL after it leaves them readable.
    pub fn flushed(&self) -> u64 {
        self.shared.flushed.load(Ordering::Acquire)
    }

    pub fn lost(&self) -> u64 {
        self.shared.lost.load(Ordering::Relaxed)
    }

    /// The write error, if one happened.
    pub fn error(&self) -> Option<String> {
        if !self.shared.failed.load(Ordering::Acquire) {
            return None;
        }
        self.shared.error.lock().ok().and_then(|e| e.clone())
    }
}

/// What the recorder did.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderReport {
    pub path: PathBuf,
    /// The files written: `path` itself, or the parts of a split recording.
    pub files: Vec<PathBuf>,
    pub counts: Vec<TopicCount>,
    pub written: u64,
    pub lost: u64,
    pub flushes: u64,
    /// File size at the end (bytes).
    pub bytes: u64,
    pub error: Option<String>,
}

pub struct Recorder {
    handle: RecordHandle,
    thread: JoinHandle<RecorderReport>,
}

/// A topic to declare: name, `pkg/Type`, QoS.
pub type TopicSpec = (String, &'static str, OfferedQos);

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl Recorder {
    /// Creates the file, writes the header and the metadata records, declares the topics and
    /// starts the writer thread. The topic ids are in the order of `topics`.
    pub fn start(
        config: RecorderConfig,
        topics: &[TopicSpec],
        metadata: &[(String, BTreeMap<String, String>)],
    ) -> Result<(Self, Vec<TopicId>), BagError> {
        if !config.split.is_active() {
            let file = File::create(&config.path).map_err(io_error(&config.path))?;
            return Self::start_with(
                BufWriter::with_capacity(1 << 20, file),
                config,
                topics,
                metadata,
            );
        }
        std::fs::create_dir_all(&config.path).map_err(io_error(&config.path))?;
        let (options, folder) = (config.options, config.path.clone());
        let (specs, meta) = (topics.to_vec(), metadata.to_vec());
        let open = move |i: usize| -> Result<BagWriter<BufWriter<File>>, BagError> {
            let path = part_path(&folder, i);
            let file = File::create(&path).map_err(io_error(&path))?;
            let mut w = BagWriter::new(BufWriter::with_capacity(1 << 20, file), options)?;
            for (name, entries) in &meta {
                w.write_metadata(name, entries.clone())?;
            }
            for (name, type_name, qos) in &specs {
                w.add_topic(name, type_name, *qos)?;
            }
            Ok(w)
        };
        let at = |e: BagError| BagError::Recording {
            path: config.path.clone(),
            reason: e.to_string(),
        };
        let first = open(0).map_err(at)?;
        let ids = (0..topics.len()).map(TopicId).collect();
        let parts = Parts {
            open: Box::new(open),
            limits: config.split,
            folder: config.path.clone(),
            topics: topics
                .iter()
                .map(|(name, type_name, qos)| super::rosbag2::TopicInfo {
                    name: name.clone(),
                    type_name: super::msgdef::schema_name(type_name),
                    qos: *qos,
                })
                .collect(),
            done: Vec::new(),
            span: None,
            counts: Vec::new(),
        };
        Self::spawn(first, config, Some(parts)).map(|r| (r, ids))
    }

    /// As [`Recorder::start`], into any sink (`config.path` then only names it in messages and
    /// the report's file size is 0 unless it is a file there).
    pub fn start_with<W: Write + Seek + Send + 'static>(
        sink: W,
        config: RecorderConfig,
        topics: &[TopicSpec],
        metadata: &[(String, BTreeMap<String, String>)],
    ) -> Result<(Self, Vec<TopicId>), BagError> {
        let at = |e: BagError| BagError::Recording {
            path: config.path.clone(),
            reason: e.to_string(),
        };
        let mut writer = BagWriter::new(sink, config.options).map_err(at)?;
        for (name, entries) in metadata {
            writer.write_metadata(name, entries.clone()).map_err(at)?;
        }
        let mut ids = Vec::with_capacity(topics.len());
        for (name, type_name, qos) in topics {
            ids.push(writer.add_topic(name, type_name, *qos)?);
        }
        Self::spawn(writer, config, None).map(|r| (r, ids))
    }

    fn spawn<W: Write + Seek + Send + 'static>(
        writer: BagWriter<W>,
        config: RecorderConfig,
        parts: Option<Parts<W>>,
    ) -> Result<Self, BagError> {
        let (tx, rx) = mpsc::channel::<Item>();
        let shared = Arc::new(Shared::default());
        let s = shared.clone();
        let path = config.path.clone();
        let interval = config.flush_interval.max(Duration::from_millis(1));
        let thread = std::thread::Builder::new()
            .name("flapwing-rec".into())
            .spawn(move || {
                lower_priority();
                run(writer, rx, s, interval, path, parts)
            })
            .map_err(io_error(&config.path))?;
        Ok(Self {
            handle: RecordHandle { tx, shared },
            thread,
        })
    }

    pub fn handle(&self) -> RecordHandle {
        self.handle.clone()
    }

    /// Writes every message queued so far and finishes the file; messages queued afterwards
    /// through other handles are counted as lost.
    pub fn finish(self) -> RecorderReport {
        let Recorder { handle, thread } = self;
        let path_hint = PathBuf::new();
        let _ = handle.tx.send(Item::Finish);
        drop(handle);
        thread.join().unwrap_or(RecorderReport {
            path: path_hint,
            files: Vec::new(),
            counts: Vec::new(),
            written: 0,
            lost: 0,
            flushes: 0,
            bytes: 0,
            error: Some("the recorder thread panicked".into()),
        })
    }
}

/// The writer is not latency-critical: on Linux it runs at nice 10, so that compressing a chunk
/// never takes a core from the real-time loop on a small machine. Best effort (ignored if
/// refused).
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: gettid has no preconditions; setpriority on our own thread id only lowers this
    // thread's priority, and its failure is harmless.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 10);
    }
}

fn fail(shared: &Shared, path: &Path, e: &BagError) {
    let msg = format!("recording to {} failed: {e}", path.display());
    if !shared.failed.swap(true, Ordering::AcqRel) {
        log::error!("{msg}; recording stopped, the wing goes on");
        if let Ok(mut slot) = shared.error.lock() {
            *slot = Some(msg);
        }
    }
}

/// Opens part `i` of a split recording.
type Opener<W> = Box<dyn FnMut(usize) -> Result<BagWriter<W>, BagError> + Send>;

/// The parts of a split recording: how to open the next, and those finished.
struct Parts<W: Write + Seek> {
    open: Opener<W>,
    limits: Split,
    folder: PathBuf,
    topics: Vec<super::rosbag2::TopicInfo>,
    done: Vec<super::rosbag2::Part>,
    /// Log times of the open part's first and last message.
    span: Option<(u64, u64)>,
    /// Messages per topic in the finished parts.
    counts: Vec<TopicCount>,
}

impl<W: Write + Seek> Parts<W> {
    fn note(&mut self, log_ns: u64) {
        self.span = Some(self.span.map_or((log_ns, log_ns), |(a, _)| (a, log_ns)));
    }

    /// Whether a message logged at `log_ns` must go into a new part.
    fn due_by_time(&self, log_ns: u64) -> bool {
        match (self.limits.max_duration, self.span) {
            (Some(d), Some((first, _))) => log_ns.saturating_sub(first) >= d.as_nanos() as u64,
            _ => false,
        }
    }

    fn due_by_size(&self) -> bool {
        let path = part_path(&self.folder, self.done.len());
        self.limits
            .max_bytes
            .is_some_and(|max| std::fs::metadata(path).is_ok_and(|m| m.len() >= max))
    }

    /// Finishes `old` (part `done.len()`), records it, rewrites metadata.yaml.
    fn finish_part(&mut self, old: BagWriter<W>) -> Result<(), BagError> {
        let (counts, _) = old.finish()?;
        let path = part_path(&self.folder, self.done.len());
        self.done.push(super::rosbag2::Part {
            path: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            span: self.span.take(),
            messages: counts.iter().map(|c| c.messages).sum(),
            per_topic: counts.iter().map(|c| c.messages).collect(),
        });
        add_counts(&mut self.counts, counts);
        self.write_metadata_yaml()
    }

    fn write_metadata_yaml(&self) -> Result<(), BagError> {
        let text = super::rosbag2::metadata_yaml(&self.topics, &self.done).map_err(|e| {
            BagError::Recording {
                path: self.folder.clone(),
                reason: format!("metadata.yaml: {e}"),
            }
        })?;
        let path = self.folder.join("metadata.yaml");
        std::fs::write(&path, text).map_err(io_error(&path))
    }

    /// Finishes the open part and opens the next in its place.
    fn rotate(&mut self, writer: &mut BagWriter<W>) -> Result<(), BagError> {
        let mut next = (self.open)(self.done.len() + 1)?;
        next.continue_sequences(writer);
        let old = std::mem::replace(writer, next);
        self.finish_part(old)
    }
}

fn add_counts(total: &mut Vec<TopicCount>, part: Vec<TopicCount>) {
    if total.is_empty() {
        *total = part;
        return;
    }
    for c in part {
        match total.iter_mut().find(|t| t.topic == c.topic) {
            Some(t) => t.messages += c.messages,
            None => total.push(c),
        }
    }
}

fn run<W: Write + Seek>(
    mut writer: BagWriter<W>,
    rx: mpsc::Receiver<Item>,
    shared: Arc<Shared>,
    interval: Duration,
    path: PathBuf,
    mut parts: Option<Parts<W>>,
) -> RecorderReport {
    let mut next_flush = Instant::now() + interval;
    let mut ok = true;
    // Returns false on Finish.
    let handle = |writer: &mut BagWriter<W>,
                  parts: &mut Option<Parts<W>>,
                  item: Item,
                  ok: &mut bool|
     -> bool {
        let e = match item {
            Item::Message(e) => e,
            Item::Finish => return false,
            Item::Metadata(name, entries) => {
                if *ok && let Err(err) = writer.write_metadata(&name, entries) {
                    *ok = false;
                    fail(&shared, &path, &err);
                }
                return true;
            }
        };
        if !*ok {
            shared.lost.fetch_add(1, Ordering::Relaxed);
            return true;
        }
        if let Some(p) = parts.as_mut() {
            if p.due_by_time(e.log_ns) {
                match p.rotate(writer) {
                    Ok(()) => {}
                    Err(err) => {
                        *ok = false;
                        shared.lost.fetch_add(1, Ordering::Relaxed);
                        fail(&shared, &path, &err);
                        return true;
                    }
                }
            }
            p.note(e.log_ns);
        }
        match writer.write(e.topic, e.log_ns, e.publish_ns, &e.data) {
            Ok(()) => {
                shared.written.fetch_add(1, Ordering::Relaxed);
            }
            Err(err) => {
                *ok = false;
                shared.lost.fetch_add(1, Ordering::Relaxed);
                fail(&shared, &path, &err);
            }
        }
        true
    };
    loop {
        let now = Instant::now();
        let wait = next_flush.saturating_duration_since(now);
        match rx.recv_timeout(wait) {
            Ok(e) => {
                if !handle(&mut writer, &mut parts, e, &mut ok) {
                    break;
                }
                // Drain what is already queued, up to the flush deadline.
                let mut finish = false;
                while Instant::now() < next_flush {
                    match rx.try_recv() {
                        Ok(e) => {
                            if !handle(&mut writer, &mut parts, e, &mut ok) {
                                finish = true;
                                break;
                            }
                        }
                        Err(_) => break,
                    }
                }
                if finish {
                    break;
                }
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if Instant::now() >= next_flush {
            next_flush = Instant::now() + interval;
            if ok {
                match writer.flush() {
                    Ok(()) => {
                        let written = shared.written.load(Ordering::Relaxed);
                        shared.flushed.store(written, Ordering::Release);
                        shared.flushes.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(err) => {
                        ok = false;
                        fail(&shared, &path, &err);
                    }
                }
                if let Some(p) = parts.as_mut().filter(|p| ok && p.due_by_size())
                    && let Err(err) = p.rotate(&mut writer)
                {
                    ok = false;
                    fail(&shared, &path, &err);
                }
            }
        }
    }
    // Whatever is still queued (from handles that outlived finish) is lost, and counted.
    while let Ok(item) = rx.try_recv() {
        if matches!(item, Item::Message(_)) {
            shared.lost.fetch_add(1, Ordering::Relaxed);
        }
    }
    drop(rx);
    let mut counts = writer.counts();
    let files: Vec<PathBuf> = match parts.as_mut() {
        None => {
            if ok && let Err(err) = writer.finish() {
                fail(&shared, &path, &err);
            }
            vec![path.clone()]
        }
        Some(p) => {
            if ok && let Err(err) = p.finish_part(writer) {
                fail(&shared, &path, &err);
            }
            if !ok {
                add_counts(&mut p.counts, counts);
            }
            counts = std::mem::take(&mut p.counts);
            (0..p.done.len().max(1))
                .map(|i| part_path(&p.folder, i))
                .collect()
        }
    };
    let bytes = files
        .iter()
        .map(|f| std::fs::metadata(f).map(|m| m.len()).unwrap_or(0))
        .sum();
    let error = shared.error.lock().ok().and_then(|e| e.clone());
    RecorderReport {
        path,
        files,
        counts,
        written: shared.written.load(Ordering::Relaxed),
        lost: shared.lost.load(Ordering::Relaxed),
        flushes: shared.flushes.load(Ordering::Relaxed),
        bytes,
        error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bag::writer::cdr_bytes;
    use crate::msgs as m;
    use crate::msgs::streams::SENSOR_DATA;

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("flapwing-rec-{}-{name}", std::process::id()))
    }

    #[test]
    fn records_everything_and_flushes_on_a_timer() {
        let path = temp("ok.mcap");
        let config = RecorderConfig {
            path: path.clone(),
            options: BagOptions::default(),
            flush_interval: Duration::from_millis(10),
            split: Split::default(),
        };
        let topics = vec![("/x".to_string(), "flapwing_msgs/WingCommand", SENSOR_DATA)];
        let meta = vec![(
            "flapwing".to_string(),
            BTreeMap::from([("a".into(), "b".into())]),
        )];
        let (rec, ids) = Recorder::start(config, &topics, &meta).expect("start");
        let h = rec.handle();
        let data = cdr_bytes(&m::WingCommand::default()).expect("cdr");
        for i in 0..1000u64 {
            assert!(h.record(ids[0], i, i, data.clone()));
            if i == 500 {
                std::thread::sleep(Duration::from_millis(30));
            }
        }
        drop(h);
        let report = rec.finish();
        assert_eq!(report.error, None);
        assert_eq!(report.written, 1000);
        assert_eq!(report.counts[0].messages, 1000);
        assert!(report.flushes >= 1, "{report:?}");
        let file = std::fs::read(&path).expect("read");
        let n = mcap::MessageStream::new(&file).expect("stream").count();
        assert_eq!(n, 1000);
        let _ = std::fs::remove_file(&path);
    }

    /// Opens every file of a split recording: each a finished MCAP standing alone, with the
    /// metadata record; returns the messages per file, in the order metadata.yaml lists them.
    fn check_parts(folder: &Path, report: &RecorderReport) -> Vec<u64> {
        let yaml = std::fs::read_to_string(folder.join("metadata.yaml")).expect("metadata.yaml");
        let listed = crate::bag::rosbag2::relative_file_paths(&yaml).expect("paths");
        assert_eq!(listed.len(), report.files.len());
        let mut counts = Vec::new();
        for (i, name) in listed.iter().enumerate() {
            assert_eq!(folder.join(name), part_path(folder, i));
            let bag = crate::bag::reader::Bag::open(&folder.join(name)).expect("part");
            assert!(bag.is_finished(), "{name}");
            assert!(crate::bag::inspect::verify(&bag).whole(), "{name}");
            assert_eq!(
                bag.metadata_record("flapwing").map(|m| m["a"].as_str()),
                Some("b")
            );
            counts.push(bag.message_count());
        }
        let doc: serde_norway::Value = serde_norway::from_str(&yaml).expect("yaml");
        let info = &doc["rosbag2_bagfile_information"];
        assert_eq!(info["message_count"].as_u64(), Some(counts.iter().sum()));
        assert_eq!(
            info["topics_with_message_count"][0]["topic_metadata"]["type"].as_str(),
            Some("flapwing_msgs/msg/WingCommand")
        );
        counts
    }

    #[test]
    fn a_split_recording_is_a_folder_of_finished_files_and_metadata_yaml() {
        let data = cdr_bytes(&m::WingCommand::default()).expect("cdr");
        let topics = vec![("/x".to_string(), "flapwing_msgs/WingCommand", SENSOR_DATA)];
        let meta = vec![(
            "flapwing".to_string(),
            BTreeMap::from([("a".into(), "b".into())]),
        )];
        // By log time: 1000 messages 1 ms apart, a file every 100 ms.
        let folder = temp("split-time");
        let _ = std::fs::remove_dir_all(&folder);
        let config = RecorderConfig {
            path: folder.clone(),
            options: BagOptions::default(),
            flush_interval: Duration::from_millis(10),
            split: Split {
                max_bytes: None,
                max_duration: Some(Duration::from_millis(100)),
            },
        };
        let (rec, ids) = Recorder::start(config, &topics, &meta).expect("start");
        let h = rec.handle();
        for i in 0..1000u64 {
            assert!(h.record(ids[0], 1_000_000_000 + i * 1_000_000, 0, data.clone()));
        }
        drop(h);
        let report = rec.finish();
        assert_eq!(report.error, None);
        assert_eq!(report.written, 1000);
        assert_eq!(report.counts[0].messages, 1000);
        assert_eq!(check_parts(&folder, &report), vec![100; 10]);
        let _ = std::fs::remove_dir_all(&folder);

        // By size: however many files the flush timer made, nothing lost or doubled.
        let folder = temp("split-size");
        let _ = std::fs::remove_dir_all(&folder);
        let config = RecorderConfig {
            path: folder.clone(),
            options: BagOptions {
                compression: crate::bag::writer::Compression::None,
                ..BagOptions::default()
            },
            flush_interval: Duration::from_millis(1),
            split: Split {
                max_bytes: Some(16 << 10),
                max_duration: None,
            },
        };
        let (rec, ids) = Recorder::start(config, &topics, &meta).expect("start");
        let h = rec.handle();
        for i in 0..3000u64 {
            h.record(ids[0], i, 0, data.clone());
            if i % 300 == 0 {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        drop(h);
        let report = rec.finish();
        assert_eq!(report.error, None);
        let counts = check_parts(&folder, &report);
        assert_eq!(counts.iter().sum::<u64>(), 3000);
        let _ = std::fs::remove_dir_all(&folder);
    }

    #[test]
    fn an_unwritable_path_is_reported_at_start() {
        let config = RecorderConfig {
            path: PathBuf::from("/nonexistent-dir/x.mcap"),
            options: BagOptions::default(),
            flush_interval: Duration::from_millis(100),
            split: Split::default(),
        };
        let e = Recorder::start(config, &[], &[]).err().expect("fails");
        assert!(e.to_string().contains("/nonexistent-dir/x.mcap"), "{e}");
    }

    /// A disk that fills up after `room` bytes.
    struct FillsUp {
        inner: std::io::Cursor<Vec<u8>>,
        room: usize,
    }
    impl Write for FillsUp {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.inner.get_ref().len() + buf.len() > self.room {
                return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
            }
            self.inner.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    impl Seek for FillsUp {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    #[test]
    fn a_disk_filling_up_mid_run_is_reported_and_nothing_blocks() {
        let sink = FillsUp {
            inner: std::io::Cursor::new(Vec::new()),
            room: 64 << 10,
        };
        let config = RecorderConfig {
            path: PathBuf::from("/mnt/full-disk/run.mcap"),
            options: BagOptions {
                compression: crate::bag::writer::Compression::None,
                ..BagOptions::default()
            },
            flush_interval: Duration::from_millis(5),
            split: Split::default(),
        };
        let topics = vec![("/x".to_string(), "flapwing_msgs/WingCommand", SENSOR_DATA)];
        let (rec, ids) = Recorder::start_with(sink, config, &topics, &[]).expect("starts");
        let h = rec.handle();
        let data = cdr_bytes(&m::WingCommand::default()).expect("cdr");
        // (Sending never waits for the writer: were it to block on the failed disk, this loop
        // would hang here.)
        for i in 0..5000 {
            h.record(ids[0], i, i, data.clone());
            if i % 500 == 0 {
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        let err = h.error().expect("the error is visible while running");
        assert!(
            err.contains("/mnt/full-disk/run.mcap") && err.contains("No space left"),
            "{err}"
        );
        drop(h);
        let report = rec.finish();
        assert!(report.written > 0 && report.lost > 0, "{report:?}");
        assert_eq!(report.written + report.lost, 5000);
    }
}
