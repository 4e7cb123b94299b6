//! Recording without DDS: `simulate --mcap`, the recorder's crash-loss bound, and
//! `replay --to-node` (the rerun) on runs built the way the node's loop builds them.

mod common;

use common::scratch::Scratch;
use common::{assert_rejected, flapwing};
use flapwing::bag::recorder::{Recorder, RecorderConfig};
use flapwing::bag::rerun::{self, RecordedRun};
use flapwing::bag::writer::{BagOptions, cdr_bytes, from_cdr};
use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::msgs as m;
use flapwing::msgs::convert::{self, Frames};
use flapwing::msgs::streams::SENSOR_DATA;
use flapwing::realtime::{Engine, EngineConfig, StepEvent};
use std::time::{Duration, Instant};

fn messages(bytes: &[u8]) -> Vec<mcap::Message<'_>> {
    mcap::MessageStream::new(bytes)
        .expect("stream")
        .collect::<Result<_, _>>()
        .expect("messages")
}

fn metadata(bytes: &[u8], name: &str) -> std::collections::BTreeMap<String, String> {
    let bag =
        flapwing::bag::reader::Bag::from_bytes(std::path::Path::new("b3.mcap"), bytes.to_vec())
            .expect("opens");
    bag.metadata_record(name).expect("metadata record").clone()
}

#[test]
fn simulate_mcap_is_deterministic_and_matches_simulate() {
    let scratch = Scratch::new("record");
    let a = scratch.join("b3-a.mcap");
    let b = scratch.join("b3-b.mcap");
    let out = flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--json",
        "--mcap",
        a.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let out = flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--mcap",
        b.to_str().expect("path"),
    ]);
    assert!(out.status.success());
    let bytes = std::fs::read(&a).expect("read");
    assert_eq!(
        bytes,
        std::fs::read(&b).expect("read"),
        "same case, same bytes"
    );

    let msgs = messages(&bytes);
    let count = |topic: &str| msgs.iter().filter(|m| m.channel.topic == topic).count();
    // 40 wingbeats at 512 samples, from t = 0 inclusive.
    assert_eq!(count("/flapwing/state"), 40 * 512 + 1);
    assert_eq!(count("/flapwing/aero"), count("/flapwing/state"));
    assert_eq!(count("/tf"), count("/flapwing/state"));
    assert_eq!(count("/flapwing/marker"), 1);
    let beats: Vec<m::WingbeatSummary> = msgs
        .iter()
        .filter(|m| m.channel.topic == "/flapwing/wingbeat")
        .map(|m| from_cdr(&m.data).expect("decode"))
        .collect();
    assert!(
        (37..=40).contains(&beats.len()),
        "{} wingbeats",
        beats.len()
    );
    // The last wingbeat of a periodic case against simulate's average over the last ten.
    let last = beats.last().expect("a wingbeat");
    let l = summary["lift_to_weight"].as_f64().expect("L");
    let pl = summary["power_loading_s_per_m"].as_f64().expect("PL");
    assert!(
        (last.lift_to_weight / l - 1.0).abs() < 1e-3,
        "{} vs {l}",
        last.lift_to_weight
    );
    assert!(
        (last.power_loading / pl - 1.0).abs() < 1e-3,
        "{} vs {pl}",
        last.power_loading
    );
    // Simulated time: the stamp of sample k is k / (512 f).
    let s: m::WingState = from_cdr(
        &msgs
            .iter()
            .find(|m| m.channel.topic == "/flapwing/state" && m.sequence == 512)
            .expect("sample")
            .data,
    )
    .expect("decode");
    let t = f64::from(s.header.stamp.sec) + f64::from(s.header.stamp.nanosec) * 1e-9;
    assert!((t - 1.0 / 240.0).abs() < 1e-9, "{t}");
    let md = metadata(&bytes, "flapwing");
    assert_eq!(md["source"], "simulate");
    let params: WingParameters = serde_json::from_str(&md["wing_parameters"]).expect("params");
    assert_eq!(
        params.coefficients.k_theta,
        summary["coefficients"]["k_theta"].as_f64().expect("k")
    );
    assert!(md["parameters_yaml"].contains("ros__parameters"));
}

