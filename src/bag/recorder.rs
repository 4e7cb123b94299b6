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
    pub path: PathBuf,
    pub options: BagOptions,
    /// The open chunk is closed and written at least this often (while messages arrive).
    pub flush_interval: Duration,
}

/// Counters shared between the senders and the writer thread.
#[derive(Debug, Default)]
struct Shared {
    queued: AtomicU64,
    written: AtomicU64,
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
        let file = File::create(&config.path).map_err(io_error(&config.path))?;
        Self::start_with(
            BufWriter::with_capacity(1 << 20, file),
            config,
            topics,
            metadata,
        )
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
        let (tx, rx) = mpsc::channel::<Item>();
        let shared = Arc::new(Shared::default());
        let s = shared.clone();
        let path = config.path.clone();
        let interval = config.flush_interval.max(Duration::from_millis(1));
        let thread = std::thread::Builder::new()
            .name("flapwing-rec".into())
            .spawn(move || {
                lower_priority();
                run(writer, rx, s, interval, path)
            })
            .map_err(io_error(&config.path))?;
        Ok((
            Self {
                handle: RecordHandle { tx, shared },
                thread,
            },
            ids,
        ))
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

fn run<W: Write + Seek>(
    mut writer: BagWriter<W>,
    rx: mpsc::Receiver<Item>,
    shared: Arc<Shared>,
    interval: Duration,
    path: PathBuf,
) -> RecorderReport {
    let mut next_flush = Instant::now() + interval;
    let mut ok = true;
    // Returns false on Finish.
    let handle = |writer: &mut BagWriter<W>, item: Item, ok: &mut bool| -> bool {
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
                if !handle(&mut writer, e, &mut ok) {
                    break;
                }
                // Drain what is already queued, up to the flush deadline.
                let mut finish = false;
                while Instant::now() < next_flush {
                    match rx.try_recv() {
                        Ok(e) => {
                            if !handle(&mut writer, e, &mut ok) {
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
                        shared.flushes.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(err) => {
                        ok = false;
                        fail(&shared, &path, &err);
                    }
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
    let counts = writer.counts();
    if ok && let Err(err) = writer.finish() {
        fail(&shared, &path, &err);
    }
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let error = shared.error.lock().ok().and_then(|e| e.clone());
    RecorderReport {
        path,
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

    #[test]
    fn an_unwritable_path_is_reported_at_start() {
        let config = RecorderConfig {
            path: PathBuf::from("/nonexistent-dir/x.mcap"),
            options: BagOptions::default(),
            flush_interval: Duration::from_millis(100),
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
