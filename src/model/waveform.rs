//! The built-in drive waveforms an actuator can be fed offline (`simulate`) or by the engine
//! itself: a cosine, and flappy's split-cycle cosine. Pure functions of time.

use super::actuator::DriveValue;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The shape of u₀ over one period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WaveShape {
    /// offset + amplitude · cos 2πft: the thesis's drive shape (2.10).
    #[default]
    Sine,
    /// flappy's split-cycle cosine (`fwmav_sim_env.py`, `generate_control_signal`): the first
    /// σ = ½ + split of the period is half a cosine period stretched over σT, the rest the
    /// other half over (1 − σ)T, so the downstroke and upstroke take different times.
    SplitCycle,
}

impl WaveShape {
    pub fn name(self) -> &'static str {
        match self {
            Self::Sine => "sine",
            Self::SplitCycle => "split_cycle",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        [Self::Sine, Self::SplitCycle]
            .into_iter()
            .find(|w| w.name() == s)
    }
}

/// A periodic drive: u₀(t) = offset + amplitude · shape(f t), u₁ = bias (constant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Waveform {
    pub shape: WaveShape,
    /// V or N·m.
    pub amplitude: f64,
    pub offset: f64,
    /// The second channel (the piezo's bias rail), V.
    pub bias: f64,
    /// Split-cycle parameter, in (−½, ½): σ = ½ + split (flappy's `sc`; 0 = a plain cosine).
    pub split: f64,
    /// Hz.
    pub frequency: f64,
}

impl Waveform {
    /// A cosine of `amplitude` at `frequency`, no offset, no bias.
    pub fn sine(amplitude: f64, frequency: f64) -> Self {
        Self {
            shape: WaveShape::Sine,
            amplitude,
            offset: 0.0,
            bias: 0.0,
            split: 0.0,
            frequency,
        }
    }

    /// The drive and its rate at time `t`, s.
    pub fn at(&self, t: f64) -> DriveValue {
        let (s, ds) = self.unit(t);
        DriveValue {
            u0: self.offset + self.amplitude * s,
            u1: self.bias,
            du0: self.amplitude * ds,
            du1: 0.0,
        }
    }

    /// shape(f t) and its time derivative (1/s).
    fn unit(&self, t: f64) -> (f64, f64) {
        let f = self.frequency;
        match self.shape {
            WaveShape::Sine => {
                let (s, c) = (TAU * f * t).sin_cos();
                (c, -TAU * f * s)
            }
            WaveShape::SplitCycle => {
                let sigma = 0.5 + self.split;
                let phase = (f * t).rem_euclid(1.0);
                if phase < sigma {
                    let w = PI * f / sigma;
                    let (s, c) = (PI * phase / sigma).sin_cos();
                    (c, -w * s)
                } else {
                    let w = PI * f / (1.0 - sigma);
                    let (s, c) = (PI * (phase - 1.0) / (1.0 - sigma)).sin_cos();
                    (c, -w * s)
                }
            }
        }
    }

    /// Checks the numbers: finite, frequency > 0, |split| < ½.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("drive_amplitude", self.amplitude),
            ("drive_offset", self.offset),
            ("drive_bias", self.bias),
            ("split_cycle", self.split),
            ("drive frequency", self.frequency),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} = {v} is not a finite number"));
            }
        }
        if self.frequency <= 0.0 {
            return Err(format!(
                "drive frequency = {} Hz must be > 0",
                self.frequency
            ));
        }
        if self.split.abs() >= 0.5 {
            return Err(format!(
                "split_cycle = {} must be inside (-0.5, 0.5)",
                self.split
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sine_is_the_thesis_cosine() {
        let w = Waveform::sine(2.0, 34.0);
        for k in 0..50 {
            let t = k as f64 * 1.3e-3;
            let v = w.at(t);
            assert_eq!(v.u0, 2.0 * (TAU * 34.0 * t).cos());
        }
    }

    #[test]
    fn split_cycle_is_flappys_and_continuous() {
        // flappy: u = V cos(2πft/(2σ)) on [0, σ/f), V cos((2πft − 2π)/(2(1 − σ))) on [σ/f, 1/f).
        let w = Waveform {
            shape: WaveShape::SplitCycle,
            amplitude: 12.0,
            offset: 0.5,
            bias: 0.0,
            split: 0.1,
            frequency: 34.0,
        };
        let (f, sigma) = (34.0, 0.6);
        for k in 0..400 {
            let t = k as f64 / 400.0 / f;
            let flappy = if t < sigma / f {
                12.0 * (TAU * f * t / (2.0 * sigma)).cos() + 0.5
            } else {
                12.0 * ((TAU * f * t - TAU) / (2.0 * (1.0 - sigma))).cos() + 0.5
            };
            assert!((w.at(t).u0 - flappy).abs() < 1e-12);
        }
        // Continuous in value and rate at the split and at the period's end.
        for t in [sigma / f, 1.0 / f] {
            let (a, b) = (w.at(t - 1e-9), w.at(t + 1e-9));
            assert!((a.u0 - b.u0).abs() < 1e-5);
            assert!((a.du0 - b.du0).abs() < 1e-2);
        }
        // The rate is the derivative of the value.
        let t = 0.3 / f;
        let d = (w.at(t + 1e-8).u0 - w.at(t - 1e-8).u0) / 2e-8;
        assert!((d - w.at(t).du0).abs() < 1e-4 * d.abs());
    }

    #[test]
    fn bad_numbers_are_refused() {
        let mut w = Waveform::sine(1.0, 10.0);
        assert!(w.validate().is_ok());
        w.split = 0.5;
        assert!(w.validate().is_err());
        w.split = 0.0;
        w.frequency = 0.0;
        assert!(w.validate().is_err());
        w.frequency = 10.0;
        w.amplitude = f64::NAN;
        assert!(w.validate().is_err());
    }
}
