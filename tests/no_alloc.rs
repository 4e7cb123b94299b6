//! "No allocation, locking or I/O on the integration path" (issue 4), checked for the allocation
//! part: a counting global allocator counts what the thread under test allocates
//! - while the engine steps through wingbeats, accepted and rejected commands, a model swap, a
//!   reset and a divergence;
//! - while the node's loop (`realtime::runtime::Loop`, the real-time thread without DDS) runs, at
//!   real time and free-running, with controls arriving (some refused by the real-time
//!   budget) and its rings drained.
//!
//! Everything is built before counting starts, as the node builds it before the loop starts.

use flapwing::config::parameters::{self, Value};
use flapwing::model::{CoefficientBounds, Coefficients, WingModel, WingParameters};
use flapwing::realtime::budget::StepCost;
use flapwing::realtime::control::{Change, Control};
use flapwing::realtime::pacing::Rate;
use flapwing::realtime::runtime::{Loop, LoopConfig, Telemetry};
use flapwing::realtime::{Engine, EngineConfig, StepEvent};
use std::alloc::{GlobalAlloc, Layout, System};

mod common;
use common::{b3, model};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: every call is passed on to the system allocator unchanged; the counting touches only
// const-initialised thread-locals, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, passed on to the system allocator unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, passed on to the system allocator unchanged.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, passed on to the system allocator unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on to the system allocator unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made on this thread by `f`.
fn allocations<T>(f: impl FnOnce() -> T) -> (T, u64) {
    COUNT.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    let out = f();
    COUNTING.with(|on| on.set(false));
    (out, COUNT.with(|n| n.get()))
}

#[test]
fn the_counter_sees_an_allocation() {
    let (v, n) = allocations(|| std::hint::black_box(vec![1u8; 64]));
    assert_eq!(v.len(), 64);
    assert!(n >= 1, "the counting allocator does not count");
}

#[test]
fn the_engine_never_allocates_after_construction() {
    let loose = CoefficientBounds {
        k_phi: [0.0, 200.0],
        k_theta: [0.0, 5e4],
        k_psi: [0.0, 50.0],
        m_max: [0.0, 40.0],
    };
    let config = EngineConfig {
        bounds: loose,
        ..Default::default()
    };
    let mut engine = Engine::new(model(Coefficients::default()), config);
    let swapped = model(b3());
    let bad = Coefficients {
        k_psi: f64::NAN,
        ..b3()
    };
    // No springs and a strong drive, without aerodynamics: the stroke runs past its limit.
    let mut wild = WingParameters {
        coefficients: Coefficients {
            k_phi: 0.0,
            k_theta: 0.0,
            k_psi: 0.0,
            m_max: 40.0,
        },
        ..Default::default()
    };
    wild.options.aerodynamics = false;
    let wild = WingModel::new(wild).expect("model");

    let ((wingbeats, diverged), n) = allocations(|| {
        let mut wingbeats = 0;
        let mut diverged = 0;
        let mut run = |e: &mut Engine, steps: usize| {
            for _ in 0..steps {
                match e.step() {
                    StepEvent::Wingbeat(_) => wingbeats += 1,
                    StepEvent::Diverged { .. } => diverged += 1,
                    StepEvent::Nothing => {}
                }
                std::hint::black_box(e.sample());
            }
        };
        run(&mut engine, 30 * 200);
        assert!(engine.apply(b3()).is_ok());
        assert!(engine.apply(bad).is_err());
        run(&mut engine, 10 * 200);
        assert!(engine.replace_model(swapped).is_ok());
        run(&mut engine, 10 * 200);
        engine.reset();
        run(&mut engine, 10 * 200);
        assert!(engine.replace_model(wild).is_ok());
        run(&mut engine, 20_000);
        (wingbeats, diverged)
    });
    assert!(wingbeats > 40, "{wingbeats} wingbeats");
    assert!(diverged >= 1, "the wild model did not diverge");
    assert_eq!(n, 0, "the engine allocated {n} times while stepping");
}

/// Steps the loop must have made, seen in its samples, before it is stopped.
const LOOP_STEPS: u64 = 10_000;
const HANG_GUARD: Duration = Duration::from_secs(300);

