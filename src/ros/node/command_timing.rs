//! How long the `~/command` path takes, for /diagnostics and the exit summary, so that a slow
//! answer can be placed: before the node's reader had the sample (the writer, the transport,
//! RustDDS's event loop, a reliable repair), in the reader before the node took it, or after
//! the take (the loop and the publisher thread); and how late the node's tokio runtime wakes a
//! task. All times are wall-clock nanoseconds: the writer's source timestamp and RustDDS's
//! reception stamp are on the same machine's clock as the node's.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// One measured span of the command path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Span {
    /// Source timestamp to RustDDS's reception of the sample.
    Receive,
    /// Source timestamp to the node's take.
    Take,
    /// How long a received sample waited in the reader while the node took nothing.
    TakeStall,
    /// The take to the publish of the sample's CommandStatus.
    Answer,
    /// How late the tokio runtime woke a task sleeping [`PROBE_PERIOD`].
    RuntimeLate,
}

impl Span {
    pub const ALL: [Span; 5] = [
        Span::Receive,
        Span::Take,
        Span::TakeStall,
        Span::Answer,
        Span::RuntimeLate,
    ];

    fn index(self) -> usize {
        self as usize
    }

    /// The /diagnostics key of its maximum (`_since_start` appended for the whole run's).
    pub fn key(self) -> &'static str {
        match self {
            Span::Receive => "receive_lag_max_ms",
            Span::Take => "take_lag_max_ms",
            Span::TakeStall => "take_stall_max_ms",
            Span::Answer => "answer_max_ms",
            Span::RuntimeLate => "runtime_late_max_ms",
        }
    }
}

/// `to - from`, 0 if `to` is earlier (clocks read by different threads).
pub fn lag_ns(from_ns: i64, to_ns: i64) -> u64 {
    to_ns.saturating_sub(from_ns).max(0) as u64
}

/// The largest of each [`Span`], over the current diagnostics window and since start.
#[derive(Debug, Default)]
pub struct Maxima {
    window: [AtomicU64; Span::ALL.len()],
    total: [AtomicU64; Span::ALL.len()],
}

impl Maxima {
    pub fn record(&self, span: Span, ns: u64) {
        self.window[span.index()].fetch_max(ns, Ordering::Relaxed);
        self.total[span.index()].fetch_max(ns, Ordering::Relaxed);
    }

    /// The window's maximum, and a new window started.
    pub fn end_window(&self, span: Span) -> u64 {
        self.window[span.index()].swap(0, Ordering::Relaxed)
    }

    pub fn since_start(&self, span: Span) -> u64 {
        self.total[span.index()].load(Ordering::Relaxed)
    }
}

/// The longest a received sample waited while the node took nothing: `take - max(previous
/// take, reception)` (a sample received while the node was busy taking others waits from the
/// previous take, not from its reception).
#[derive(Debug, Default)]
pub struct TakeStalls {
    last_take_ns: Option<i64>,
}

impl TakeStalls {
    /// A sample received at `received_ns` taken at `take_ns`: how long it waited on a node that
    /// took nothing.
    pub fn taken(&mut self, received_ns: i64, take_ns: i64) -> u64 {
        let since = self
            .last_take_ns
            .map_or(received_ns, |t| t.max(received_ns));
        self.last_take_ns = Some(take_ns);
        lag_ns(since, take_ns)
    }
}

/// Tickets remembered at once: far more than the control ring holds in flight.
const TICKETS: usize = 4096;

/// The take time of each command submitted, by its controller ticket, until its status is
/// published: a fixed table (a ticket's slot is `ticket % TICKETS`; a later ticket overwrites
/// an older one, which then goes unmeasured).
#[derive(Debug)]
pub struct TakeTimes {
    slots: Mutex<Box<[(u64, i64)]>>,
}

impl Default for TakeTimes {
    fn default() -> Self {
        Self {
            slots: Mutex::new(vec![(0, 0); TICKETS].into_boxed_slice()),
        }
    }
}

impl TakeTimes {
    fn lock(&self) -> std::sync::MutexGuard<'_, Box<[(u64, i64)]>> {
        self.slots.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Ticket 0 is not a change (a divergence) and is never stored.
    pub fn put(&self, ticket: u64, take_ns: i64) {
        if ticket != 0 {
            self.lock()[ticket as usize % TICKETS] = (ticket, take_ns);
        }
    }

