//! When `replay` sends each message: the recorded `log_time`s, cut to a window
//! (`--start`/`--duration`, seconds from the first message) and scaled by `--rate`; and how late
//! it actually was. Pure: numbers in, numbers out.

use std::ops::Range;
use std::time::Duration;

/// The messages (sorted by log time) inside the window `[origin + start, origin + start +
/// duration)`: `origin` is the recording's first log time (whatever topics are replayed, as
/// `ros2 bag play --start-offset`), `start` and `duration` are in seconds.
pub fn window(log_times: &[u64], origin: u64, start: f64, duration: Option<f64>) -> Range<usize> {
    let Span { from, to } = Span::new(origin, start, duration);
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

/// The window `[origin + start, origin + start + duration)` of log times, in ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    pub from: u64,
    pub to: Option<u64>,
}

impl Span {
    /// `origin` the recording's first log time, `start` and `duration` in seconds.
    pub fn new(origin: u64, start: f64, duration: Option<f64>) -> Self {
        let from = origin.saturating_add((start.max(0.0) * 1e9) as u64);
        let to = duration.map(|d| from.saturating_add((d.max(0.0) * 1e9) as u64));
        Self { from, to }
    }

    pub fn contains(&self, t: u64) -> bool {
        t >= self.from && self.to.is_none_or(|to| t < to)
    }
}

/// Below this many µs lateness is kept to the µs; above, in buckets 1/64 of an octave wide.
const EXACT_US: u64 = 1024;
const SUB: u64 = 64;

/// Lateness of the sends against their schedule, in a fixed histogram (a replay of hours sends
/// millions of messages): to 1 µs below 1 ms, within 1.6 % above; the largest exactly.
#[derive(Debug, Clone)]
pub struct Lateness {
    counts: Vec<u64>,
    n: u64,
    max_us: f64,
}

impl Default for Lateness {
    fn default() -> Self {
        Self {
            counts: vec![0; (EXACT_US + SUB * 54) as usize],
            n: 0,
            max_us: 0.0,
        }
    }
}

/// The bucket of `us` whole microseconds.
fn bucket(us: u64) -> usize {
    if us < EXACT_US {
        return us as usize;
    }
    let octave = 63 - u64::from(us.leading_zeros()); // >= 10
    let sub = (us >> (octave - 6)) - SUB; // 0..64
    (EXACT_US + (octave - 10) * SUB + sub) as usize
}

/// The smallest whole µs in bucket `b`.
fn bucket_floor(b: usize) -> u64 {
    let b = b as u64;
    if b < EXACT_US {
        return b;
    }
    let octave = (b - EXACT_US) / SUB + 10;
    let sub = (b - EXACT_US) % SUB;
    (SUB + sub) << (octave - 6)
}

impl Lateness {
    pub fn record(&mut self, late: Duration) {
        let us = late.as_secs_f64() * 1e6;
        let b = bucket(us as u64).min(self.counts.len() - 1);
        self.counts[b] += 1;
        self.n += 1;
        self.max_us = self.max_us.max(us);
    }

    pub fn count(&self) -> usize {
        self.n as usize
    }

    /// The q-quantile (0..=1) in µs (nearest rank, as the bucket's floor; q = 1 is the largest
    /// exactly); 0 with no samples.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let rank = (q.clamp(0.0, 1.0) * (self.n - 1) as f64).round() as u64;
        if rank + 1 == self.n {
            return self.max_us;
        }
        let mut seen = 0u64;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                return bucket_floor(b) as f64;
            }
        }
        self.max_us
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
        let s = Span::new(o, 0.2, Some(0.3));
        assert!(!s.contains(t[1]) && s.contains(t[2]) && s.contains(t[4]) && !s.contains(t[5]));
    }

    #[test]
    fn lateness_quantiles_are_within_the_bucket_width_of_the_exact_ones() {
        use rand::{Rng, SeedableRng};
        for b in 0..4000 {
            let f = bucket_floor(b);
            assert_eq!(bucket(f), b, "bucket {b}");
            assert!(bucket(f.saturating_sub(1)) < b || b == 0);
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut l = Lateness::default();
        let mut exact: Vec<f64> = (0..20_000)
            .map(|_| 10f64.powf(rng.random_range(0.0..7.0)))
            .collect();
        for &us in &exact {
            l.record(Duration::from_secs_f64(us * 1e-6));
        }
        exact.sort_by(f64::total_cmp);
        for q in [0.0, 0.1, 0.5, 0.9, 0.99, 0.999] {
            let want = exact[(q * (exact.len() - 1) as f64).round() as usize];
            let got = l.quantile_us(q);
            // The floor of its bucket: at most 1 µs or 1/64 below (a ns of rounding aside).
            assert!(
                got <= want + 1.0 && got >= want.floor() * (1.0 - 1.0 / 64.0) - 1.0,
                "q {q}: {got} vs {want}"
            );
        }
        let max = exact[exact.len() - 1];
        assert!((l.quantile_us(1.0) - max).abs() <= max * 1e-9 + 1e-3);
        assert_eq!(l.count(), 20_000);
    }
}
