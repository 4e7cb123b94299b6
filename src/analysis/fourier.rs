//! The three-harmonic Fourier fit of eqs. 3.30-3.32, q = q₀ + Σᵢ qᵢ sin(ω i t̂ + α_qi), and the
//! estimate of the response frequency ω it is fitted at.
//!
//! Two paths: for a motion that repeats every drive period, sampled uniformly over whole periods,
//! the least-squares fit at multiples of the drive frequency is a discrete Fourier transform
//! ([`PeriodicGrid`], table look-ups only); for anything else a general least-squares fit at an
//! estimated frequency ([`fit`], [`response_frequency`]).

use nalgebra::{SMatrix, SVector};
use serde::Serialize;
use std::f64::consts::TAU;

/// Number of harmonics in eqs. 3.30-3.32.
pub const HARMONICS: usize = 3;

/// One fitted angle. Angles (a0, amplitudes, phases) in radians; `frequency` in rad per unit
/// non-dimensional time (2π = once per drive period, as in Tables 4.4-4.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FourierSeries {
    pub frequency: f64,
    pub a0: f64,
    pub amplitude: [f64; HARMONICS],
    pub phase: [f64; HARMONICS],
    /// RMS of the residual, rad.
    pub residual_rms: f64,
}

impl FourierSeries {
    pub fn eval(&self, t: f64) -> f64 {
        let mut q = self.a0;
        for i in 0..HARMONICS {
            q += self.amplitude[i] * (self.frequency * (i + 1) as f64 * t + self.phase[i]).sin();
        }
        q
    }

    /// From q₀ and the sine/cosine coefficients: qᵢ sin(x + α) = qᵢ cos α sin x + qᵢ sin α cos x,
    /// so qᵢ = √(sᵢ² + cᵢ²), αᵢ = atan2(cᵢ, sᵢ).
    fn from_coefficients(frequency: f64, a0: f64, sc: [(f64, f64); HARMONICS]) -> Self {
        let mut out = Self {
            frequency,
            a0,
            amplitude: [0.0; HARMONICS],
            phase: [0.0; HARMONICS],
            residual_rms: 0.0,
        };
        for (i, (s, c)) in sc.into_iter().enumerate() {
            out.amplitude[i] = s.hypot(c);
            out.phase[i] = c.atan2(s);
        }
        out
    }
}

/// sin(k x), cos(k x) for k = 1..=N from one sin_cos, by the angle-addition recurrence.
#[inline]
fn harmonics<const N: usize>(x: f64) -> ([f64; N], [f64; N]) {
    let (s1, c1) = x.sin_cos();
    let (mut s, mut c) = ([0.0; N], [0.0; N]);
    let (mut sk, mut ck) = (s1, c1);
    for k in 0..N {
        s[k] = sk;
        c[k] = ck;
        (sk, ck) = (sk * c1 + ck * s1, ck * c1 - sk * s1);
    }
    (s, c)
}

/// General least-squares fit of q₀ + Σ (sᵢ sin iωt + cᵢ cos iωt) at any sample times.
pub fn fit(t: &[f64], q: &[f64], frequency: f64) -> FourierSeries {
    let [out] = fit_many(t, [q], frequency);
    out
}

/// Number of basis functions: 1, then sin and cos of each harmonic.
const BASIS: usize = 2 * HARMONICS + 1;
type Basis = SVector<f64, BASIS>;

/// The basis at successive sample times. For evenly spaced times ([`even_spacing`], as a
/// fixed-step trajectory's are) the harmonics are rotated from the previous sample's by the
/// spacing's, recomputed from `sin_cos` every [`ANCHOR_SAMPLES`] samples: the rotation adds
/// about an ulp per sample, which is the rounding that ω t̂ itself carries at t̂ ≈ 10 (the
/// real-time tracker's samples: one `sin_cos` per 8 samples instead of one each).
struct BasisWalk {
    frequency: f64,
    /// sin, cos of the harmonics of ω Δt, for evenly spaced times.
    step: Option<([f64; HARMONICS], [f64; HARMONICS])>,
    prev: ([f64; HARMONICS], [f64; HARMONICS]),
    since_anchor: usize,
}

