//! The drive sources of issue 12 §1 against physics: a torque source fed the internal sinusoid
//! is the internal run (adaptive and real-time); the DC motor and the piezo alone against their
//! closed forms; the power balance of a driven wing closes; a frequency sweep of the
//! hummingbird finds its stroke resonance where its springs and inertias put it.

use flapwing::analysis::{self, RunOptions};
use flapwing::config::ParamsFile;
use flapwing::model::actuated::{ACTUATED_STATE_LEN, ActuatedState, at_frequency, wing_state};
use flapwing::model::aero::LiftSide;
use flapwing::model::kinematics::Trig;
use flapwing::model::{
    ActuatedWing, Actuation, ActuatorKind, ActuatorParams, DriveValue, STATE_LEN, Waveform,
    WingModel, WingParameters,
};
use flapwing::realtime::{DriveConfig, Engine, EngineConfig, StepEvent, WingbeatSummary};
use flapwing::solver::{Dopri5, Dopri5Options, OdeSystem};

mod common;
use common::{b3, model};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// A shipped parameter file: the wing and the actuator.
fn shipped(name: &str) -> (WingParameters, ActuatorParams, ParamsFile) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("params")
        .join(name);
    let file = ParamsFile::load(&path).expect("params file");
    let mut p = WingParameters::default();
    let mut run = RunOptions::default();
    file.apply(&mut p, &mut run, name).expect("valid");
    let a = file.actuator(name).expect("actuator");
    (p, a, file)
}

fn torque_source() -> ActuatorParams {
    let mut a = ActuatorParams::for_kind(ActuatorKind::Torque);
    a.max_drive = 1.0;
    a
}

#[test]
fn a_torque_source_fed_the_internal_sinusoid_is_the_internal_run() {
    let m = model(b3());
    let run = RunOptions::default();
    let actuation = Actuation::new(torque_source(), &m).unwrap();
    let waveform = Waveform::sine(m.params().torque_amplitude_si(), m.frequency());
    let wing = ActuatedWing {
        model: &m,
        actuation: &actuation,
        waveform: &waveform,
    };
    // Both runs step through the same loop on the same regularised switch, but the adaptive
    // solver chooses its steps from its error estimate, so the last bit of the torque
    // (M_max cos 2πft in N m, scaled, against 2π M̂ cos 2πt̂) can move a step: the two agree
    // well inside the solver's own error (measured: 5.2e-8 at 1e-6, 7.5e-13 at 1e-10).
    for (rtol, tol) in [(1e-6, 2e-7), (1e-10, 5e-12)] {
        let run = RunOptions {
            rtol,
            atol: rtol * 1e-3,
            ..run
        };
        let (internal, _) = analysis::simulate(&m, &run);
        let traj = analysis::actuated::run(&wing, &run);
        let (driven, _) = analysis::actuated::analyse(&wing, &traj, &run);
        let d = [
            rel(driven.lift_to_weight, internal.lift_to_weight),
            rel(driven.power_loading_s_per_m, internal.power_loading_s_per_m),
            rel(driven.stroke_amplitude_deg, internal.stroke_amplitude_deg),
            rel(driven.mean_input_power_w, internal.mean_input_power_w),
        ];
        eprintln!("adaptive at rtol {rtol:e}: L, PL, stroke, P differ by {d:?}");
        assert!(d.iter().all(|x| *x < tol), "{d:?}");
        assert_eq!(driven.pattern, internal.pattern);
    }

    // The real-time engine: 40 wingbeats of each, wingbeat by wingbeat.
    let beats = |e: &mut Engine| -> Vec<WingbeatSummary> {
        let mut out = Vec::new();
        while out.len() < 40 {
            if let StepEvent::Wingbeat(s) = e.step() {
                out.push(s);
            }
        }
        out
    };
    let mut plain = Engine::new(model(b3()), EngineConfig::default());
    let drive = DriveConfig {
        actuator: torque_source(),
        control_rate: None,
    };
    let mut driven = Engine::with_drive(model(b3()), EngineConfig::default(), drive).unwrap();
    driven.set_waveform(waveform);
    let (a, b) = (beats(&mut plain), beats(&mut driven));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| {
            rel(y.lift_to_weight, x.lift_to_weight).max(rel(y.power_loading, x.power_loading))
        })
        .fold(0.0, f64::max);
    eprintln!("engine: worst L/PL difference over 40 wingbeats {worst:.1e}");
    assert!(worst < 1e-10, "{worst}");
    assert_eq!(plain.step_index(), driven.step_index());
    let (sa, sb) = (plain.sample(), driven.sample());
    for k in 0..STATE_LEN {
        assert!((plain.state()[k] - driven.state()[k]).abs() < 1e-10, "{k}");
    }
    assert!(rel(sb.outputs.input_torque, sa.outputs.input_torque) < 1e-9);
}

