//! The fixed-step engine against converged solutions: for each case and step count, the relative
//! difference of L and PL on the last of 60 wingbeats from rest, against `simulate` at rtol
//! 1e-10 with 16384 samples per wingbeat (dL, dPL) and against the engine itself at 1600 steps
//! per wingbeat; and the right-hand-side evaluations per wingbeat. The figures of
//! docs/model.md §15.
//!
//! `cargo run --release --example engine_accuracy -- [--cases R3,B3] [STEPS ...]`

use flapwing::analysis::{self, RunOptions};
use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::realtime::{Engine, EngineConfig, StepEvent, WingbeatSummary};

fn model(c: Coefficients) -> WingModel {
    let p = WingParameters {
        coefficients: c,
        ..WingParameters::default()
    };
    WingModel::new(p).expect("model")
}

fn case(k_phi: f64, k_theta: f64, k_psi: f64, m_max: f64) -> Coefficients {
    Coefficients {
        k_phi,
        k_theta,
        k_psi,
        m_max,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut only: Option<String> = None;
    let mut random = 0usize;
    let mut custom = Vec::new();
    let mut steps = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--cases" {
            only = it.next().cloned();
        } else if a == "--k" {
            let v: Vec<f64> = it
                .next()
                .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
                .unwrap_or_default();
            if v.len() < 3 {
                eprintln!("--k takes k_phi,k_theta,k_psi[,m_max]");
                std::process::exit(2);
            }
            custom.push(case(v[0], v[1], v[2], v.get(3).copied().unwrap_or(21.0)));
        } else if a == "--random" {
            random = it.next().and_then(|n| n.parse().ok()).unwrap_or(10);
        } else if let Ok(n) = a.parse::<u32>() {
            steps.push(n);
        } else {
            eprintln!(
                "usage: engine_accuracy [--cases NAME,NAME] [--random N] [--k KPHI,KTHETA,KPSI[,M]] [STEPS ...]"
            );
            std::process::exit(2);
        }
    }
    if steps.is_empty() {
        steps = vec![100, 120, 150, 200];
    }
    // R2 is erratic (region 2 of Fig. 3.3): its wingbeats do not converge, at any step.
    let mut cases = vec![
        ("R2 erratic", case(33.92, 210.0, 14.0, 21.0)),
        ("R3", case(33.92, 1410.0, 8.0, 21.0)),
        ("R4", case(33.92, 1800.0, 4.0, 21.0)),
        ("A3", case(113.68, 50000.0, 21.5, 21.0)),
        ("B3", case(120.24, 1388.6, 11.31, 21.0)),
        ("B3 M15", case(120.24, 1388.6, 11.31, 15.0)),
        ("B3 M30", case(120.24, 1388.6, 11.31, 30.0)),
        // Across Table 4.1's box.
        ("k 20/7000/50", case(20.0, 7000.0, 50.0, 21.0)),
        ("k 200/3000/30", case(200.0, 3000.0, 30.0, 21.0)),
        ("k 60/500/20", case(60.0, 500.0, 20.0, 21.0)),
        ("k 150/5000/5", case(150.0, 5000.0, 5.0, 21.0)),
    ];
    // `--random N`: N more points drawn uniformly from Table 4.1's category-B box (M̂ = 21), the
    // same ones on every run. Erratic ones show as a large difference at every step count.
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = |a: f64, b: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        a + (b - a) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let names: Vec<String> = (0..random).map(|i| format!("random {i}")).collect();
    for name in &names {
        let c = case(
            uniform(20.0, 200.0),
            uniform(30.0, 7000.0),
            uniform(2.0, 50.0),
            21.0,
        );
        cases.push((name.as_str(), c));
    }
    let custom_names: Vec<String> = (0..custom.len()).map(|i| format!("k {i}")).collect();
    for (name, c) in custom_names.iter().zip(&custom) {
        if only.is_none() {
            cases.push((name.as_str(), *c));
        }
    }
    if !custom.is_empty() && only.is_none() {
        // --k alone: only the given cases.
        cases.retain(|(n, _)| custom_names.iter().any(|c| c == n));
    }
    let beats: u32 = 60;
    let opts = RunOptions {
        beats,
        eval_beats: 1,
        rtol: 1e-10,
        atol: 1e-13,
        max_steps: 4_000_000,
        // simulate's means by the trapezoid over its samples: at the default 512 per wingbeat
        // the lift switch costs up to 4e-5 (docs/model.md §15); 16384 make that negligible.
        samples_per_beat: 16384,
        ..RunOptions::default()
    };
    println!(
        "case          steps  L (ref)   dL        dPL       dL(1600)  dPL(1600) evaluations/beat  h·ω_n (θ ψ φ)  pattern (ref)"
    );
    for (name, c) in cases {
        if let Some(o) = &only
            && !o.split(',').any(|x| x == name)
        {
            continue;
        }
        let reference = analysis::simulate(&model(c), &opts).0;
        let Some((fine, _)) = last_wingbeat(c, 1600, beats) else {
            println!("{name:13}  diverged at 1600 steps");
            continue;
        };
        let modes = model(c).spring_modes();
        for &n in &steps {
            let last = last_wingbeat(c, n, beats);
            let rel = |a: f64, b: f64| ((a - b) / b).abs();
            match last {
                Some((s, evaluations)) => println!(
                    "{name:13} {n:5}  {:.5}  {:.2e}  {:.2e}  {:.2e}  {:.2e}  {evaluations:.0}  (k {:.1} {:.0} {:.2})  {:.3} {:.3} {:.3}  {}",
                    reference.lift_to_weight,
                    rel(s.lift_to_weight, reference.lift_to_weight),
                    rel(s.power_loading, reference.power_loading_s_per_m),
                    rel(s.lift_to_weight, fine.lift_to_weight),
                    rel(s.power_loading, fine.power_loading),
                    c.k_phi,
                    c.k_theta,
                    c.k_psi,
                    modes[0] / f64::from(n),
                    modes[1] / f64::from(n),
                    modes[2] / f64::from(n),
                    reference.pattern.name(),
                ),
                None => println!("{name:13} {n:5}  diverged"),
            }
        }
    }
}

/// The engine's last of `beats` - 1 wingbeats at `n` steps per wingbeat, and its evaluations per
/// drive period; None if it diverged.
fn last_wingbeat(c: Coefficients, n: u32, beats: u32) -> Option<(WingbeatSummary, f64)> {
    let mut e = Engine::new(
        model(c),
        EngineConfig {
            steps_per_beat: n,
            ..Default::default()
        },
    );
    let mut count = 0;
    for _ in 0..(n as usize * (beats as usize + 2)) {
        match e.step() {
            StepEvent::Wingbeat(s) => {
                count += 1;
                if count == beats - 1 {
                    return Some((s, e.evaluations() as f64 / e.t_hat()));
                }
            }
            StepEvent::Diverged { .. } => return None,
            StepEvent::Nothing => {}
        }
    }
    None
}