/// See [`BasisWalk`].
const ANCHOR_SAMPLES: usize = 8;

impl BasisWalk {
    /// `spacing`: Δt of evenly spaced times, or None.
    fn new(frequency: f64, spacing: Option<f64>) -> Self {
        Self {
            frequency,
            step: spacing.map(|dt| harmonics::<HARMONICS>(frequency * dt)),
            prev: ([0.0; HARMONICS], [0.0; HARMONICS]),
            since_anchor: ANCHOR_SAMPLES,
        }
    }

    fn at(&mut self, ti: f64) -> Basis {
        let (s, c) = match &self.step {
            Some((ds, dc)) if self.since_anchor < ANCHOR_SAMPLES => {
                self.since_anchor += 1;
                let (sp, cp) = &self.prev;
                let mut s = [0.0; HARMONICS];
                let mut c = [0.0; HARMONICS];
                for k in 0..HARMONICS {
                    s[k] = sp[k] * dc[k] + cp[k] * ds[k];
                    c[k] = cp[k] * dc[k] - sp[k] * ds[k];
                }
                (s, c)
            }
            _ => {
                self.since_anchor = 0;
                harmonics::<HARMONICS>(self.frequency * ti)
            }
        };
        self.prev = (s, c);
        let mut b = Basis::zeros();
        b[0] = 1.0;
        for i in 0..HARMONICS {
            b[1 + 2 * i] = s[i];
            b[2 + 2 * i] = c[i];
        }
        b
    }
}

/// (t₀, Δt) if the times are evenly spaced to 1e-9 of the spacing (at least 8 of them), with Δt
/// the mean spacing.
fn even_spacing(t: &[f64]) -> Option<(f64, f64)> {
    let n = t.len();
    if n < 8 {
        return None;
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return None;
    }
    let tol = 1e-9 * dt;
    t.windows(2)
        .all(|w| ((w[1] - w[0]) - dt).abs() <= tol)
        .then_some((t[0], dt))
}

/// Σᵢ b(θᵢ) b(θᵢ)ᵀ over θᵢ = a + iδ, i = 0..n, in closed form: every entry is a sum of cos or sin
/// of m θᵢ (m ≤ 2·HARMONICS) by the product formulas, and Σᵢ e^{imθᵢ} = e^{imc} sin(mnδ/2) /
/// sin(mδ/2) with c = a + (n − 1)δ/2 (the Dirichlet kernel). None where a sin(mδ/2) nears 0
/// (δ near a multiple of 2π/m), for the summation to take over.
fn normal_matrix_even(a: f64, delta: f64, n: usize) -> Option<SMatrix<f64, BASIS, BASIS>> {
    const M: usize = 2 * HARMONICS;
    let nf = n as f64;
    let c = a + 0.5 * (nf - 1.0) * delta;
    // e^{imc}, e^{imδ/2}, e^{imnδ/2} for m = 1..M by complex powers.
    let powers = |x: f64| {
        let (s1, c1) = x.sin_cos();
        let mut out = [(1.0, 0.0); M + 1];
        for m in 1..=M {
            let (re, im) = out[m - 1];
            out[m] = (re * c1 - im * s1, im * c1 + re * s1);
        }
        out
    };
    let (ec, eh, en) = (powers(c), powers(0.5 * delta), powers(0.5 * nf * delta));
    // Σ cos mθ and Σ sin mθ (index m; m = 0 is n, 0).
    let mut re = [nf; M + 1];
    let mut im = [0.0; M + 1];
    for m in 1..=M {
        let den = eh[m].1;
        if den.is_nan() || den.abs() <= 1e-9 {
            return None;
        }
        let d = en[m].1 / den;
        re[m] = d * ec[m].0;
        im[m] = d * ec[m].1;
    }
    // Signed sums for a difference k − l of either sign.
    let sin_sum = |m: isize| {
        if m >= 0 {
            im[m as usize]
        } else {
            -im[(-m) as usize]
        }
    };
    let cos_sum = |m: isize| re[m.unsigned_abs()];
    let mut ata = SMatrix::<f64, BASIS, BASIS>::zeros();
    ata[(0, 0)] = nf;
    for k in 1..=HARMONICS {
        let (sk, ck) = (2 * k - 1, 2 * k);
        ata[(0, sk)] = im[k];
        ata[(0, ck)] = re[k];
        for l in 1..=HARMONICS {
            let (sl, cl) = (2 * l - 1, 2 * l);
            let (p, d) = ((k + l) as isize, k as isize - l as isize);
            ata[(sk, sl)] = 0.5 * (cos_sum(d) - cos_sum(p));
            ata[(ck, cl)] = 0.5 * (cos_sum(d) + cos_sum(p));
            ata[(sk, cl)] = 0.5 * (sin_sum(p) + sin_sum(d));
        }
    }
    for r in 1..BASIS {
        ata[(r, 0)] = ata[(0, r)];
    }
    // The c_k s_l entries are the transposes of the s_k c_l ones.
    for k in 1..=HARMONICS {
        for l in 1..=HARMONICS {
            ata[(2 * l, 2 * k - 1)] = ata[(2 * k - 1, 2 * l)];
        }
    }
    Some(ata)
}