    /// The take time of `ticket`, once (None: not a command, or overwritten).
    pub fn remove(&self, ticket: u64) -> Option<i64> {
        if ticket == 0 {
            return None;
        }
        let mut slots = self.lock();
        let slot = &mut slots[ticket as usize % TICKETS];
        (slot.0 == ticket).then(|| std::mem::take(slot).1)
    }
}

/// What the command path's parts share: the maxima and the take times awaiting their status.
#[derive(Debug, Default)]
pub struct CommandTiming {
    pub maxima: Maxima,
    pub takes: TakeTimes,
}

impl CommandTiming {
    /// The status of `ticket` has been published at `now_ns`.
    pub fn answered(&self, ticket: u64, now_ns: i64) {
        if let Some(t) = self.takes.remove(ticket) {
            self.maxima.record(Span::Answer, lag_ns(t, now_ns));
        }
    }

    /// The maxima since start, in milliseconds, in [`Span::ALL`] order.
    pub fn since_start_ms(&self) -> [f64; Span::ALL.len()] {
        Span::ALL.map(|s| self.maxima.since_start(s) as f64 * 1e-6)
    }
}

/// How often the runtime probe sleeps.
pub const PROBE_PERIOD: Duration = Duration::from_millis(10);

/// A task that sleeps [`PROBE_PERIOD`] again and again and records how late it wakes: a stall
/// of the tokio runtime that runs the `~/command` task shows here too.
pub async fn probe_runtime(timing: std::sync::Arc<CommandTiming>) {
    loop {
        let t0 = tokio::time::Instant::now();
        tokio::time::sleep(PROBE_PERIOD).await;
        let late = t0.elapsed().saturating_sub(PROBE_PERIOD);
        timing
            .maxima
            .record(Span::RuntimeLate, late.as_nanos() as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    #[test]
    fn a_lag_never_goes_negative() {
        assert_eq!(lag_ns(5 * MS, 7 * MS), 2 * MS as u64);
        assert_eq!(lag_ns(7 * MS, 5 * MS), 0);
        assert_eq!(lag_ns(i64::MIN, i64::MAX), i64::MAX as u64, "saturates");
    }

    #[test]
    fn maxima_keep_the_largest_per_window_and_since_start() {
        let m = Maxima::default();
        m.record(Span::Take, 3);
        m.record(Span::Take, 9);
        m.record(Span::Take, 4);
        m.record(Span::Answer, 1);
        assert_eq!(m.end_window(Span::Take), 9);
        assert_eq!(m.end_window(Span::Take), 0, "a new window");
        m.record(Span::Take, 5);
        assert_eq!(m.end_window(Span::Take), 5);
        assert_eq!(m.since_start(Span::Take), 9);
        assert_eq!(m.since_start(Span::Answer), 1);
        assert_eq!(m.since_start(Span::Receive), 0, "spans apart");
    }

    #[test]
    fn a_stall_counts_from_the_later_of_the_previous_take_and_the_reception() {
        let mut s = TakeStalls::default();
        assert_eq!(s.taken(10 * MS, 12 * MS), 2 * MS as u64, "the first sample");
        // Received at 20, taken at 500: it waited 480 ms on a node that took nothing.
        assert_eq!(s.taken(20 * MS, 500 * MS), 480 * MS as u64);
        // Received at 30 during that stall, taken right after: the node was taking, 1 ms.
        assert_eq!(s.taken(30 * MS, 501 * MS), MS as u64);
        // Stamps out of order between threads: never negative.
        assert_eq!(s.taken(600 * MS, 599 * MS), 0);
    }

    #[test]
    fn a_take_time_is_found_once_by_its_ticket_and_overwritten_by_a_later_one() {
        let t = TakeTimes::default();
        t.put(7, 70);
        assert_eq!(t.remove(7), Some(70));
        assert_eq!(t.remove(7), None, "once");
        t.put(8, 80);
        t.put(8 + TICKETS as u64, 90);
        assert_eq!(
            t.remove(8),
            None,
            "overwritten by a later ticket in its slot"
        );
        assert_eq!(t.remove(8 + TICKETS as u64), Some(90));
        t.put(0, 1);
        assert_eq!(t.remove(0), None, "ticket 0 is not a change");
    }

    #[test]
    fn an_answer_is_measured_from_its_take() {
        let c = CommandTiming::default();
        c.takes.put(3, 100 * MS);
        c.answered(3, 107 * MS);
        c.answered(4, 900 * MS);
        assert_eq!(
            c.maxima.since_start(Span::Answer),
            7 * MS as u64,
            "4 was never taken"
        );
        assert_eq!(c.since_start_ms()[3], 7.0);
    }
}
