//! Wingbeats and the stroke cycle τ of eq. 3.1: τ = (t̂ − t̂_φmin,n) / (t̂_φmin,n+1 − t̂_φmin,n),
//! so τ < 0.5 is the downstroke (from the stroke minimum) and τ ≥ 0.5 the upstroke.

/// Stroke-cycle clock built from the times of the stroke minima.
#[derive(Debug, Clone)]
pub struct StrokeCycle<'a> {
    minima: &'a [f64],
}

impl<'a> StrokeCycle<'a> {
    pub fn new(minima: &'a [f64]) -> Self {
        Self { minima }
    }

    /// (wingbeat index n, τ) at time `t`: n counts the minima passed (0 before the first).
    /// Outside the bracketed range the nearest cycle's length is used; with fewer than two
    /// minima the drive period (1) is.
    pub fn at(&self, t: f64) -> (usize, f64) {
        let m = self.minima;
        let n = m.partition_point(|&x| x <= t);
        let period = |i: usize| -> f64 {
            if m.len() >= 2 {
                let i = i.clamp(1, m.len() - 1);
                m[i] - m[i - 1]
            } else {
                1.0
            }
        };
        if m.is_empty() {
            return (0, t.rem_euclid(1.0));
        }
        let (start, len) = if n == 0 {
            (m[0] - period(1), period(1))
        } else if n < m.len() {
            (m[n - 1], m[n] - m[n - 1])
        } else {
            (m[n - 1], period(m.len() - 1))
        };
        let tau = ((t - start) / len).rem_euclid(1.0);
        (n, tau)
    }

    /// The complete cycles [t_n, t_n+1] lying inside `[from, to]`.
    pub fn cycles_within(&self, from: f64, to: f64) -> Vec<(f64, f64)> {
        self.minima
            .windows(2)
            .filter(|w| w[0] >= from - 1e-12 && w[1] <= to + 1e-12)
            .map(|w| (w[0], w[1]))
            .collect()
    }
}