/// The actuator alone on an inertia `j_load` (kg m²): [φ, φ̇, i] under a waveform.
struct Alone<'a> {
    a: &'a ActuatorParams,
    j_load: f64,
    u: &'a dyn Fn(f64) -> DriveValue,
    locked: bool,
}

impl OdeSystem<3> for Alone<'_> {
    fn rhs(&self, t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
        let load = self.a.load(&(self.u)(t), y[0], y[1], y[2]);
        let j = self.a.reflected_inertia() + self.j_load;
        dy[0] = y[1];
        dy[1] = if self.locked { 0.0 } else { load.torque / j };
        dy[2] = load.state_rate;
    }
}

/// Integrates `sys` from rest to `t_end`, sampling `samples` points evenly over
/// [`t_from`, `t_end`].
fn integrate(sys: &Alone, t_from: f64, t_end: f64, samples: usize) -> Vec<(f64, [f64; 3])> {
    let opts = Dopri5Options {
        rtol: 1e-11,
        atol: 1e-13,
        max_steps: 10_000_000,
        h_max: (t_end - t_from).max(t_end * 1e-3) / samples as f64,
        ..Default::default()
    };
    let mut s = Dopri5::new(sys, 0.0, [0.0; 3], opts);
    let mut out = Vec::new();
    let mut y = [0.0; 3];
    for k in 1..=samples {
        let t = t_from + (t_end - t_from) * k as f64 / samples as f64;
        while s.t() < t {
            s.step(sys, t_end).unwrap();
        }
        s.interpolate(t, &mut y);
        out.push((t, y));
    }
    out
}

#[test]
fn the_dc_motor_alone_meets_its_closed_form() {
    let mut a = ActuatorParams::for_kind(ActuatorKind::DcMotor);
    let v = 9.0;
    let u = |_t: f64| DriveValue::held(v, 0.0);
    let d = a.dc;
    // Stall: the current is V/R at once without inductance.
    let stall = a.load(&u(0.0), 0.0, 0.0, 0.0);
    assert_eq!(stall.current, v / d.resistance);
    let stall_torque = d.efficiency * d.gear_ratio * d.torque_constant * v / d.resistance;
    assert!(rel(stall.torque, stall_torque) < 1e-15);

    // No-load speed: k_t i = b_m N φ̇ + τ_f with i = (V − k_t N φ̇)/R.
    let no_load = (d.torque_constant * v / d.resistance - d.friction)
        / (d.gear_ratio * (d.torque_constant.powi(2) / d.resistance + d.damping));
    let sys = Alone {
        a: &a,
        j_load: 0.0,
        u: &u,
        locked: false,
    };
    let run = integrate(&sys, 0.0, 0.5, 50);
    let speed = run.last().unwrap().1[1];
    eprintln!("no-load speed {speed} rad/s (closed form {no_load})");
    assert!(rel(speed, no_load) < 1e-8, "{speed} vs {no_load}");
    // Its mechanical time constant: J_r R / (η N² k_t²) with friction and damping aside.
    let tau_m = a.reflected_inertia() * d.resistance
        / (d.efficiency
            * d.gear_ratio.powi(2)
            * (d.torque_constant.powi(2) + d.damping * d.resistance));
    let at_tau = integrate(&sys, 0.0, tau_m, 1)[0].1[1];
    assert!(
        rel(at_tau, no_load * (1.0 - (-1.0f64).exp())) < 1e-6,
        "{at_tau}"
    );

    // With an inductance, the locked rotor's current rises as V/R (1 − e^{−tR/L}).
    a.dc.inductance = 2e-3;
    let sys = Alone {
        a: &a,
        j_load: 0.0,
        u: &u,
        locked: true,
    };
    let tau_e = a.dc.inductance / d.resistance;
    for (t, y) in integrate(&sys, 0.0, 5.0 * tau_e, 25) {
        let exact = v / d.resistance * (1.0 - (-t / tau_e).exp());
        assert!(
            (y[2] - exact).abs() < 1e-9 * v / d.resistance,
            "t {t}: {} vs {exact}",
            y[2]
        );
    }
}

