//! Wall-clock pacing of the fixed-step engine: how many steps are due at a given instant for a
//! real-time factor (1.0 = the insect's 240 Hz, 0.01 = slow motion, `max` = unpaced), and loop
//! statistics (period jitter, overruns). The clock is passed in, so this is testable.

use serde::Serialize;
use std::time::Duration;

/// How simulated time relates to wall time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// Simulated seconds per wall second.
    Factor(f64),
    /// As fast as possible.
    Max,
}

impl Rate {
    /// "1.0", "0.01", "max".
    pub fn parse(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("max") {
            return Ok(Rate::Max);
        }
        match s.parse::<f64>() {
            Ok(f) if f.is_finite() && f > 0.0 => Ok(Rate::Factor(f)),
            _ => Err(format!(
                "real-time factor `{s}` must be a number > 0 or `max`"
            )),
        }
    }
}

/// Steps due: the integer number of steps of `step_s` simulated seconds that fit into
/// `elapsed` wall time at `rate`, minus those already done (never negative).
pub fn steps_due(elapsed: Duration, rate: Rate, step_s: f64, done: u64, max_batch: u64) -> u64 {
    match rate {
        Rate::Max => max_batch,
        Rate::Factor(f) => {
            let target = (elapsed.as_secs_f64() * f / step_s).floor() as u64;
            target.saturating_sub(done).min(max_batch)
        }
    }
}

/// Running statistics of the loop's tick-to-tick period.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LoopStats {
    pub ticks: u64,
    pub overruns: u64,
    /// Deviations of the tick period from nominal, µs, in a fixed histogram (1 µs bins to 10 ms).
    #[serde(skip)]
    hist: Vec<u32>,
    pub max_jitter_us: f64,
}

impl LoopStats {
    pub fn new() -> Self {
        Self {
            hist: vec![0; 10_001],
            ..Default::default()
        }
    }

    /// Records one tick: `period` measured against `nominal`; `late` if work overran the tick.
    pub fn record(&mut self, period: Duration, nominal: Duration, late: bool) {
        self.ticks += 1;
        self.overruns += u64::from(late);
        let j = (period.as_secs_f64() - nominal.as_secs_f64()).abs() * 1e6;
        self.max_jitter_us = self.max_jitter_us.max(j);
        if !self.hist.is_empty() {
            let bin = (j as usize).min(self.hist.len() - 1);
            self.hist[bin] += 1;
        }
    }

    /// Jitter percentile (0-1), µs.
    pub fn percentile(&self, p: f64) -> f64 {
        let total: u64 = self.hist.iter().map(|&c| u64::from(c)).sum();
        if total == 0 {
            return 0.0;
        }
        let want = (p * total as f64).ceil() as u64;
        let mut acc = 0u64;
        for (i, &c) in self.hist.iter().enumerate() {
            acc += u64::from(c);
            if acc >= want {
                return i as f64;
            }
        }
        (self.hist.len() - 1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_due_follow_the_clock() {
        let h = 1.0 / 240.0 / 200.0; // 200 steps per wingbeat at 240 Hz
        assert_eq!(
            steps_due(Duration::from_millis(10), Rate::Factor(1.0), h, 0, 1 << 20),
            480
        );
        assert_eq!(
            steps_due(
                Duration::from_millis(10),
                Rate::Factor(1.0),
                h,
                470,
                1 << 20
            ),
            10
        );
        assert_eq!(
            steps_due(Duration::from_millis(10), Rate::Factor(0.01), h, 0, 1 << 20),
            4
        );
        assert_eq!(
            steps_due(
                Duration::from_millis(10),
                Rate::Factor(1.0),
                h,
                500,
                1 << 20
            ),
            0
        );
        assert_eq!(
            steps_due(Duration::from_secs(10), Rate::Factor(1.0), h, 0, 1000),
            1000
        );
        assert_eq!(steps_due(Duration::ZERO, Rate::Max, h, 0, 64), 64);
        assert_eq!(Rate::parse("max"), Ok(Rate::Max));
        assert_eq!(Rate::parse("0.01"), Ok(Rate::Factor(0.01)));
        assert!(
            Rate::parse("-1").is_err() && Rate::parse("nan").is_err() && Rate::parse("x").is_err()
        );
    }

    #[test]
    fn jitter_percentiles() {
        let mut s = LoopStats::new();
        let nominal = Duration::from_millis(1);
        for us in [1000u64, 1002, 1010, 1100, 999] {
            s.record(Duration::from_micros(us), nominal, us > 1050);
        }
        assert_eq!(s.ticks, 5);
        assert_eq!(s.overruns, 1);
        assert_eq!(s.percentile(0.5), 2.0);
        assert_eq!(s.percentile(1.0), 100.0);
        assert_eq!(s.max_jitter_us.round(), 100.0);
    }
}