/// [`fit`] of several signals sampled at the same times, in one pass over the samples: the basis
/// and the normal matrix are built once (each result is bit for bit what [`fit`] gives for that
/// signal alone), and nothing is allocated (the real-time wingbeat tracker calls it). The
/// residual comes from the accumulated sums, Σ(q − Ax)² = Σq² − 2 xᵀAᵀq + xᵀAᵀAx: its rounding
/// is about 1e-16 Σq², so `residual_rms` is good to about 1e-8 of the signal's RMS (a second
/// pass would give it to rounding, at a third of the fit's cost).
pub fn fit_many<const K: usize>(t: &[f64], q: [&[f64]; K], frequency: f64) -> [FourierSeries; K] {
    let mut ata = SMatrix::<f64, BASIS, BASIS>::zeros();
    let mut atb = [Basis::zeros(); K];
    let mut qq = [0.0; K];
    let n = q.iter().fold(t.len(), |n, qk| n.min(qk.len()));
    // Evenly spaced samples (a fixed-step trajectory's) have their basis walked by rotation and
    // the normal matrix in closed form.
    let spacing = even_spacing(&t[..n]);
    let even = spacing.and_then(|(t0, dt)| normal_matrix_even(frequency * t0, frequency * dt, n));
    let mut walk = BasisWalk::new(frequency, spacing.map(|(_, dt)| dt));
    for (i, &ti) in t[..n].iter().enumerate() {
        let b = walk.at(ti);
        if even.is_none() {
            // The upper triangle of bbᵀ (the matrix is symmetric: mirrored below).
            for r in 0..BASIS {
                for col in r..BASIS {
                    ata[(r, col)] += b[r] * b[col];
                }
            }
        }
        for (k, qk) in q.iter().enumerate() {
            atb[k] += b * qk[i];
            qq[k] += qk[i] * qk[i];
        }
    }
    match even {
        Some(m) => ata = m,
        None => {
            for r in 0..BASIS {
                for col in 0..r {
                    ata[(r, col)] = ata[(col, r)];
                }
            }
        }
    }
    let ch = ata.cholesky();
    let x: [Basis; K] = std::array::from_fn(|k| {
        ch.as_ref()
            .map(|ch| ch.solve(&atb[k]))
            .unwrap_or_else(Basis::zeros)
    });
    std::array::from_fn(|k| {
        let mut sc = [(0.0, 0.0); HARMONICS];
        for (i, v) in sc.iter_mut().enumerate() {
            *v = (x[k][1 + 2 * i], x[k][2 + 2 * i]);
        }
        let mut out = FourierSeries::from_coefficients(frequency, x[k][0], sc);
        let ss = qq[k] - 2.0 * x[k].dot(&atb[k]) + x[k].dot(&(ata * x[k]));
        out.residual_rms = if n == 0 {
            0.0
        } else {
            (ss.max(0.0) / n as f64).sqrt()
        };
        out
    })
}