#[test]
fn the_piezo_alone_meets_its_static_deflection_and_resonance() {
    let mut a = ActuatorParams::for_kind(ActuatorKind::Piezo);
    a.piezo.damping = 0.02;
    let p = a.piezo;
    let v = 100.0;
    // Static: the tip at α V / k_a, the stroke at T times that; the bias rail subtracts half.
    let x_static = p.coupling * v / p.stiffness;
    let phi = p.transmission * x_static;
    let at_rest = a.load(&DriveValue::held(v, 0.0), phi, 0.0, 0.0);
    assert!(at_rest.torque.abs() < 1e-12 * p.coupling * v / p.transmission);
    let biased = a.load(&DriveValue::held(v, 2.0 * v), 0.0, 0.0, 0.0);
    assert!(biased.torque.abs() < 1e-18);
    let u = |_t: f64| DriveValue::held(v, 0.0);
    let sys = Alone {
        a: &a,
        j_load: 0.0,
        u: &u,
        locked: false,
    };
    let settled = integrate(&sys, 0.0, 0.05, 1)[0].1[0] / p.transmission;
    assert!(rel(settled, x_static) < 1e-6, "{settled} vs {x_static}");

    // Forced: |X| = α V / |k − m ω² + i b ω| after the transient, at and around ω_n = √(k/m).
    let wn = (p.stiffness / p.mass).sqrt();
    for ratio in [0.5, 0.9, 1.0, 1.1, 2.0] {
        let w = ratio * wn;
        let u = move |t: f64| {
            let (s, c) = (w * t).sin_cos();
            DriveValue {
                u0: v * c,
                u1: 0.0,
                du0: -v * w * s,
                du1: 0.0,
            }
        };
        let sys = Alone {
            a: &a,
            j_load: 0.0,
            u: &u,
            locked: false,
        };
        let settle = 40.0 * 2.0 * p.mass / p.damping;
        let period = std::f64::consts::TAU / w;
        let tail = integrate(&sys, settle, settle + period, 4000);
        let amp = tail.iter().fold(0.0f64, |m, (_, y)| m.max(y[0].abs())) / p.transmission;
        let exact = p.coupling * v
            / ((p.stiffness - p.mass * w * w).powi(2) + (p.damping * w).powi(2)).sqrt();
        eprintln!("piezo at {ratio} ω_n: {amp:.6e} m (closed form {exact:.6e})");
        assert!(rel(amp, exact) < 2e-4, "{ratio}: {amp} vs {exact}");
    }
    // The current: C dV/dt + α ẋ.
    let uu = DriveValue {
        u0: 10.0,
        u1: 0.0,
        du0: 3e4,
        du1: 0.0,
    };
    let l = a.load(&uu, 0.0, 50.0, 0.0);
    assert!(
        rel(
            l.current,
            p.capacitance * 3e4 + p.coupling * 50.0 / p.transmission
        ) < 1e-15
    );
}

/// The driven wing with the actuator's energy flows integrated alongside:
/// y[7] ∫electrical, y[8] ∫losses, y[9] ∫to_wing, y[10] ∫wing side (τ ω·e_Z + aero + springs
/// + gravity), all in J.
struct Ledger<'a>(ActuatedWing<'a>);