#[test]
fn simulate_mcap_to_an_unwritable_path_fails_cleanly() {
    let out = flapwing(&["simulate", "--mcap", "/nonexistent-dir/x.mcap"]);
    assert_rejected(&out, &["/nonexistent-dir/x.mcap"]);
}

#[test]
fn a_crash_keeps_every_message_the_recorder_said_it_flushed() {
    let scratch = Scratch::new("record");
    // The file is read while the recorder is still writing, as after a SIGKILL: only closed
    // chunks count. Chunks of 64 MiB never close by size here, so whatever is readable was closed
    // by the 20 ms flush timer. How long after a message its flush comes depends on the
    // machine's scheduling: that is printed, not asserted.
    let path = scratch.join("crash.mcap");
    let config = RecorderConfig {
        path: path.clone(),
        options: BagOptions {
            chunk_size: 64 << 20,
            ..BagOptions::default()
        },
        flush_interval: Duration::from_millis(20),
        split: Default::default(),
    };
    let topics = vec![("/x".to_string(), "flapwing_msgs/WingState", SENSOR_DATA)];
    let (rec, ids) = Recorder::start(config, &topics, &[]).expect("start");
    let h = rec.handle();
    let t0 = Instant::now();
    let (mut worst, mut checks) = (Duration::ZERO, 0);
    let mut i = 0u64;
    let mut next_check = t0 + Duration::from_millis(150);
    // Eight crashes simulated after the first flush; the deadline only bounds a recorder that
    // never flushes.
    while checks < 8 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no flush in 120 s");
        let msg = m::WingState {
            step: i,
            ..Default::default()
        };
        let now_ns = t0.elapsed().as_nanos() as u64;
        h.record(ids[0], now_ns, now_ns, cdr_bytes(&msg).expect("cdr"));
        i += 1;
        if Instant::now() >= next_check {
            next_check += Duration::from_millis(97);
            let flushed = h.flushed();
            let crash_ns = t0.elapsed().as_nanos() as u64;
            let bytes = std::fs::read(&path).expect("read");
            let readable: Vec<u64> = mcap::MessageStream::new(&bytes)
                .expect("stream")
                .take_while(Result::is_ok)
                .filter_map(Result::ok)
                .map(|m| m.log_time)
                .collect();
            assert!(
                readable.len() as u64 >= flushed,
                "{} readable of {flushed} flushed",
                readable.len()
            );
            if flushed > 0 {
                checks += 1;
                let last = readable.last().copied().unwrap_or(0);
                worst = worst.max(Duration::from_nanos(crash_ns.saturating_sub(last)));
            }
        }
        std::thread::sleep(Duration::from_micros(100));
    }
    drop(h);
    let report = rec.finish();
    assert_eq!(report.written, i);
    println!("{i} messages; worst loss at a simulated crash: {worst:?} (flush every 20 ms)");
}

/// A run made the way the node's loop makes it: controls at step boundaries with a status each,
/// a sample every `every` steps, the wingbeat summaries as they complete.
struct LoopLike {
    engine: Engine,
    run: RecordedRun,
    frames: Frames,
    every: u64,
}

impl LoopLike {
    fn new(params: WingParameters) -> Self {
        let engine = Engine::new(
            WingModel::new(params).expect("model"),
            EngineConfig::default(),
        );
        let run = RecordedRun {
            params,
            engine: EngineConfig::default(),
            ..Default::default()
        };
        Self {
            engine,
            run,
            frames: Frames::new("flapwing"),
            every: 48,
        }
    }

    fn status(&mut self, source: &str, field: &str) {
        let c = self.engine.coefficients();
        self.run.statuses.push(m::CommandStatus {
            accepted: true,
            source: source.into(),
            field: field.into(),
            applied_at_step: self.engine.step_index(),
            coefficients: c.into(),
            ..Default::default()
        });
    }

    fn steps(&mut self, n: u64) {
        for _ in 0..n {
            match self.engine.step() {
                StepEvent::Wingbeat(w) => {
                    self.run
                        .wingbeats
                        .push(convert::wingbeat(&w, 7, &self.frames));
                }
                StepEvent::Diverged { .. } => panic!("no divergence expected"),
                StepEvent::Nothing => {}
            }
            if self.engine.step_index().is_multiple_of(self.every) {
                let s = self.engine.sample();
                self.run
                    .states
                    .push(convert::wing_state(&s, 11, &self.frames));
                self.run.aero.push(convert::wing_aero(&s, 11, &self.frames));
                self.run
                    .power
                    .push(convert::wing_power(&s, 11, &self.frames));
            }
        }
    }
}

