//! Grids over the four coefficients: axis specifications (`from:to:step`, lists), the thesis's
//! 1000-case grid of §3.2, case numbering and interleaved shards.

use crate::model::Coefficients;
use crate::readable::Readable;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum GridError {
    #[error("{axis}: cannot read `{spec}` (expected FROM:TO:STEP, a comma list, or one number)")]
    Syntax { axis: &'static str, spec: String },
    #[error("{axis}: {message}")]
    Invalid { axis: &'static str, message: String },
    #[error("shard `{0}`: expected K/N with 1 <= K <= N")]
    Shard(String),
}

/// Parses one axis: `FROM:TO:STEP` (inclusive of TO when it lies on the grid, to 1e-9 of a
/// step), `a,b,c`, or a single value. Values must be finite and non-negative.
pub fn parse_axis(axis: &'static str, spec: &str) -> Result<Vec<f64>, GridError> {
    let bad = || GridError::Syntax {
        axis,
        spec: spec.to_string(),
    };
    let num = |s: &str| s.trim().parse::<f64>().map_err(|_| bad());
    let values: Vec<f64> = if spec.contains(':') {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        let (from, to, step) = (num(parts[0])?, num(parts[1])?, num(parts[2])?);
        if !(step.is_finite() && step > 0.0 && from.is_finite() && to.is_finite()) || to < from {
            return Err(GridError::Invalid {
                axis,
                message: format!("`{spec}` needs finite FROM <= TO and STEP > 0"),
            });
        }
        let n = ((to - from) / step + 1e-9).floor() as usize + 1;
        if n > 1_000_000 {
            return Err(GridError::Invalid {
                axis,
                message: format!("`{spec}` has {n} values (at most 1e6)"),
            });
        }
        // from + i·step, rounded to 12 significant digits so 30 + 20 i prints as 30, 50, ...
        (0..n).map(|i| round_sig(from + i as f64 * step)).collect()
    } else {
        spec.split(',').map(num).collect::<Result<_, _>>()?
    };
    if values.is_empty() {
        return Err(bad());
    }
    if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(GridError::Invalid {
            axis,
            message: format!("value {} must be finite and >= 0", Readable(*v)),
        });
    }
    Ok(values)
}

fn round_sig(x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let e = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(11 - e);
    (x * scale).round() / scale
}

/// The product grid k̂φ × k̂θ × k̂ψ × M̂max. Case i runs k̂θ fastest, then k̂ψ, k̂φ, M̂max, so a
/// (k̂θ, k̂ψ) slice is row-major with k̂θ along the rows (the thesis's contour axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub k_phi: Vec<f64>,
    pub k_theta: Vec<f64>,
    pub k_psi: Vec<f64>,
    pub m_max: Vec<f64>,
}

impl Grid {
    /// Thesis §3.2: k̂θ 30..2010 step 20, k̂ψ 2..20 step 2, k̂φ 33.92, M̂max 21 (1000 cases).
    pub fn thesis_3_2() -> Self {
        Self {
            k_phi: vec![33.92],
            k_theta: (0..100).map(|i| 30.0 + 20.0 * i as f64).collect(),
            k_psi: (1..=10).map(|i| 2.0 * i as f64).collect(),
            m_max: vec![21.0],
        }
    }

    pub fn len(&self) -> usize {
        self.k_phi.len() * self.k_theta.len() * self.k_psi.len() * self.m_max.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Coefficients of case `i` (0-based).
    pub fn case(&self, i: usize) -> Coefficients {
        let nt = self.k_theta.len();
        let np = self.k_psi.len();
        let nf = self.k_phi.len();
        Coefficients {
            k_theta: self.k_theta[i % nt],
            k_psi: self.k_psi[(i / nt) % np],
            k_phi: self.k_phi[(i / (nt * np)) % nf],
            m_max: self.m_max[i / (nt * np * nf)],
        }
    }

    /// The axes with more than one value, in the order k̂θ, k̂ψ, k̂φ, M̂max.
    pub fn swept_axes(&self) -> Vec<(&'static str, &[f64])> {
        [
            ("k_theta", &self.k_theta[..]),
            ("k_psi", &self.k_psi[..]),
            ("k_phi", &self.k_phi[..]),
            ("m_max", &self.m_max[..]),
        ]
        .into_iter()
        .filter(|(_, v)| v.len() > 1)
        .collect()
    }
}

/// The K-th of N interleaved slices (1-based): cases i with i mod N = K − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    pub fn parse(spec: &str) -> Result<Self, GridError> {
        let bad = || GridError::Shard(spec.to_string());
        let (k, n) = spec.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// The case indices of this shard.
    pub fn indices(&self, len: usize) -> impl Iterator<Item = usize> + use<> {
        (self.k - 1..len).step_by(self.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_specs() {
        assert_eq!(
            parse_axis("k_psi", "2:20:2").unwrap(),
            (1..=10).map(|i| 2.0 * i as f64).collect::<Vec<_>>()
        );
        let t = parse_axis("k_theta", "30:2010:20").unwrap();
        assert_eq!((t.len(), t[0], t[99]), (100, 30.0, 2010.0));
        assert_eq!(parse_axis("k_phi", "33.92").unwrap(), vec![33.92]);
        assert_eq!(
            parse_axis("m_max", "17,19,21").unwrap(),
            vec![17.0, 19.0, 21.0]
        );
        assert_eq!(parse_axis("x", "0.1:0.3:0.1").unwrap(), vec![0.1, 0.2, 0.3]);
        assert!(parse_axis("x", "1:2").is_err());
        assert!(parse_axis("x", "3:1:1").is_err());
        assert!(parse_axis("x", "1:2:0").is_err());
        assert!(parse_axis("x", "a,b").is_err());
        assert!(parse_axis("x", "-1").is_err());
        assert!(parse_axis("x", "nan").is_err());
    }

    #[test]
    fn thesis_grid_and_case_order() {
        let g = Grid::thesis_3_2();
        assert_eq!(g.len(), 1000);
        let c = g.case(0);
        assert_eq!((c.k_theta, c.k_psi), (30.0, 2.0));
        let c = g.case(101);
        assert_eq!((c.k_theta, c.k_psi), (50.0, 4.0));
        assert_eq!(g.swept_axes().len(), 2);
    }

    #[test]
    fn shards_partition_the_cases() {
        let mut seen = vec![0; 1000];
        for k in 1..=7 {
            for i in (Shard { k, n: 7 }).indices(1000) {
                seen[i] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n == 1));
        assert!(
            Shard::parse("0/3").is_err()
                && Shard::parse("4/3").is_err()
                && Shard::parse("x").is_err()
        );
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
    }
}
