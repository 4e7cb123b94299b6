//! When a run's motion repeats: the state at successive drive-period boundaries compared in the
//! solver's own error norm. The wing is driven with period 1 in t̂, so the map from one period
//! boundary to the next is the same map at every boundary: a state it returns (to within the
//! tolerance's noise) is a periodic motion, and the wingbeats after it repeat the one before
//! (docs/model.md §19, "Wingbeats that only repeat").

/// The largest change of the state over one period, in units of the solver's tolerance
/// (atol + rtol |y|, the largest over the components), at which the motion is taken as
/// repeating: at rtol 1e-6 a relative change of 1e-9.
pub const SETTLED: f64 = 1e-3;

/// The change must also have shrunk by at least this factor over the period before: the motion
/// contracts onto its orbit, so what is left of the transient (the sum of the changes to come,
/// geometrically smaller) is no larger than the last change.
pub const CONTRACTION: f64 = 0.5;

/// The states at the period boundaries seen so far: the last one and the change that led to it.
#[derive(Debug, Clone)]
pub struct Settling<const N: usize> {
    last: Option<[f64; N]>,
    change: f64,
}

impl<const N: usize> Default for Settling<N> {
    fn default() -> Self {
        Self {
            last: None,
            change: f64::INFINITY,
        }
    }
}

impl<const N: usize> Settling<N> {
    /// Takes the state `y` at the next period boundary, under the tolerances `rtol`, `atol`
    /// in force; true if the motion repeats from there.
    pub fn settled(&mut self, y: &[f64; N], rtol: f64, atol: f64) -> bool {
        let change = self
            .last
            .as_ref()
            .map_or(f64::INFINITY, |prev| change(prev, y, rtol, atol));
        // Two changes seen, the second at most half the first: a contraction, not a chance.
        let repeats =
            change <= SETTLED && self.change.is_finite() && change <= CONTRACTION * self.change;
        self.last = Some(*y);
        self.change = change;
        repeats
    }
}

/// max over i of |b_i − a_i| / (atol + rtol max(|a_i|, |b_i|)); infinite if not finite.
fn change<const N: usize>(a: &[f64; N], b: &[f64; N], rtol: f64, atol: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        let d = (y - x).abs() / (atol + rtol * x.abs().max(y.abs()));
        if !d.is_finite() {
            return f64::INFINITY;
        }
        worst = worst.max(d);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A transient decaying by μ per period onto a fixed point, seen at the boundaries.
    fn boundaries(mu: f64, start: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|k| {
                let e = start * mu.powi(k as i32);
                [1.0 + e, -2.0 + 0.5 * e]
            })
            .collect()
    }

    fn first_settled(states: &[[f64; 2]]) -> Option<usize> {
        let mut s = Settling::default();
        states.iter().position(|y| s.settled(y, 1e-6, 1e-9))
    }

    #[test]
    fn a_contracting_transient_settles_once_its_change_is_below_the_bound() {
        let states = boundaries(0.2, 1e-3, 20);
        let n = first_settled(&states).expect("settles");
        // The change from k−1 to k is start μ^(k−1) (1 − μ) relative to |y| ~ 1: 1e-9 and below.
        let change = |k: usize| 1e-3 * 0.2f64.powi(k as i32 - 1) * 0.8;
        assert!(change(n) <= 1e-9 * 1.0001, "{n}: {:e}", change(n));
        assert!(change(n - 1) > 1e-9, "{n}");
        // What is left of the transient after it is below the change just seen.
        let left = 1e-3 * 0.2f64.powi(n as i32);
        assert!(left <= change(n));
    }

    #[test]
    fn a_slow_or_growing_change_does_not_settle() {
        // Small but hardly shrinking: the rest of the way may be far larger than one change.
        assert_eq!(first_settled(&boundaries(0.9, 1e-9, 40)), None);
        assert_eq!(first_settled(&boundaries(1.1, 1e-12, 40)), None);
    }

    #[test]
    fn a_period_two_motion_does_not_settle() {
        let states: Vec<[f64; 2]> = (0..20)
            .map(|k| if k % 2 == 0 { [1.0, 0.0] } else { [1.1, 0.0] })
            .collect();
        assert_eq!(first_settled(&states), None);
    }

    #[test]
    fn a_non_finite_state_never_settles() {
        let mut s = Settling::default();
        assert!(!s.settled(&[f64::NAN], 1e-6, 1e-9));
        assert!(!s.settled(&[f64::NAN], 1e-6, 1e-9));
        assert!(!s.settled(&[1.0], 1e-6, 1e-9));
    }

    #[test]
    fn an_exactly_repeating_state_settles_at_the_third_boundary() {
        // Two changes are needed to see a contraction.
        let mut s = Settling::default();
        assert!(!s.settled(&[1.0, 2.0], 1e-6, 1e-9));
        assert!(!s.settled(&[1.0, 2.0], 1e-6, 1e-9));
        assert!(s.settled(&[1.0, 2.0], 1e-6, 1e-9));
    }
}
