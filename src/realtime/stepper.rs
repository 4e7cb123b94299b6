//! Classical RK4 specialised to the wing, for the real-time engine: the same arithmetic as the
//! generic [`crate::solver::Rk4`] on [`WingModel`] (bit for bit: `tests/realtime.rs`), with the
//! work the engine would otherwise repeat taken out.
//!
//! - The engine needs F_Z, the input power and φ̇ at every step boundary (wingbeat means).
//!   They come from the same evaluation as the derivative there, which is kept and is the next
//!   step's first stage k₁. Per step: four evaluations instead of four plus one.
//! - The drive cos(2π t̂) is computed once per distinct stage time: k₂ and k₃ share t̂ + h/2,
//!   k₄ and the next k₁ share t̂ + h. Two cosines per step instead of five.
//!
//! The kept k₁ belongs to the model it was computed with: [`WingRk4::invalidate`] drops it when
//! the coefficients or the state change between steps.

use crate::model::dynamics::drive_phase;
use crate::model::{State, WingModel};

/// What the wingbeat tracker needs at a step boundary, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// F_Z (2.85), N.
    pub lift: f64,
    /// Input power (2.92), W.
    pub input_power: f64,
    /// φ̇ in internal units (only its sign is used).
    pub stroke_rate: f64,
}

#[derive(Debug, Clone, Copy)]
struct Boundary {
    k1: State,
    observation: Observation,
}

/// Fixed-step RK4 for the wing with the first stage carried over from the last step.
#[derive(Debug, Clone, Copy)]
pub struct WingRk4 {
    h: f64,
    evaluations: u64,
    kept: Option<Boundary>,
}

impl WingRk4 {
    pub fn new(h: f64) -> Self {
        Self {
            h,
            evaluations: 0,
            kept: None,
        }
    }

    /// Step size, non-dimensional time.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Right-hand-side evaluations so far (observations included).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Forgets the kept first stage (the model or the state changed).
    pub fn invalidate(&mut self) {
        self.kept = None;
    }

    fn boundary(&mut self, model: &WingModel, drive: f64, y: &State) -> Boundary {
        let mut k1 = [0.0; 6];
        let (lift, input_power) = model.rhs_lift_and_input_power(drive, y, &mut k1);
        self.evaluations += 1;
        Boundary {
            k1,
            observation: Observation {
                lift,
                input_power,
                stroke_rate: k1[0],
            },
        }
    }

    fn kept_or_new(&mut self, model: &WingModel, t: f64, y: &State) -> Boundary {
        match self.kept {
            Some(b) => b,
            None => {
                let b = self.boundary(model, drive_phase(t), y);
                self.kept = Some(b);
                b
            }
        }
    }

    /// The observation at (t, y), the current boundary.
    pub fn observe(&mut self, model: &WingModel, t: f64, y: &State) -> Observation {
        self.kept_or_new(model, t, y).observation
    }

    /// Advances `y` from `t` to `t + h` in place and returns the observation there.
    pub fn step(&mut self, model: &WingModel, t: f64, y: &mut State) -> Observation {
        let h = self.h;
        let k1 = self.kept_or_new(model, t, y).k1;
        let mut k2 = [0.0; 6];
        let mut k3 = [0.0; 6];
        let mut k4 = [0.0; 6];
        let mut yt = [0.0; 6];
        for i in 0..6 {
            yt[i] = y[i] + 0.5 * h * k1[i];
        }
        let mid = drive_phase(t + 0.5 * h);
        model.rhs_at_drive(mid, &yt, &mut k2);
        for i in 0..6 {
            yt[i] = y[i] + 0.5 * h * k2[i];
        }
        model.rhs_at_drive(mid, &yt, &mut k3);
        for i in 0..6 {
            yt[i] = y[i] + h * k3[i];
        }
        let end = drive_phase(t + h);
        model.rhs_at_drive(end, &yt, &mut k4);
        for i in 0..6 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.evaluations += 3;
        let b = self.boundary(model, end, y);
        self.kept = Some(b);
        b.observation
    }
}