impl OdeSystem<11> for Ledger<'_> {
    fn rhs(&self, t: f64, y: &[f64; 11], dy: &mut [f64; 11]) {
        let mut s: ActuatedState = [0.0; ACTUATED_STATE_LEN];
        s.copy_from_slice(&y[..ACTUATED_STATE_LEN]);
        let mut ds = [0.0; ACTUATED_STATE_LEN];
        self.0.rhs(t, &s, &mut ds);
        dy[..ACTUATED_STATE_LEN].copy_from_slice(&ds);
        let (o, a) = self.0.outputs(t, &s);
        let f = self.0.model.frequency();
        let p = &a.power;
        // The integrals are over t̂: watts / f.
        dy[7] = p.electrical / f;
        dy[8] = (p.resistive + p.damping + p.friction + p.gear) / f;
        dy[9] = p.to_wing / f;
        dy[10] = (o.input_power_mech + o.aero_power + o.spring_power + o.gravity_power) / f;
    }
}

fn energy_balance(name: &str, inductance: f64) {
    let (p, mut a, file) = shipped(name);
    a.dc.inductance = inductance;
    let m = WingModel::new(p).unwrap();
    let actuation = Actuation::new(a, &m).unwrap();
    let wk = &file.actuator.waveform;
    let waveform = Waveform {
        shape: wk.shape.unwrap_or_default(),
        amplitude: wk.amplitude.unwrap(),
        offset: wk.offset.unwrap_or(0.0),
        bias: wk.bias.unwrap_or(0.0),
        split: 0.0,
        frequency: m.frequency(),
    };
    let wing = ActuatedWing {
        model: &m,
        actuation: &actuation,
        waveform: &waveform,
    };
    let ledger = Ledger(wing);
    let opts = Dopri5Options {
        rtol: 1e-10,
        atol: 1e-14,
        max_steps: 5_000_000,
        h_max: 0.02,
        ..Default::default()
    };
    let y0 = [0.0; 11];
    let t_end = 6.0;
    let mut s = Dopri5::new(&ledger, 0.0, y0, opts);
    while s.t() < t_end {
        s.step(&ledger, t_end).unwrap();
    }
    let y = *s.y();
    let mut st: ActuatedState = [0.0; ACTUATED_STATE_LEN];
    st.copy_from_slice(&y[..ACTUATED_STATE_LEN]);
    let (o_end, a_end) = wing.outputs(t_end, &st);
    let (o_0, a_0) = wing.outputs(0.0, &[0.0; ACTUATED_STATE_LEN]);
    // The actuator: electrical = losses + to the wing + Δ stored (the link and rotor's kinetic
    // energy, the inductor's, the bimorph's and its plates').
    let actuator = y[7] - y[8] - y[9] - (a_end.stored_energy - a_0.stored_energy);
    let scale = y[7].abs().max(y[9].abs());
    eprintln!(
        "{name}: electrical {:.6e} J, losses {:.6e} J, to the wing {:.6e} J, stored {:.3e} J, residual {:.1e}",
        y[7],
        y[8],
        y[9],
        a_end.stored_energy,
        actuator.abs() / scale
    );
    assert!(
        actuator.abs() < 1e-5 * scale,
        "{name}: {}",
        actuator / scale
    );
    // The wing: the work of the torque along e_Z, the air, springs and gravity = Δ kinetic.
    let wing_side = y[10] - (o_end.kinetic_energy - o_0.kinetic_energy);
    assert!(
        wing_side.abs() < 1e-5 * scale,
        "{name}: {}",
        wing_side / scale
    );
    // The two meet at the joint up to the model's e_Z torque convention (docs/model.md §8):
    // τ φ̇ against τ ω·e_Z, which differ by τ ψ̇ sin θ, small with the deviation locked.
    let _ = wing_state(&st);
}

