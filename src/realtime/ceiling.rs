//! A ceiling on an event rate: at most N events in any window of a given length (a sliding
//! window, exact: the last N admitted times are kept). The clock is passed in; the times are
//! allocated once, so admitting never allocates.

/// Wingbeat summaries the node publishes on `~/wingbeat` in any one second of wall time: twice
/// the fastest real wing (1000 Hz) at real time. Free-running, the loop completes tens of
/// thousands of wingbeats per second; those beyond the ceiling are simulated and counted, not
/// published.
pub const WINGBEATS_PER_SECOND: usize = 2000;

/// At most `per_window` events in any window of `window_ns`.
#[derive(Debug, Clone)]
pub struct EventCeiling {
    /// The last admitted times, oldest at `next` (i64::MIN: none yet).
    times: Vec<i64>,
    next: usize,
    window_ns: i64,
}

impl EventCeiling {
    pub fn new(per_window: usize, window_ns: i64) -> Self {
        Self {
            times: vec![i64::MIN; per_window.max(1)],
            next: 0,
            window_ns,
        }
    }

    /// The node's wingbeat ceiling: [`WINGBEATS_PER_SECOND`] in any second.
    pub fn wingbeats() -> Self {
        Self::new(WINGBEATS_PER_SECOND, 1_000_000_000)
    }

    /// True, and counted, if one more event at `now_ns` keeps every window at or under the
    /// ceiling; false if it would exceed it. Times must not go backwards.
    pub fn admit(&mut self, now_ns: i64) -> bool {
        let oldest = self.times[self.next];
        if oldest != i64::MIN && now_ns.saturating_sub(oldest) < self.window_ns {
            return false;
        }
        self.times[self.next] = now_ns;
        self.next = (self.next + 1) % self.times.len();
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flood_is_cut_to_the_ceiling_in_every_window() {
        let mut c = EventCeiling::new(100, 1_000);
        // 10 000 events 1 apart: 10 windows of 1000.
        let admitted: Vec<i64> = (0..10_000).filter(|&t| c.admit(t)).collect();
        assert_eq!(admitted.len(), 1000);
        // Any window [t, t + 1000) holds at most 100.
        for (i, &t) in admitted.iter().enumerate() {
            let in_window = admitted[i..].iter().take_while(|&&u| u < t + 1000).count();
            assert!(in_window <= 100, "{in_window} from {t}");
        }
    }

    #[test]
    fn a_rate_under_the_ceiling_passes_whole() {
        let mut c = EventCeiling::wingbeats();
        // 1000 Hz for 3 s, jittered: every event passes.
        let mut t = 0i64;
        for k in 0..3000 {
            t += 1_000_000 + if k % 2 == 0 { 400_000 } else { -400_000 };
            assert!(c.admit(t), "event {k}");
        }
    }

    #[test]
    fn bursts_fill_the_window_then_wait() {
        let mut c = EventCeiling::new(3, 10);
        assert!(c.admit(0) && c.admit(0) && c.admit(1));
        assert!(!c.admit(5));
        assert!(!c.admit(9));
        // At 10 both events at 0 have left the window (t - 10, t]; the one at 1 has not.
        assert!(c.admit(10) && c.admit(10));
        assert!(!c.admit(10));
        assert!(c.admit(11));
    }
}
