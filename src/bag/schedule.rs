//! When `replay` sends each message: the recorded `log_time`s, cut to a window
//! (`--start`/`--duration`, seconds from the first message) and scaled by `--rate`; and how late
//! it actually was. Pure: numbers in, numbers out.

use std::ops::Range;
use std::time::Duration;

/// The messages (sorted by log time) inside the window `[origin + start, origin + start +
/// duration)`: `origin` is the recording's first log time (whatever topics are replayed, as
/// `ros2 bag play --start-offset`), `start` and `duration` are in seconds.
pub fn window(log_times: &[u64], origin: u64, start: f64, duration: Option<f64>) -> Range<usize> {
    let from = origin.saturating_add((start.max(0.0) * 1e9) as u64);
    let to = duration.map(|d| from.saturating_add((d.max(0.0) * 1e9) as u64));
    let a = log_times.partition_point(|&t| t < from);
    let b = match to {
        Some(to) => log_times.partition_point(|&t| t < to),
        None => log_times.len(),
    };
    a..b.max(a)
}

/// Wall time from the start of the playback at which a message logged at `log_ns` is due.
pub fn due(log_ns: u64, first_ns: u64, rate: f64) -> Duration {
    let dt = log_ns.saturating_sub(first_ns) as f64 * 1e-9;
    Duration::from_secs_f64((dt / rate).max(0.0))
}

/// Lateness of the sends against their schedule.
#[derive(Debug, Clone, Default)]
pub struct Lateness {
    us: Vec<f64>,
}

impl Lateness {
    pub fn record(&mut self, late: Duration) {
        self.us.push(late.as_secs_f64() * 1e6);
    }

    pub fn count(&self) -> usize {
        self.us.len()
    }

    /// The q-quantile (0..=1) in µs (nearest rank); 0 with no samples.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.us.is_empty() {
            return 0.0;
        }
        let mut v = self.us.clone();
        v.sort_by(f64::total_cmp);
        let i = ((q.clamp(0.0, 1.0) * (v.len() - 1) as f64).round()) as usize;
        v[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_and_due_times() {
        let t: Vec<u64> = (0..10).map(|i| 1_000_000_000 + i * 100_000_000).collect();
        let o = t[0];
        assert_eq!(window(&t, o, 0.0, None), 0..10);
        assert_eq!(window(&t, o, 0.25, None), 3..10);
        assert_eq!(window(&t, o, 0.2, Some(0.3)), 2..5);
        assert_eq!(window(&t, o, 5.0, Some(1.0)), 10..10);
        assert_eq!(window(&t, o - 500_000_000, 0.6, Some(0.2)), 1..3);
        assert_eq!(window(&[], 0, 0.0, None), 0..0);
        assert_eq!(due(t[5], t[0], 1.0), Duration::from_millis(500));
        assert_eq!(due(t[5], t[0], 2.0), Duration::from_millis(250));
        let mut l = Lateness::default();
        for us in [10, 20, 30, 40, 1000] {
            l.record(Duration::from_micros(us));
        }
        assert_eq!(l.quantile_us(0.5), 30.0);
        assert_eq!(l.quantile_us(1.0), 1000.0);
    }
}
