//! The three-harmonic Fourier fit of eqs. 3.30-3.32, q = q₀ + Σᵢ qᵢ sin(ω i t̂ + α_qi), and the
//! estimate of the response frequency ω it is fitted at.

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
}

/// Least-squares fit of q₀ + Σ (sᵢ sin iωt + cᵢ cos iωt), then qᵢ = √(sᵢ² + cᵢ²),
/// α_qi = atan2(cᵢ, sᵢ) (because qᵢ sin(x + α) = qᵢ cos α sin x + qᵢ sin α cos x).
pub fn fit(t: &[f64], q: &[f64], frequency: f64) -> FourierSeries {
    const M: usize = 2 * HARMONICS + 1;
    let mut ata = SMatrix::<f64, M, M>::zeros();
    let mut atb = SVector::<f64, M>::zeros();
    let basis = |ti: f64| {
        let mut b = SVector::<f64, M>::zeros();
        b[0] = 1.0;
        for i in 0..HARMONICS {
            let (s, c) = (frequency * (i + 1) as f64 * ti).sin_cos();
            b[1 + 2 * i] = s;
            b[2 + 2 * i] = c;
        }
        b
    };
    for (&ti, &qi) in t.iter().zip(q) {
        let b = basis(ti);
        ata += b * b.transpose();
        atb += b * qi;
    }
    let x = ata
        .cholesky()
        .map(|ch| ch.solve(&atb))
        .unwrap_or_else(SVector::<f64, M>::zeros);
    let mut out = FourierSeries {
        frequency,
        a0: x[0],
        amplitude: [0.0; HARMONICS],
        phase: [0.0; HARMONICS],
        residual_rms: 0.0,
    };
    for i in 0..HARMONICS {
        let (s, c) = (x[1 + 2 * i], x[2 + 2 * i]);
        out.amplitude[i] = s.hypot(c);
        out.phase[i] = c.atan2(s);
    }
    let mut ss = 0.0;
    for (&ti, &qi) in t.iter().zip(q) {
        ss += (qi - out.eval(ti)).powi(2);
    }
    out.residual_rms = if t.is_empty() {
        0.0
    } else {
        (ss / t.len() as f64).sqrt()
    };
    out
}

/// Amplitude of the component of `q` at angular frequency `w`: the least-squares fit of
/// a sin wt + b cos wt to q − mean(q) (unbiased for a pure sinusoid, unlike the periodogram).
pub fn spectral_amplitude(t: &[f64], q: &[f64], w: f64) -> f64 {
    if q.len() < 3 {
        return 0.0;
    }
    let mean = q.iter().sum::<f64>() / q.len() as f64;
    let (mut ss, mut sc, mut cc, mut qs, mut qc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&ti, &qi) in t.iter().zip(q) {
        let (sn, cs) = (w * ti).sin_cos();
        let d = qi - mean;
        ss += sn * sn;
        sc += sn * cs;
        cc += cs * cs;
        qs += d * sn;
        qc += d * cs;
    }
    let det = ss * cc - sc * sc;
    if det.abs() < 1e-300 {
        return 0.0;
    }
    let a = (cc * qs - sc * qc) / det;
    let b = (ss * qc - sc * qs) / det;
    a.hypot(b)
}

/// Response frequency of a motion known to repeat every drive period: the multiple k 2π
/// (k = 1..4) carrying the largest harmonic amplitude.
pub fn periodic_response_frequency(t: &[f64], q: &[f64]) -> f64 {
    (1..=4)
        .map(|k| k as f64 * TAU)
        .map(|w| (w, spectral_amplitude(t, q, w)))
        .fold((TAU, -1.0), |best, x| if x.1 > best.1 { x } else { best })
        .0
}

/// The response frequency: the peak of the amplitude spectrum between 0.25 and 4.25 times the
/// drive frequency (2π), on a grid of 1/8 of the window's resolution, refined by golden
/// section, for a motion that is not periodic. The search uses at most 64 samples per drive
/// period (the band ends far below their Nyquist frequency).
pub fn response_frequency(t: &[f64], q: &[f64]) -> f64 {
    if t.len() < 8 {
        return TAU;
    }
    let span = t[t.len() - 1] - t[0];
    let per_beat = (t.len() - 1) as f64 / span.max(1e-9);
    let stride = ((per_beat / 64.0).floor() as usize).max(1);
    let ts: Vec<f64> = t.iter().step_by(stride).copied().collect();
    let qs: Vec<f64> = q.iter().step_by(stride).copied().collect();
    let (t, q) = (&ts[..], &qs[..]);
    let dw = TAU / span.max(1.0) / 8.0;
    let (lo, hi) = (0.25 * TAU, 4.25 * TAU);
    let mut best = (lo, 0.0);
    let mut w = lo;
    while w <= hi {
        let a = spectral_amplitude(t, q, w);
        if a > best.1 {
            best = (w, a);
        }
        w += dw;
    }
    // Golden-section refinement on [best - dw, best + dw].
    let (mut a, mut b) = (best.0 - dw, best.0 + dw);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let (mut f1, mut f2) = (spectral_amplitude(t, q, x1), spectral_amplitude(t, q, x2));
    for _ in 0..30 {
        if f1 > f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = spectral_amplitude(t, q, x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = spectral_amplitude(t, q, x2);
        }
    }
    0.5 * (a + b)
}