#[test]
fn the_power_balance_of_a_driven_wing_closes() {
    energy_balance("hummingbird-dc.yaml", 0.0);
    energy_balance("hummingbird-dc.yaml", 5e-4);
    energy_balance("robobee-piezo.yaml", 0.0);
}

/// The stroke's first harmonic at the drive frequency (rad), projected over the last eight of
/// `beats` wingbeats from rest, of `p` driven by a sine of `volts` at `f` Hz. (The projection
/// leaves out the rotation mode's free oscillation, which the air would damp.)
fn stroke_amplitude(p: &WingParameters, a: &ActuatorParams, volts: f64, f: f64, beats: u32) -> f64 {
    let m = WingModel::new(at_frequency(p, f)).unwrap();
    let actuation = Actuation::new(*a, &m).unwrap();
    let waveform = Waveform::sine(volts, f);
    let wing = ActuatedWing {
        model: &m,
        actuation: &actuation,
        waveform: &waveform,
    };
    let run = RunOptions {
        beats,
        eval_beats: 8,
        rtol: 1e-9,
        atol: 1e-12,
        samples_per_beat: 256,
        ..Default::default()
    };
    let traj = analysis::actuated::run(&wing, &run);
    let w = &traj.wing.samples[..traj.wing.samples.len() - 1];
    let (mut c, mut s) = (0.0, 0.0);
    for (t, y) in w {
        let (sn, cs) = (std::f64::consts::TAU * t).sin_cos();
        c += y[0] * cs;
        s += y[0] * sn;
    }
    2.0 * (c * c + s * s).sqrt() / w.len() as f64
}

/// Golden-section search for the maximum of `g` on [a, b].
fn peak(mut a: f64, mut b: f64, tol: f64, g: impl Fn(f64) -> f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut gc, mut gd) = (g(c), g(d));
    while b - a > tol {
        if gc > gd {
            b = d;
            (d, gd) = (c, gc);
            c = b - r * (b - a);
            gc = g(c);
        } else {
            a = c;
            (c, gc) = (d, gd);
            d = a + r * (b - a);
            gd = g(d);
        }
    }
    0.5 * (a + b)
}

#[test]
fn a_frequency_sweep_of_the_hummingbird_finds_its_stroke_resonance() {
    let (mut p, mut a, _) = shipped("hummingbird-dc.yaml");
    // Linear: no air, no gravity, no Coulomb friction; a small drive.
    p.options.aerodynamics = false;
    p.options.gravity = false;
    a.dc.friction = 0.0;
    let m = WingModel::new(p).unwrap();
    let i = m.inertia();
    let [k_phi, _, k_psi] = {
        let s = p.stiffness_si();
        [s[0], s[1], s[2]]
    };
    let d = a.dc;
    let j_r = a.reflected_inertia();
    // The motor's back-EMF and viscous damping on the stroke, N m s/rad, and its torque per volt.
    let c = d.efficiency
        * d.gear_ratio.powi(2)
        * (d.torque_constant.powi(2) / d.resistance + d.damping);
    let per_volt = d.efficiency * d.gear_ratio * d.torque_constant / d.resistance;
    // Small motions about rest in (φ, ψ): M = [[I_zz + J_r, I_yz], [I_yz, I_yy]], K = diag(k_φ, k_ψ).
    let closed = |f: f64| {
        let w = std::f64::consts::TAU * f;
        let (a11, a12, a22) = (
            k_phi - w * w * (i.izz + j_r),
            -w * w * i.iyz,
            k_psi - w * w * i.iyy,
        );
        // [a11 + i c w, a12; a12, a22] x = [per_volt, 0]: x_φ = per_volt a22 / det.
        let (det_re, det_im) = (a11 * a22 - a12 * a12, c * w * a22);
        per_volt * a22.abs() / (det_re * det_re + det_im * det_im).sqrt()
    };
    let f_closed = peak(20.0, 60.0, 1e-4, closed);
    let volts = 0.2;
    let f_swept = peak(30.0, 50.0, 0.02, |f| stroke_amplitude(&p, &a, volts, f, 24));
    let undamped = (k_phi / (i.izz + j_r)).sqrt() / std::f64::consts::TAU;
    eprintln!(
        "hummingbird, no air: swept peak {f_swept:.3} Hz, closed form {f_closed:.3} Hz (stroke alone, undamped: {undamped:.3} Hz)"
    );
    assert!((f_swept - f_closed).abs() < 0.05, "{f_swept} vs {f_closed}");
    let amp = stroke_amplitude(&p, &a, volts, f_closed, 24);
    assert!(
        rel(amp, volts * closed(f_closed)) < 5e-3,
        "{amp} vs {}",
        volts * closed(f_closed)
    );

    // With the air at the file's 12 V the peak moves down and broadens: found, reported.
    let (p, a, _) = shipped("hummingbird-dc.yaml");
    let f_air = peak(20.0, 50.0, 0.1, |f| stroke_amplitude(&p, &a, 12.0, f, 16));
    eprintln!("hummingbird at 12 V with the air: the stroke amplitude peaks at {f_air:.2} Hz");
    assert!(f_air > 25.0 && f_air < f_closed, "{f_air}");
}

