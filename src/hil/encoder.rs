//! The stroke encoder a board reads: the stroke angle quantised to the encoder's counts per
//! revolution, with seeded Gaussian noise and a delay of whole control ticks if configured;
//! exact by default. Pure: the same seed and angles give the same readings.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How the stroke encoder reads φ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EncoderConfig {
    /// Counts per revolution (0: exact, no quantisation).
    pub counts_per_rev: u32,
    /// Standard deviation of the noise added before quantising, rad (0: none).
    pub noise: f64,
    /// The reading is this many control ticks old.
    pub delay_ticks: u32,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            counts_per_rev: 0,
            noise: 0.0,
            delay_ticks: 0,
            seed: 0,
        }
    }
}

impl EncoderConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return Err(format!(
                "encoder noise = {} rad must be finite and >= 0",
                self.noise
            ));
        }
        if self.delay_ticks > 10_000 {
            return Err(format!(
                "encoder delay = {} ticks is over 10000",
                self.delay_ticks
            ));
        }
        Ok(())
    }
}

/// The encoder's state: its noise generator and the readings it still has to deliver.
#[derive(Debug, Clone)]
pub struct Encoder {
    config: EncoderConfig,
    rng: ChaCha8Rng,
    /// The last `delay_ticks + 1` readings, a ring (allocated once).
    ring: Vec<f64>,
    next: usize,
    filled: usize,
}

impl Encoder {
    pub fn new(config: EncoderConfig) -> Self {
        Self {
            config,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            ring: vec![0.0; config.delay_ticks as usize + 1],
            next: 0,
            filled: 0,
        }
    }

    pub fn config(&self) -> &EncoderConfig {
        &self.config
    }

    /// Back to the state of a fresh encoder (the wing restarted): same seed, empty delay line.
    pub fn reset(&mut self) {
        *self = Self::new(self.config);
    }

    /// The reading after a tick whose stroke angle at its end is `phi` (rad): `delay_ticks`
    /// readings late (the rest angle, 0, until then), noisy, quantised.
    pub fn read(&mut self, phi: f64) -> f64 {
        let c = self.config;
        let mut v = phi;
        if c.noise > 0.0 {
            v += c.noise * self.gaussian();
        }
        if c.counts_per_rev > 0 {
            let per = std::f64::consts::TAU / f64::from(c.counts_per_rev);
            v = (v / per).round() * per;
        }
        let n = self.ring.len();
        self.ring[self.next] = v;
        self.next = (self.next + 1) % n;
        self.filled = (self.filled + 1).min(n);
        if self.filled < n {
            0.0
        } else {
            self.ring[self.next]
        }
    }

    /// A standard normal deviate (Box-Muller on two uniforms in (0, 1]).
    fn gaussian(&mut self) -> f64 {
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_by_default() {
        let mut e = Encoder::new(EncoderConfig::default());
        for k in 0..100 {
            let phi = 0.01 * k as f64 - 0.3;
            assert_eq!(e.read(phi), phi);
        }
    }

    #[test]
    fn quantised_to_the_counts() {
        let mut e = Encoder::new(EncoderConfig {
            counts_per_rev: 4096,
            ..Default::default()
        });
        let per = std::f64::consts::TAU / 4096.0;
        for k in 0..1000 {
            let phi = 1e-3 * k as f64 - 0.5;
            let r = e.read(phi);
            assert!((r - phi).abs() <= 0.5 * per + 1e-15);
            assert!(((r / per) - (r / per).round()).abs() < 1e-9);
        }
    }

    #[test]
    fn delayed_by_whole_ticks() {
        let mut e = Encoder::new(EncoderConfig {
            delay_ticks: 3,
            ..Default::default()
        });
        let out: Vec<f64> = (1..=8).map(|k| e.read(k as f64)).collect();
        assert_eq!(out, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    }

    #[test]
    fn seeded_noise_repeats_and_has_its_spread() {
        let c = EncoderConfig {
            noise: 1e-3,
            seed: 7,
            ..Default::default()
        };
        let (mut a, mut b) = (Encoder::new(c), Encoder::new(c));
        let xs: Vec<f64> = (0..20000).map(|_| a.read(0.0)).collect();
        let ys: Vec<f64> = (0..20000).map(|_| b.read(0.0)).collect();
        assert_eq!(xs, ys);
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
        assert!(mean.abs() < 3e-5, "{mean}");
        assert!((sd - 1e-3).abs() < 3e-5, "{sd}");
        a.reset();
        assert_eq!(a.read(0.0), xs[0]);
    }
}
