//! Interpolation of a rectilinear grid with missing values: cubic convolution (Keys, a = −0.5,
//! i.e. Catmull-Rom, the "cubic" of MATLAB's interp2) in index space, falling back to bilinear
//! where a missing node is in the 4 × 4 stencil. A point whose nearest node is missing has no
//! value, so the gaps are exactly the cells (midpoint to midpoint) of the missing nodes; in
//! the rest of a cell with missing corners the bilinear weights of the present corners are
//! renormalised.

/// A validated grid: axes strictly increasing and finite, `z[iy * nx + ix]` finite or None.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Grid {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<Option<f64>>,
    /// The values with one ring of linearly extrapolated nodes around them, (nx + 2) × (ny + 2),
    /// so that every cubic stencil is a plain lookup (empty for grids under 2 × 2).
    ext: Vec<Option<f64>>,
}

/// Where a coordinate falls on an axis: interval `i` (between nodes i and i + 1) and the
/// fraction `t` across it, in [0, 1] (or up to half a cell beyond for the outer intervals,
/// to continue the interpolant outwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Locus {
    pub i: usize,
    pub t: f64,
}

/// Locates `v` on `axis` (at least two nodes); None outside [first, last].
pub(crate) fn locate(axis: &[f64], v: f64) -> Option<Locus> {
    let n = axis.len();
    if n < 2 || !(v >= axis[0] && v <= axis[n - 1]) {
        return None;
    }
    let i = axis.partition_point(|&a| a <= v).clamp(1, n - 1) - 1;
    let t = (v - axis[i]) / (axis[i + 1] - axis[i]);
    Some(Locus {
        i,
        t: t.clamp(0.0, 1.0),
    })
}