/// Uniform samples over whole drive periods: t̂ₙ = t̂₀ + n / P with t̂₀ an integer and the count
/// a multiple of P. Then sin(2π m t̂ₙ) = sin(2π m n / P), a table look-up, and the least-squares
/// coefficients at multiples of the drive frequency are the discrete Fourier sums (the basis is
/// orthogonal on such a grid).
#[derive(Debug, Clone)]
pub struct PeriodicGrid {
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl PeriodicGrid {
    pub fn new(samples_per_beat: usize) -> Self {
        let p = samples_per_beat.max(1);
        let (sin, cos) = (0..p)
            .map(|n| (TAU * n as f64 / p as f64).sin_cos())
            .unzip();
        Self { sin, cos }
    }

    fn period(&self) -> usize {
        self.sin.len()
    }

    /// (Σ q sin, Σ q cos) × 2/N at harmonic m of the drive frequency.
    fn coefficients(&self, q: &[f64], m: usize) -> (f64, f64) {
        let p = self.period();
        let (mut s, mut c) = (0.0, 0.0);
        let mut idx = 0usize;
        for &qi in q {
            s += qi * self.sin[idx];
            c += qi * self.cos[idx];
            idx = (idx + m) % p;
        }
        let k = 2.0 / q.len().max(1) as f64;
        (s * k, c * k)
    }

    /// Amplitude of harmonic m of the drive frequency.
    pub fn amplitude(&self, q: &[f64], m: usize) -> f64 {
        let (s, c) = self.coefficients(q, m);
        s.hypot(c)
    }

    /// The multiple k = 1..=4 of the drive frequency carrying the largest amplitude: the
    /// response frequency of a motion that repeats every drive period.
    pub fn response_multiple(&self, q: &[f64]) -> usize {
        (1..=4)
            .map(|k| (k, self.amplitude(q, k)))
            .fold((1, -1.0), |best, x| if x.1 > best.1 { x } else { best })
            .0
    }

    /// Fit at frequency k 2π (harmonics k, 2k, 3k of the drive).
    pub fn fit(&self, q: &[f64], k: usize) -> FourierSeries {
        let n = q.len().max(1) as f64;
        let a0 = q.iter().sum::<f64>() / n;
        let mut sc = [(0.0, 0.0); HARMONICS];
        for (i, v) in sc.iter_mut().enumerate() {
            *v = self.coefficients(q, k * (i + 1));
        }
        let mut out = FourierSeries::from_coefficients(TAU * k as f64, a0, sc);
        let p = self.period();
        let mut ss = 0.0;
        for (n_i, &qi) in q.iter().enumerate() {
            let mut model = a0;
            for (i, (s, c)) in sc.iter().enumerate() {
                let idx = (k * (i + 1) * n_i) % p;
                model += s * self.sin[idx] + c * self.cos[idx];
            }
            ss += (qi - model).powi(2);
        }
        out.residual_rms = (ss / n).sqrt();
        out
    }
}

/// Amplitude of the component of `q` at angular frequency `w`: the least-squares fit of
/// a sin wt + b cos wt to q − mean(q) (unbiased for a pure sinusoid, unlike the periodogram).
/// Uniform samples t₀ + n dt; sin/cos by rotation, one complex multiplication per sample.
fn uniform_amplitude(t0: f64, dt: f64, q: &[f64], mean: f64, w: f64) -> f64 {
    let (ds, dc) = (w * dt).sin_cos();
    let (mut sn, mut cs) = (w * t0).sin_cos();
    let (mut ss, mut sc, mut cc, mut qs, mut qc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &qi in q {
        let d = qi - mean;
        ss += sn * sn;
        sc += sn * cs;
        cc += cs * cs;
        qs += d * sn;
        qc += d * cs;
        (sn, cs) = (sn * dc + cs * ds, cs * dc - sn * ds);
    }
    let det = ss * cc - sc * sc;
    if det.abs() < 1e-300 {
        return 0.0;
    }
    ((cc * qs - sc * qc) / det).hypot((ss * qc - sc * qs) / det)
}

/// The response frequency of a motion that is not periodic at the drive period: the peak of
/// the least-squares amplitude spectrum between 0.25 and 4.25 times the drive frequency, on a
/// grid of 1/8 of the window's resolution, refined by golden section. `t` must be uniform; the
/// search uses at most 64 samples per drive period (the band ends far below their Nyquist
/// frequency).
pub fn response_frequency(t: &[f64], q: &[f64]) -> f64 {
    if t.len() < 8 {
        return TAU;
    }
    let span = t[t.len() - 1] - t[0];
    let per_beat = (t.len() - 1) as f64 / span.max(1e-9);
    let stride = ((per_beat / 64.0).floor() as usize).max(1);
    let qs: Vec<f64> = q.iter().step_by(stride).copied().collect();
    let (t0, dt) = (t[0], (t[1] - t[0]) * stride as f64);
    let mean = qs.iter().sum::<f64>() / qs.len() as f64;
    let amp = |w: f64| uniform_amplitude(t0, dt, &qs, mean, w);
    let step = TAU / span.max(1.0) / 8.0;
    let (lo, hi) = (0.25 * TAU, 4.25 * TAU);
    let mut best = (lo, 0.0);
    let mut w = lo;
    while w <= hi {
        let a = amp(w);
        if a > best.1 {
            best = (w, a);
        }
        w += step;
    }
    let (mut a, mut b) = (best.0 - step, best.0 + step);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
    let (mut f1, mut f2) = (amp(x1), amp(x2));
    for _ in 0..30 {
        if f1 > f2 {
            (b, x2, f2) = (x2, x1, f1);
            x1 = b - g * (b - a);
            f1 = amp(x1);
        } else {
            (a, x1, f1) = (x1, x2, f2);
            x2 = a + g * (b - a);
            f2 = amp(x2);
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signal(t: f64) -> f64 {
        0.1 + 0.9 * (TAU * t + 0.3).sin()
            + 0.2 * (2.0 * TAU * t - 1.0).sin()
            + 0.05 * (3.0 * TAU * t + 2.0).sin()
    }

    #[test]
    fn the_basis_walk_is_the_direct_basis_to_rounding() {
        // A fixed-step tracker's samples: evenly spaced up to the rounding of t += h, late in a
        // run.
        let h = 1.0 / 150.0;
        let mut t = vec![];
        let mut x = 1234.0;
        for _ in 0..300 {
            x += h;
            t.push(x);
        }
        let (_, dt) = even_spacing(&t).expect("evenly spaced");
        let w = TAU / 1.0003;
        let mut walk = BasisWalk::new(w, Some(dt));
        let mut worst: f64 = 0.0;
        for &ti in &t {
            let b = walk.at(ti);
            let (s, c) = harmonics::<HARMONICS>(w * ti);
            for i in 0..HARMONICS {
                worst = worst
                    .max((b[1 + 2 * i] - s[i]).abs())
                    .max((b[2 + 2 * i] - c[i]).abs());
            }
        }
        // ω t̂ ≈ 7750 carries ~1e-12 of rounding itself; the walk stays within that.
        assert!(worst < 1e-11, "{worst:e}");
        // An uneven gap (a crossing) is not evenly spaced: every sample from sin_cos then.
        let mut gap = t.clone();
        gap[170] += 0.3 * h;
        assert!(even_spacing(&gap).is_none());
    }

    #[test]
    fn the_closed_form_normal_matrix_is_the_sum() {
        for (a, delta, n) in [
            (0.3, 0.05, 120),
            (1234.5, TAU / 119.7, 121),
            (-2.0, 0.4, 9),
            (7.0, 1.3, 40),
        ] {
            let m = normal_matrix_even(a, delta, n).expect("closed form");
            let mut sum = SMatrix::<f64, BASIS, BASIS>::zeros();
            for i in 0..n {
                let (s, c) = harmonics::<HARMONICS>(a + i as f64 * delta);
                let mut b = Basis::zeros();
                b[0] = 1.0;
                for k in 0..HARMONICS {
                    b[1 + 2 * k] = s[k];
                    b[2 + 2 * k] = c[k];
                }
                sum += b * b.transpose();
            }
            let err = (m - sum).abs().max();
            assert!(
                err < 1e-11 * n as f64,
                "{a} {delta} {n}: {err:e}\n{m}\n{sum}"
            );
        }
        // δ a multiple of 2π/m: the kernel's denominator vanishes; the summation takes over.
        assert!(normal_matrix_even(0.1, TAU / 3.0, 50).is_none());
        assert!(even_spacing(&[0.0, 1.0, 2.0]).is_none());
        let t: Vec<f64> = (0..20).map(|i| 3.0 + 0.1 * i as f64).collect();
        assert!(even_spacing(&t).is_some());
        let mut u = t.clone();
        u[7] += 1e-3;
        assert!(even_spacing(&u).is_none());
    }

    #[test]
    fn fit_many_is_fit_of_each_signal_bit_for_bit() {
        let t: Vec<f64> = (0..203).map(|n| 7.013 + n as f64 * 0.00493).collect();
        let a: Vec<f64> = t.iter().map(|&x| signal(x)).collect();
        let b: Vec<f64> = t.iter().map(|&x| signal(1.7 * x) - 0.4).collect();
        let c: Vec<f64> = t.iter().map(|&x| (x * 9.0).cos()).collect();
        let w = TAU / 1.0021;
        let many = fit_many(&t, [&a, &b, &c], w);
        for (m, q) in many.iter().zip([&a, &b, &c]) {
            let one = fit(&t, q, w);
            assert_eq!(format!("{m:?}"), format!("{one:?}"));
            assert_eq!(m.a0.to_bits(), one.a0.to_bits());
            assert_eq!(m.residual_rms.to_bits(), one.residual_rms.to_bits());
        }
        let [s] = fit_many(&t, [&a], w);
        assert!((s.amplitude[0] - 0.9).abs() < 0.05, "{s:?}");
        // The residual from the sums is the direct one (signal minus the fitted series).
        for (m, q) in many.iter().zip([&a, &b, &c]) {
            let direct = (t
                .iter()
                .zip(q.iter())
                .map(|(&ti, &qi)| (qi - m.eval(ti)).powi(2))
                .sum::<f64>()
                / t.len() as f64)
                .sqrt();
            assert!(direct > 1e-3, "a signal the series cannot fit exactly");
            assert!(
                (m.residual_rms - direct).abs() < 1e-8 * (1.0 + direct),
                "{} vs {direct}",
                m.residual_rms
            );
        }
    }

    #[test]
    fn periodic_grid_recovers_a_known_series_exactly() {
        let p = 128;
        let t: Vec<f64> = (0..10 * p).map(|n| 30.0 + n as f64 / p as f64).collect();
        let q: Vec<f64> = t.iter().map(|&x| signal(x)).collect();
        let g = PeriodicGrid::new(p);
        assert_eq!(g.response_multiple(&q), 1);
        let f = g.fit(&q, 1);
        assert!((f.a0 - 0.1).abs() < 1e-12);
        for (i, (a, ph)) in [(0.9, 0.3), (0.2, -1.0), (0.05, 2.0)].iter().enumerate() {
            assert!((f.amplitude[i] - a).abs() < 1e-12, "amplitude {i}");
            assert!((f.phase[i] - ph).abs() < 1e-10, "phase {i}");
        }
        assert!(f.residual_rms < 1e-12);
        // The general least-squares fit agrees.
        let h = fit(&t, &q, TAU);
        assert!((h.amplitude[1] - 0.2).abs() < 1e-10 && (h.phase[2] - 2.0).abs() < 1e-8);
        assert!((h.eval(31.3) - signal(31.3)).abs() < 1e-10);
    }

    #[test]
    fn response_frequency_finds_an_incommensurate_line() {
        let t: Vec<f64> = (0..5120).map(|n| 30.0 + n as f64 / 512.0).collect();
        let w = 1.37 * TAU;
        let q: Vec<f64> = t.iter().map(|&x| 0.5 * (w * x + 0.2).sin()).collect();
        let est = response_frequency(&t, &q);
        assert!((est - w).abs() < 1e-3 * w, "{est} vs {w}");
        let f = fit(&t, &q, est);
        assert!((f.amplitude[0] - 0.5).abs() < 1e-3);
    }

    #[test]
    fn a_deviation_at_twice_the_stroke_frequency_is_found() {
        let p = 64;
        let q: Vec<f64> = (0..10 * p)
            .map(|n| {
                0.05 * (2.0 * TAU * n as f64 / p as f64).sin()
                    + 0.01 * (TAU * n as f64 / p as f64).cos()
            })
            .collect();
        assert_eq!(PeriodicGrid::new(p).response_multiple(&q), 2);
    }
}