/// Runs the loop on its own thread for at least `wall` and until it has taken every control,
/// answered them and made [`LOOP_STEPS`] steps (however loaded the machine: the test never
/// judges time), feeding controls and draining its rings from this one; returns the loop
/// thread's allocations and the steps it made.
fn run_loop(rate: Rate, wall: Duration) -> (u64, u64) {
    let engine = Engine::new(model(b3()), EngineConfig::default());
    let telemetry = Arc::new(Telemetry::default());
    // A slow machine's step cost (until the loop measures its own): at real time the 1 kHz
    // change and the stiff springs below are over the budget, refused without allocating.
    telemetry.set_step_cost(StepCost {
        ns_per_step: 10_000.0,
        substeps: 1,
    });
    let stop = Arc::new(AtomicBool::new(false));
    let config = LoopConfig::new(rate, 1000.0);
    let (l, mut ctl, mut out) = Loop::new(engine, config, telemetry, stop.clone());
    let h = std::thread::spawn(move || allocations(move || l.run()));
    let bad = Coefficients {
        k_theta: -1.0,
        ..b3()
    };
    let stiff = Coefficients {
        k_theta: 50_000.0,
        ..b3()
    };
    let setting = |name, v| parameters::setting(name, &Value::Double(v)).expect("setting");
    let controls = [
        Change::Command(Coefficients::default()),
        Change::Command(bad),
        Change::Command(stiff),
        Change::Parameter(setting("flap_frequency", 1000.0)),
        Change::Command(Coefficients::default()),
        Change::Parameter(setting("k_psi", 11.31)),
        Change::Parameter(setting("air_density", 1.2)),
        Change::Pause,
        Change::Resume,
        Change::Reset,
    ]
    .map(|change| Control { ticket: 1, change });
    let start = std::time::Instant::now();
    let mut next = controls.iter();
    let (mut samples, mut wingbeats, mut statuses, mut last_step) = (0u64, 0u64, 0u64, 0u64);
    let mut pushed = 0;
    loop {
        let done = pushed == controls.len()
            && samples > 0
            && wingbeats > 0
            && statuses >= 9
            && last_step > LOOP_STEPS;
        // The guard only ends a loop that never gets there: the asserts below say what is missing.
        if start.elapsed() >= wall && (done || start.elapsed() >= HANG_GUARD) {
            break;
        }
        if let Some(c) = next.next() {
            ctl.push(*c).expect("control ring");
            pushed += 1;
        }
        while let Ok(s) = out.samples.pop() {
            samples += 1;
            last_step = s.value.step;
        }
        while out.wingbeats.pop().is_some() {
            wingbeats += 1;
        }
        while out.statuses.pop().is_ok() {
            statuses += 1;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    stop.store(true, Ordering::Relaxed);
    let ((engine, _stats), n) = h.join().expect("loop thread");
    assert!(
        samples > 0 && wingbeats > 0,
        "{samples} samples, {wingbeats} wingbeats"
    );
    assert!(statuses >= 9, "{statuses} statuses for 10 controls");
    (n, engine.step_index())
}

#[test]
fn the_real_time_loop_never_allocates() {
    for rate in [Rate::Factor(1.0), Rate::Max] {
        let (n, steps) = run_loop(rate, Duration::from_millis(600));
        assert!(steps > LOOP_STEPS, "{rate:?}: {steps} steps");
        assert_eq!(n, 0, "{rate:?}: the loop thread allocated {n} times");
    }
}

#[test]
fn a_driven_engine_never_allocates_after_construction() {
    use flapwing::model::{ActuatorKind, ActuatorParams, DriveValue, Waveform};
    use flapwing::realtime::DriveConfig;
    let mut actuator = ActuatorParams::for_kind(ActuatorKind::DcMotor);
    actuator.dc.inductance = 1e-3;
    let drive = DriveConfig {
        actuator,
        control_rate: Some(1000.0),
    };
    let mut engine =
        Engine::with_drive(model(b3()), EngineConfig::default(), drive).expect("engine");
    let per_tick = engine.steps_per_tick();
    let (steps, n) = allocations(|| {
        for tick in 0..3000u32 {
            engine.set_drive(DriveValue::held(3.0 * (f64::from(tick) * 0.7).sin(), 0.0));
            for _ in 0..per_tick {
                std::hint::black_box(engine.step_unfitted());
            }
            std::hint::black_box(engine.sample());
            std::hint::black_box(engine.actuator_sample());
        }
        engine.set_waveform(Waveform::sine(2.0, 240.0));
        for _ in 0..2000 {
            std::hint::black_box(engine.step());
        }
        engine.reset();
        engine.step_index()
    });
    assert!(steps > 5000);
    assert_eq!(n, 0, "the driven engine allocated {n} times while stepping");
}

#[test]
fn the_hil_rig_never_allocates_after_construction() {
    use flapwing::hil::frame::{DriveFrame, FLAG_ENABLE};
    use flapwing::hil::{EncoderConfig, HilConfig, Mode, Rig};
    use flapwing::model::{ActuatorKind, ActuatorParams};
    use flapwing::realtime::DriveConfig;
    let drive = DriveConfig {
        actuator: ActuatorParams::for_kind(ActuatorKind::DcMotor),
        control_rate: Some(1000.0),
    };
    for mode in [Mode::Lockstep, Mode::WallClock] {
        let engine =
            Engine::with_drive(model(b3()), EngineConfig::default(), drive).expect("engine");
        let config = HilConfig {
            mode,
            encoder: EncoderConfig {
                counts_per_rev: 4096,
                noise: 1e-3,
                delay_ticks: 3,
                seed: 1,
            },
            ..Default::default()
        };
        let mut rig = Rig::new(engine, config).expect("rig");
        let frames: Vec<[u8; 40]> = (0..2000u64)
            .map(|k| {
                DriveFrame {
                    seq: k as u32,
                    tick: k,
                    u0: 3.0 * (k as f64 * 0.2).sin(),
                    u1: 0.0,
                    flags: FLAG_ENABLE,
                }
                .encode()
            })
            .collect();
        let (replies, n) = allocations(|| {
            let mut replies = 0;
            for (k, f) in frames.iter().enumerate() {
                let now = k as f64 * 1e-3;
                if rig.on_frame(f, now).reply.is_some() {
                    replies += 1;
                }
                let _ = rig.on_frame(&f[..12], now);
                if mode == Mode::WallClock {
                    for _ in 0..rig.engine().steps_per_tick() {
                        if rig.step(now).0.is_some() {
                            replies += 1;
                        }
                    }
                }
            }
            replies
        });
        assert_eq!(replies, 2000, "{mode:?}");
        assert_eq!(n, 0, "{mode:?}: the rig allocated {n} times");
    }
}