#[test]
fn the_engine_integrates_the_actuator_with_the_wing() {
    // The DC motor with an inductance, on the real-time engine at a 1 kHz control rate, fed
    // the file's waveform, against the adaptive driven run: the wingbeat's L and PL.
    let (p, mut a, _) = shipped("hummingbird-dc.yaml");
    a.dc.inductance = 1e-3;
    let m = WingModel::new(p).unwrap();
    let waveform = Waveform::sine(12.0, m.frequency());
    let actuation = Actuation::new(a, &m).unwrap();
    let wing = ActuatedWing {
        model: &m,
        actuation: &actuation,
        waveform: &waveform,
    };
    let run = RunOptions {
        beats: 30,
        eval_beats: 1,
        rtol: 1e-9,
        atol: 1e-12,
        samples_per_beat: 2048,
        ..Default::default()
    };
    let traj = analysis::actuated::run(&wing, &run);
    let (reference, act) = analysis::actuated::analyse(&wing, &traj, &run);
    let drive = DriveConfig {
        actuator: a,
        control_rate: Some(1000.0),
    };
    let mut e = Engine::with_drive(m, EngineConfig::default(), drive).unwrap();
    assert_eq!(
        e.steps_per_tick(),
        5,
        "34 Hz x 120 steps needs 4.08 per 1 ms tick: 5"
    );
    let tick = e.step_seconds() * f64::from(e.steps_per_tick());
    assert!((tick - 1e-3).abs() < 1e-15, "{tick}");
    e.set_waveform(waveform);
    let mut last = None;
    let mut n = 0;
    while n < 30 {
        if let StepEvent::Wingbeat(s) = e.step() {
            last = Some(s);
            n += 1;
        }
    }
    let last = last.unwrap();
    eprintln!(
        "engine: L {} vs {}, PL {} vs {}; current {:.4} A (adaptive peak {:.4})",
        last.lift_to_weight,
        reference.lift_to_weight,
        last.power_loading,
        reference.power_loading_s_per_m,
        e.actuator_state(),
        act.peak_current_a
    );
    assert!(rel(last.lift_to_weight, reference.lift_to_weight) < 1e-4);
    assert!(rel(last.power_loading, reference.power_loading_s_per_m) < 1e-4);
    assert!(e.actuator_state().abs() <= act.peak_current_a * 1.001);
    let o = e.last_observation();
    assert!(o.current == e.actuator_state());
    let s = e.actuator_sample().unwrap();
    assert!(rel(s.current, e.actuator_state()) < 1e-12);
}

