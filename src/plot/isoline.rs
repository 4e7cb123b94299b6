//! Iso-lines by marching squares on a sampled field, and chaining of segments into polylines
//! (also used for the region outlines).

use std::collections::HashMap;
use std::hash::Hash;

/// Joins segments that share end points into polylines (closed loops repeat their first key).
pub(crate) fn chain<K: Copy + Eq + Hash>(segments: &[(K, K)]) -> Vec<Vec<K>> {
    let mut ends: HashMap<K, Vec<usize>> = HashMap::new();
    for (i, (a, b)) in segments.iter().enumerate() {
        ends.entry(*a).or_default().push(i);
        ends.entry(*b).or_default().push(i);
    }
    let mut used = vec![false; segments.len()];
    let next = |at: K, used: &[bool]| -> Option<usize> {
        ends.get(&at)?.iter().copied().find(|&i| !used[i])
    };
    let other = |i: usize, k: K| {
        let (a, b) = segments[i];
        if a == k { b } else { a }
    };
    let mut lines = Vec::new();
    // Start at open ends first (a key used by exactly one segment), then the loops.
    let starts: Vec<usize> = (0..segments.len())
        .filter(|&i| {
            let (a, b) = segments[i];
            ends[&a].len() == 1 || ends[&b].len() == 1
        })
        .chain(0..segments.len())
        .collect();
    for s in starts {
        if used[s] {
            continue;
        }
        used[s] = true;
        let (a, b) = segments[s];
        let (first, mut at) = if ends[&a].len() == 1 { (a, b) } else { (b, a) };
        let mut line = vec![first, at];
        while let Some(i) = next(at, &used) {
            used[i] = true;
            at = other(i, at);
            line.push(at);
        }
        lines.push(line);
    }
    lines
}

/// Values sampled on a regular lattice of `nx` × `ny` points (row-major, row 0 first).
pub(crate) struct Lattice<'a> {
    pub nx: usize,
    pub ny: usize,
    pub v: &'a [Option<f64>],
}

/// An edge of the lattice: horizontal (k, l)-(k+1, l) or vertical (k, l)-(k, l+1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Edge {
    k: usize,
    l: usize,
    vertical: bool,
}

impl Lattice<'_> {
    fn at(&self, k: usize, l: usize) -> Option<f64> {
        self.v.get(l * self.nx + k).copied().flatten()
    }

    /// Polylines of the level set {v = level} in lattice coordinates (k, l), fractional along
    /// the edges. Cells with a missing corner are skipped.
    pub fn isolines(&self, level: f64) -> Vec<Vec<(f64, f64)>> {
        let mut segs: Vec<(Edge, Edge)> = Vec::new();
        let mut cross: HashMap<Edge, (f64, f64)> = HashMap::new();
        for l in 0..self.ny.saturating_sub(1) {
            for k in 0..self.nx.saturating_sub(1) {
                let (Some(a), Some(b), Some(c), Some(d)) = (
                    self.at(k, l),
                    self.at(k + 1, l),
                    self.at(k + 1, l + 1),
                    self.at(k, l + 1),
                ) else {
                    continue;
                };
                // Corners counter-clockwise: a (k,l), b (k+1,l), c (k+1,l+1), d (k,l+1).
                let idx = usize::from(a > level)
                    | usize::from(b > level) << 1
                    | usize::from(c > level) << 2
                    | usize::from(d > level) << 3;
                if idx == 0 || idx == 15 {
                    continue;
                }
                let frac = |p: f64, q: f64| ((level - p) / (q - p)).clamp(0.0, 1.0);
                let bottom = Edge {
                    k,
                    l,
                    vertical: false,
                };
                let right = Edge {
                    k: k + 1,
                    l,
                    vertical: true,
                };
                let top = Edge {
                    k,
                    l: l + 1,
                    vertical: false,
                };
                let left = Edge {
                    k,
                    l,
                    vertical: true,
                };
                let mut pos = |e: Edge, p: f64, q: f64| {
                    cross.entry(e).or_insert_with(|| {
                        let f = frac(p, q);
                        if e.vertical {
                            (e.k as f64, e.l as f64 + f)
                        } else {
                            (e.k as f64 + f, e.l as f64)
                        }
                    });
                    e
                };
                let (eb, er, et, el) = (
                    pos(bottom, a, b),
                    pos(right, b, c),
                    pos(top, d, c),
                    pos(left, a, d),
                );
                let centre_high = 0.25 * (a + b + c + d) > level;
                let pairs: &[(Edge, Edge)] = match idx {
                    1 | 14 => &[(el, eb)],
                    2 | 13 => &[(eb, er)],
                    3 | 12 => &[(el, er)],
                    4 | 11 => &[(er, et)],
                    6 | 9 => &[(eb, et)],
                    7 | 8 => &[(el, et)],
                    5 if centre_high => &[(el, et), (eb, er)],
                    5 => &[(el, eb), (er, et)],
                    10 if centre_high => &[(el, eb), (er, et)],
                    10 => &[(el, et), (eb, er)],
                    _ => &[],
                };
                segs.extend_from_slice(pairs);
            }
        }
        chain(&segs)
            .into_iter()
            .map(|line| line.iter().filter_map(|e| cross.get(e).copied()).collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_is_one_closed_loop() {
        let n = 21;
        let v: Vec<Option<f64>> = (0..n * n)
            .map(|i| {
                let (k, l) = ((i % n) as f64 - 10.0, (i / n) as f64 - 10.0);
                Some((k * k + l * l).sqrt())
            })
            .collect();
        let lines = Lattice {
            nx: n,
            ny: n,
            v: &v,
        }
        .isolines(5.0);
        assert_eq!(lines.len(), 1);
        let line = &lines[0];
        assert_eq!(line.first(), line.last());
        for (k, l) in line {
            let r = ((k - 10.0).powi(2) + (l - 10.0).powi(2)).sqrt();
            assert!((r - 5.0).abs() < 0.1, "{r}");
        }
    }

    #[test]
    fn open_chain() {
        let lines = chain(&[(2, 3), (1, 2), (3, 4)]);
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0].len(), 4);
    }
}