/// Catmull-Rom weights at fraction t for nodes −1, 0, 1, 2.
fn weights(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

impl Grid {
    /// A grid from checked axes and values (`z.len() == x.len() * y.len()`).
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: Vec<Option<f64>>) -> Self {
        let mut g = Self {
            x,
            y,
            z,
            ext: Vec::new(),
        };
        let (nx, ny) = (g.nx() as isize, g.ny() as isize);
        if nx >= 2 && ny >= 2 && g.z.len() == g.nx() * g.ny() {
            g.ext = (-1..=ny)
                .flat_map(|iy| (-1..=nx).map(move |ix| (ix, iy)))
                .map(|(ix, iy)| g.node(ix, iy))
                .collect();
        }
        g
    }

    pub fn nx(&self) -> usize {
        self.x.len()
    }
    pub fn ny(&self) -> usize {
        self.y.len()
    }

    /// The value at node (ix, iy).
    pub fn at(&self, ix: usize, iy: usize) -> Option<f64> {
        self.z.get(iy * self.nx() + ix).copied().flatten()
    }

    /// Node value with one node of linear extrapolation beyond each edge.
    fn node(&self, ix: isize, iy: isize) -> Option<f64> {
        let (nx, ny) = (self.nx() as isize, self.ny() as isize);
        if ix < 0 {
            return Some(2.0 * self.node(0, iy)? - self.node(1, iy)?);
        }
        if ix >= nx {
            return Some(2.0 * self.node(nx - 1, iy)? - self.node(nx - 2, iy)?);
        }
        if iy < 0 {
            return Some(2.0 * self.node(ix, 0)? - self.node(ix, 1)?);
        }
        if iy >= ny {
            return Some(2.0 * self.node(ix, ny - 1)? - self.node(ix, ny - 2)?);
        }
        self.at(ix as usize, iy as usize)
    }

    /// The interpolated value at loci `(lx, ly)` (the grid has at least 2 × 2 nodes).
    pub fn sample(&self, lx: Locus, ly: Locus) -> Option<f64> {
        let (i, j) = (lx.i, ly.i);
        let near = |l: Locus| l.i + usize::from(l.t > 0.5);
        self.at(near(lx), near(ly))?;
        let corners = [
            self.at(i, j),
            self.at(i + 1, j),
            self.at(i, j + 1),
            self.at(i + 1, j + 1),
        ];
        let [Some(c00), Some(c10), Some(c01), Some(c11)] = corners else {
            let (tx, ty) = (lx.t.clamp(0.0, 1.0), ly.t.clamp(0.0, 1.0));
            let w = [
                (1.0 - tx) * (1.0 - ty),
                tx * (1.0 - ty),
                (1.0 - tx) * ty,
                tx * ty,
            ];
            let (sum, wsum) = corners
                .iter()
                .zip(w)
                .filter_map(|(c, w)| c.map(|c| (c * w, w)))
                .fold((0.0, 0.0), |(s, ws), (a, b)| (s + a, ws + b));
            return (wsum > 0.0).then(|| sum / wsum);
        };
        let (tx, ty) = (lx.t, ly.t);
        let bilinear =
            || (1.0 - ty) * ((1.0 - tx) * c00 + tx * c10) + ty * ((1.0 - tx) * c01 + tx * c11);
        Some(self.cubic(i, j, tx, ty).unwrap_or_else(bilinear))
    }

    /// Cubic convolution over the 4 × 4 stencil of cell (i, j); None if a stencil node is
    /// missing.
    fn cubic(&self, i: usize, j: usize, tx: f64, ty: f64) -> Option<f64> {
        let (wx, wy) = (weights(tx), weights(ty));
        let stride = self.nx() + 2;
        let mut acc = 0.0;
        // Stencil rows j − 1 ..= j + 2 and columns i − 1 ..= i + 2 are ext rows j ..= j + 3
        // and columns i ..= i + 3.
        for (b, wyb) in wy.iter().enumerate() {
            let start = (j + b) * stride + i;
            let row = self.ext.get(start..start + 4)?;
            let mut r = 0.0;
            for (v, wxa) in row.iter().zip(&wx) {
                r += wxa * (*v)?;
            }
            acc += wyb * r;
        }
        Some(acc)
    }

    /// Finite (min, max) of the node values; None if there are none.
    pub fn value_range(&self) -> Option<(f64, f64)> {
        self.z.iter().flatten().fold(None, |acc, &v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(f: impl Fn(f64, f64) -> f64) -> Grid {
        let x: Vec<f64> = (0..6).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..4).map(|i| 2.0 * i as f64).collect();
        let z = y
            .iter()
            .flat_map(|&b| x.iter().map(move |&a| (a, b)))
            .map(|(a, b)| Some(f(a, b)))
            .collect();
        Grid::new(x, y, z)
    }

    #[test]
    fn reproduces_nodes_and_linear_functions() {
        let g = grid(|a, b| 3.0 * a - 2.0 * b + 1.0);
        for &(xv, yv) in &[(0.0, 0.0), (2.5, 3.1), (5.0, 6.0), (0.3, 5.9)] {
            let v = g
                .sample(locate(&g.x, xv).unwrap(), locate(&g.y, yv).unwrap())
                .unwrap();
            assert!((v - (3.0 * xv - 2.0 * yv + 1.0)).abs() < 1e-12, "{v}");
        }
        assert!(locate(&g.x, 5.01).is_none());
    }

    #[test]
    fn missing_node_cell_is_missing_and_missing_stencil_is_bilinear() {
        let mut g = grid(|a, b| a * a + b);
        g.z[2 * 6 + 2] = None;
        let g = Grid::new(g.x, g.y, g.z);
        let s = |xv, yv| g.sample(locate(&g.x, xv).unwrap(), locate(&g.y, yv).unwrap());
        // Nearest node (2, y = 4) is missing.
        assert_eq!(s(1.8, 3.8), None);
        assert_eq!(s(2.4, 4.9), None);
        // Nearest node (1, 4) is present: the three present corners, renormalised.
        let v = s(1.25, 3.5).unwrap();
        let (w00, w10, w01) = (0.75 * 0.25, 0.25 * 0.25, 0.75 * 0.75);
        let expect = (w00 * 3.0 + w10 * 6.0 + w01 * 5.0) / (w00 + w10 + w01);
        assert!((v - expect).abs() < 1e-12, "{v} {expect}");
        // Cell (3..4, 0..2) has its corners but (2, 2·2) is in the stencil: bilinear.
        let v = s(3.5, 1.0).unwrap();
        let bilinear = 0.5 * (0.5 * (9.0 + 16.0) + 0.5 * (11.0 + 18.0));
        assert!((v - bilinear).abs() < 1e-12, "{v}");
    }
}