#[test]
fn a_held_drive_holds_and_a_new_value_applies_at_the_next_step() {
    let (p, a, _) = shipped("hummingbird-dc.yaml");
    let drive = DriveConfig {
        actuator: a,
        control_rate: Some(1000.0),
    };
    let mut e =
        Engine::with_drive(WingModel::new(p).unwrap(), EngineConfig::default(), drive).unwrap();
    // At rest with 0 V the stroke does not move (gravity bends the deviation spring only).
    for _ in 0..50 {
        e.step();
    }
    assert!(e.state()[0].abs() < 1e-12 && e.state()[5].abs() < 1e-12);
    e.set_drive(DriveValue::held(6.0, 0.0));
    e.step();
    let o = *e.last_observation();
    assert!(o.torque > 0.0 && o.current > 0.0);
    // The stall current bounds it, and the torque is the motor's at that current and rate.
    assert!(o.current <= 6.0 / a.dc.resistance);
    let trig = Trig::new(e.state()[1], e.state()[2]);
    let mut dy = [0.0; STATE_LEN];
    let act = Actuation::new(a, e.model()).unwrap();
    let st = act.rhs_observed(
        e.model(),
        &DriveValue::held(6.0, 0.0),
        e.state(),
        0.0,
        &trig,
        &mut dy,
        LiftSide::of(e.state()[5]),
    );
    assert!(
        rel(st.torque, o.torque) < 1e-12,
        "{} vs {}",
        st.torque,
        o.torque
    );
}

#[test]
fn the_actuators_constants_change_between_steps_and_a_bad_one_changes_nothing() {
    let (p, a, _) = shipped("hummingbird-dc.yaml");
    let drive = DriveConfig {
        actuator: a,
        control_rate: Some(1000.0),
    };
    let mut e =
        Engine::with_drive(WingModel::new(p).unwrap(), EngineConfig::default(), drive).unwrap();
    e.set_drive(DriveValue::held(6.0, 0.0));
    // At rest the current is the stall current V/R, whatever R is in force.
    let stall = |e: &Engine| e.actuator_sample().unwrap().current;
    assert!(rel(stall(&e), 6.0 / 12.4) < 1e-15);
    let mut b = a;
    b.dc.resistance = 8.0;
    assert_eq!(e.set_actuator(b).unwrap().unwrap(), 0);
    assert!(rel(stall(&e), 6.0 / 8.0) < 1e-15);
    // Out of range, or another kind: refused, the constants in force stay.
    let mut bad = b;
    bad.dc.gear_ratio = -1.0;
    assert!(e.set_actuator(bad).unwrap().is_err());
    let other = ActuatorParams::for_kind(ActuatorKind::Piezo);
    assert!(e.set_actuator(other).unwrap().is_err());
    assert_eq!(e.actuator().unwrap(), &b);
    // The internal drive has no actuator to change.
    let mut plain = Engine::new(WingModel::new(p).unwrap(), EngineConfig::default());
    assert!(plain.set_actuator(b).is_none());
}

#[test]
fn actuator_keys_in_a_params_file_are_checked_against_their_ranges() {
    let file = |body: &str| format!("flapwing:\n  ros__parameters:\n{body}");
    let ok = ParamsFile::parse(
        &file("    actuator: dc_motor\n    motor_resistance: 8\n    gear_ratio: 12.5\n    drive_amplitude: 9.3\n"),
        "t",
    )
    .unwrap();
    let a = ok.actuator("t").unwrap();
    assert_eq!(a.kind, ActuatorKind::DcMotor);
    assert_eq!(a.dc.resistance, 8.0, "an integer is taken as a double");
    assert_eq!(a.dc.gear_ratio, 12.5);
    assert_eq!(a.dc.torque_constant, 1.75e-3, "unset keys keep flappy's");
    assert_eq!(ok.actuator.waveform.amplitude, Some(9.3));
    // No actuator key: the internal drive, as before.
    let none = ParamsFile::parse(&file("    k_psi: 9.0\n"), "t").unwrap();
    assert!(none.actuator("t").unwrap().is_internal());
    for (body, needle) in [
        ("    actuator: jet\n", "not one of internal"),
        ("    motor_resistance: -3\n", "motor_resistance"),
        ("    gear_efficiency: 1.5\n", "gear_efficiency"),
        ("    piezo_stiffness: .nan\n", "piezo_stiffness"),
        ("    motor_resistance: fast\n", "expected a number"),
        ("    drive_waveform: square\n", "sine, split_cycle"),
    ] {
        let e = ParamsFile::parse(&file(body), "t").and_then(|f| f.actuator("t").map(|_| ()));
        let e = e.unwrap_err();
        // A key that does not read carries serde's message (with its line) as the source.
        let msg = match std::error::Error::source(&e) {
            Some(s) => format!("{e}: {s}"),
            None => e.to_string(),
        };
        assert!(msg.contains(needle), "{body}: {msg}");
    }
}