fn r3() -> WingParameters {
    WingParameters::default()
}

fn scripted_run() -> RecordedRun {
    let mut l = LoopLike::new(r3());
    l.steps(1000);
    let b3 = Coefficients {
        k_phi: 33.92,
        k_theta: 2000.0,
        k_psi: 12.0,
        m_max: 21.0,
    };
    l.engine.apply(b3).expect("apply");
    l.status("command", "");
    l.steps(3001);
    // A parameter change: k_psi = 16 through /parameter_events.
    let mut p = *l.engine.model().params();
    p.coefficients.k_psi = 16.0;
    l.engine
        .replace_model(WingModel::new(p).expect("model"))
        .expect("replace");
    l.status("parameter", "k_psi");
    l.run.parameter_events.push(convert::parameter_event(
        0,
        "/flapwing",
        "k_psi",
        &flapwing::config::parameters::Value::Double(16.0),
    ));
    l.steps(2500);
    l.engine.reset();
    l.status("reset", "");
    l.steps(3000);
    l.run
}

#[test]
fn rerun_reproduces_a_loop_like_run_exactly() {
    let run = scripted_run();
    assert!(run.wingbeats.len() > 30);
    let r = rerun::rerun(&run).expect("rerun");
    println!("{r:#?}");
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert_eq!(r.controls_applied, 3);
    for t in &r.topics {
        assert_eq!(t.compared, t.recorded, "{}", t.type_name);
        assert_eq!(
            t.identical, t.recorded,
            "{}: {:?}",
            t.type_name, t.first_mismatch
        );
    }
    assert!(r.reproduced(0.0));
}

#[test]
fn rerun_finds_a_changed_value_and_a_missing_parameter_event() {
    let mut run = scripted_run();
    run.states[40].rotation += 1e-9;
    let r = rerun::rerun(&run).expect("rerun");
    assert!(!r.reproduced(0.0));
    assert!(r.reproduced(1e-6), "within a tolerance of 1e-6");
    let states = &r.topics[0];
    assert_eq!(states.identical, states.recorded - 1);
    assert!(
        (states.max_abs_diff - 1e-9).abs() < 1e-12,
        "{}",
        states.max_abs_diff
    );
    let first = states.first_mismatch.as_deref().expect("described");
    assert!(
        first.contains(&format!("step {}", run.states[40].step)),
        "{first}"
    );

    let mut run = scripted_run();
    run.parameter_events.clear();
    let r = rerun::rerun(&run).expect("rerun");
    assert!(
        r.problems.iter().any(|p| p.contains("k_psi")),
        "{:?}",
        r.problems
    );
    assert!(!r.reproduced(0.0));
    // Without the k_psi change the states after it differ.
    assert!(r.topics[0].identical < r.topics[0].recorded);
}

#[test]
fn replay_rejects_bad_input() {
    let scratch = Scratch::new("record");
    let out = flapwing(&["replay", "/nonexistent.mcap", "--to-node"]);
    assert_rejected(&out, &["/nonexistent.mcap"]);
    let not_mcap = scratch.join("not.mcap");
    std::fs::write(&not_mcap, b"hello, not an mcap file").expect("write");
    let out = flapwing(&["replay", not_mcap.to_str().expect("path"), "--to-node"]);
    assert_rejected(&out, &["not.mcap"]);
    let out = flapwing(&["replay", not_mcap.to_str().expect("path"), "--rate", "-1"]);
    assert_rejected(&out, &["--rate"]);
    // A recording of simulate is not a node run.
    let sim = scratch.join("sim-r3.mcap");
    let out = flapwing(&[
        "simulate",
        "--beats",
        "4",
        "--eval-beats",
        "2",
        "--mcap",
        sim.to_str().expect("p"),
    ]);
    assert!(out.status.success());
    let out = flapwing(&["replay", sim.to_str().expect("path"), "--to-node"]);
    assert_rejected(&out, &["flapwing node"]);
}