#[test]
fn simulate_runs_the_shipped_actuated_files_and_refuses_bad_drives() {
    use common::{assert_rejected, flapwing};
    let out = flapwing(&[
        "simulate",
        "--params",
        "params/hummingbird-dc.yaml",
        "--beats",
        "4",
        "--eval-beats",
        "2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["actuator"]["actuator"], "dc_motor");
    assert!(v["actuator"]["peak_current_a"].as_f64().unwrap() > 0.1);
    assert!(v["actuator"]["power_balance_residual"].as_f64().unwrap() < 1e-4);
    assert_eq!(v["waveform"]["amplitude"], 12.0);
    // flappy's split-cycle waveform, and a frequency other than the file's.
    let out = flapwing(&[
        "simulate",
        "--params",
        "params/hummingbird-dc.yaml",
        "--beats",
        "4",
        "--eval-beats",
        "2",
        "--waveform",
        "split_cycle",
        "--split-cycle",
        "0.1",
        "--drive-frequency",
        "30",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["waveform"]["shape"], "split_cycle");
    assert_eq!(v["model"]["flap_frequency_hz"], 30.0);
    // The torque source with no amplitude given is the internal drive's M_max.
    let out = flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--actuator",
        "torque",
        "--beats",
        "4",
        "--eval-beats",
        "2",
        "--json",
    ]);
    let internal = flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--beats",
        "4",
        "--eval-beats",
        "2",
        "--json",
    ]);
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_slice(&out.stdout).unwrap(),
        serde_json::from_slice(&internal.stdout).unwrap(),
    );
    let (la, lb) = (
        a["lift_to_weight"].as_f64().unwrap(),
        b["lift_to_weight"].as_f64().unwrap(),
    );
    assert!(rel(la, lb) < 1e-5, "{la} vs {lb}");
    // Refused with a reason: over max_drive, an unknown kind, drive flags without an actuator.
    assert_rejected(
        &flapwing(&[
            "simulate",
            "--params",
            "params/hummingbird-dc.yaml",
            "--drive-amplitude",
            "30",
        ]),
        &["max_drive"],
    );
    assert_rejected(&flapwing(&["simulate", "--actuator", "jet"]), &["jet"]);
    assert_rejected(
        &flapwing(&["simulate", "--drive-amplitude", "3"]),
        &["external actuator"],
    );
    assert_rejected(
        &flapwing(&[
            "simulate",
            "--params",
            "params/hummingbird-dc.yaml",
            "--split-cycle",
            "0.7",
        ]),
        &["split_cycle"],
    );
}

#[test]
fn another_kind_keeps_the_constants_and_takes_its_own_limits() {
    let mut file = ActuatorParams::for_kind(ActuatorKind::DcMotor);
    file.dc.resistance = 7.5;
    file.piezo.coupling *= 2.0;
    file.link_inertia = 1e-12;
    file.max_drive = 12.0;
    assert_eq!(
        file.as_kind(ActuatorKind::DcMotor),
        file,
        "same kind: unchanged"
    );
    let piezo = file.as_kind(ActuatorKind::Piezo);
    let limits = ActuatorParams::for_kind(ActuatorKind::Piezo);
    assert_eq!(piezo.kind, ActuatorKind::Piezo);
    assert_eq!((piezo.dc, piezo.piezo), (file.dc, file.piezo));
    assert_eq!(piezo.link_inertia, file.link_inertia);
    assert_eq!(
        (piezo.max_drive, piezo.max_current),
        (limits.max_drive, limits.max_current)
    );
}
