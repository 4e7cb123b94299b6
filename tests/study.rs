//! The offline studies as a user runs them: `flapwing sweep` (rows, determinism, shards and
//! merge, bad input) and `flapwing optimize` (thesis ch. 4 claims at M̂max = 21).

use flapwing::model::WingParameters;
use flapwing::study::optimize::{self, Category, OptimizeOptions};
mod common;

use common::flapwing;
use common::scratch::Scratch;
use std::path::PathBuf;
use std::process::Output;

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn rejected(out: &Output, needle: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "`{needle}` not in: {err}");
}

/// A small grid that is quick: 3 k̂θ × 2 k̂ψ, 12 wingbeats.
const SMALL: &[&str] = &[
    "--k-theta",
    "1390:1430:20",
    "--k-psi",
    "8,10",
    "--beats",
    "12",
    "--eval-beats",
    "4",
];

fn sweep(out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", "--out", out];
    args.extend_from_slice(SMALL);
    args.extend_from_slice(extra);
    flapwing(&args)
}

fn rows(path: &PathBuf) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(flapwing::study::table::split_line)
        .collect()
}

#[test]
fn sweep_writes_one_row_per_case_in_case_order() {
    let scratch = Scratch::new("study");
    let path = scratch.join("small.csv");
    let report = ok(&sweep(path.to_str().unwrap(), &[]));
    assert!(report.contains("6 cases"), "{report}");
    let t = rows(&path);
    let header = &t[0];
    assert_eq!(t.len(), 7);
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    for name in [
        "lift_to_weight",
        "power_loading_s_per_m",
        "phi_max_deg",
        "theta_min_deg",
        "pattern",
        "outcome",
        "fourier.theta.amplitude_deg.1",
        "fourier.psi.phase_deg.3",
        "coefficients.k_theta",
        "thesis_region",
    ] {
        col(name);
    }
    for (i, r) in t[1..].iter().enumerate() {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[col("index")], i.to_string());
        assert_eq!(r[col("outcome")], "completed");
        assert_eq!(r[col("thesis_region")], "3");
    }
    // k̂θ runs fastest.
    assert_eq!(t[1][col("coefficients.k_theta")], "1390");
    assert_eq!(t[2][col("coefficients.k_theta")], "1410");
    assert_eq!(t[4][col("coefficients.k_psi")], "10");
}

#[test]
fn same_grid_same_file_and_shards_merge_back() {
    let scratch = Scratch::new("study");
    let (a, b) = (scratch.join("a.csv"), scratch.join("b.csv"));
    ok(&sweep(a.to_str().unwrap(), &["--threads", "2"]));
    ok(&sweep(b.to_str().unwrap(), &["--threads", "1"]));
    let full = std::fs::read(&a).unwrap();
    assert_eq!(
        full,
        std::fs::read(&b).unwrap(),
        "identical bytes whatever the threads"
    );

    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| scratch.join(format!("shard{k}.csv")))
        .collect();
    for (k, p) in shards.iter().enumerate() {
        let spec = format!("{}/3", k + 1);
        ok(&sweep(p.to_str().unwrap(), &["--shard", &spec]));
        assert_eq!(rows(p).len(), 3, "2 cases per shard + header");
    }
    let merged = scratch.join("merged.csv");
    let mut args = vec!["merge", "--out", merged.to_str().unwrap(), "--expect", "6"];
    let names: Vec<String> = shards.iter().map(|p| p.display().to_string()).collect();
    args.extend(names.iter().map(String::as_str));
    ok(&flapwing(&args));
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        full,
        "merge(shards) == whole sweep"
    );

    // Errors: a missing shard, a shard given twice, a foreign file.
    let missing = flapwing(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        "--expect",
        "6",
        &names[0],
        &names[1],
    ]);
    rejected(&missing, "missing");
    let twice = flapwing(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        &names[0],
        &names[0],
    ]);
    rejected(&twice, "appears in both");
    let foreign = scratch.join("foreign.csv");
    std::fs::write(&foreign, "a,b\n1,2\n").unwrap();
    rejected(
        &flapwing(&[
            "merge",
            "--out",
            merged.to_str().unwrap(),
            foreign.to_str().unwrap(),
        ]),
        "index",
    );
    let truncated = scratch.join("truncated.csv");
    let text = String::from_utf8(full.clone()).unwrap();
    std::fs::write(&truncated, &text[..text.len() - 40]).unwrap();
    rejected(
        &flapwing(&[
            "merge",
            "--out",
            merged.to_str().unwrap(),
            truncated.to_str().unwrap(),
        ]),
        "fields",
    );
}

#[test]
fn sweep_rejects_bad_input() {
    let scratch = Scratch::new("study");
    let out = scratch.join("bad.csv");
    let o = out.to_str().unwrap();
    rejected(
        &flapwing(&["sweep", "--out", o, "--k-psi", "2:20"]),
        "k_psi",
    );
    rejected(
        &flapwing(&["sweep", "--out", o, "--k-theta", "-5"]),
        "k_theta",
    );
    rejected(&flapwing(&["sweep", "--out", o, "--shard", "4/3"]), "shard");
    rejected(
        &flapwing(&[
            "sweep",
            "--out",
            "/proc/no/such/dir/x.csv",
            "--k-psi",
            "8",
            "--k-theta",
            "1410",
        ]),
        "cannot write",
    );
    rejected(
        &flapwing(&[
            "sweep",
            "--out",
            o,
            "--k-psi",
            "8",
            "--k-theta",
            "1410",
            "--plot",
            "/tmp/x",
        ]),
        "two swept axes",
    );
}

/// Thesis §4.4: the optima sit on L = 1 (the constraint is active), and category B (deviation
/// free) beats category A (deviation locked) in power loading.
#[test]
fn optima_are_on_the_lift_constraint_and_b_beats_a() {
    let base = WingParameters::default();
    let a = optimize::optimise(&base, &OptimizeOptions::new(Category::A, 21.0), &mut |_| {});
    let b = optimize::optimise(&base, &OptimizeOptions::new(Category::B, 21.0), &mut |_| {});
    for r in [&a, &b] {
        assert!(
            (r.summary.lift_to_weight - 1.0).abs() < 1e-3,
            "L = {}",
            r.summary.lift_to_weight
        );
        assert!(r.summary.lift_to_weight >= 1.0);
        assert!(r.summary.within_physical_range);
        assert_eq!(r.nm.stopped_by, "diameter");
        // Evaluation bookkeeping: GA = generations × population, memo never runs more.
        let pop = if r.category == Category::A { 20 } else { 30 };
        assert_eq!(r.ga.evaluations, r.ga.generations * pop);
        assert!(r.simulations <= r.evaluations + 1);
        // NM improves on (or keeps) the GA's best feasible point.
        assert!(
            -r.summary.power_loading_s_per_m <= r.ga.best_score + 1e-9 || r.ga.best_score > 0.0
        );
    }
    assert_eq!(a.coefficients.k_theta, 50000.0);
    assert!(
        b.summary.power_loading_s_per_m > a.summary.power_loading_s_per_m,
        "B {} vs A {}",
        b.summary.power_loading_s_per_m,
        a.summary.power_loading_s_per_m
    );
    assert_eq!(
        b.summary.pattern,
        flapwing::analysis::Pattern::FigureOfEight
    );
    assert!(b.summary.beta_psi_deg < -90.0, "delayed rotation");
}

#[test]
fn optimize_cli_reports_json_and_rejects_bad_input() {
    let out = ok(&flapwing(&[
        "optimize",
        "--category",
        "A",
        "--generations",
        "2",
        "--nm-max-evaluations",
        "10",
        "--json",
        "--quiet",
    ]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let r = &v["results"][0];
    assert_eq!(r["category"], "A");
    assert_eq!(r["ga"]["generations"], 2);
    assert!(r["summary"]["fourier"]["phi"]["amplitude_deg"].is_array());
    assert!(r["evaluations"].as_u64().unwrap() >= 40);
    rejected(&flapwing(&["optimize", "--category", "C"]), "category");
    rejected(
        &flapwing(&["optimize", "--category", "B", "--m-max", "x"]),
        "m_max",
    );
    rejected(
        &flapwing(&["optimize", "--category", "B", "--seeds", "1,x"]),
        "seed",
    );
}

/// `reproduce --skip-optimize`: Table 3.1 and the sweep with its maps, from nothing.
#[test]
fn reproduce_writes_the_report_and_figures() {
    let scratch = Scratch::new("study");
    let dir = scratch.join("reproduce");
    let _ = std::fs::remove_dir_all(&dir);
    let out = ok(&flapwing(&[
        "reproduce",
        dir.to_str().unwrap(),
        "--skip-optimize",
        "--fast",
    ]));
    assert!(out.contains("reproduced into"), "{out}");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "## Table 3.1",
        "| R3 L | 1.560 |",
        "four regions of Fig. 3.3",
        "| 3 |",
        "deviation",
    ] {
        assert!(report.contains(needle), "{needle} missing from report.md");
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("sweep.csv"))
            .unwrap()
            .lines()
            .count(),
        1001
    );
    for stem in [
        "fig3_2a_lift_to_weight",
        "fig3_2b_power_loading",
        "fig3_3_regions",
        "figB_1_stroke_amplitude",
        "figB_2_rotation_amplitude",
        "figB_3_deviation_amplitude",
        "fig3_4_3_5_trajectory",
        "fig3_4_3_5_kinematics",
    ] {
        for ext in ["png", "svg"] {
            let f = dir.join("figures").join(format!("{stem}.{ext}"));
            let bytes = std::fs::read(&f).unwrap_or_else(|_| panic!("{} missing", f.display()));
            assert!(bytes.len() > 1000, "{} is empty", f.display());
        }
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(v["sweep"]["cases"], 1000);
}

#[test]
fn simulate_plot_writes_both_formats() {
    let scratch = Scratch::new("study");
    let dir = scratch.join("simulate-plot");
    ok(&flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--plot",
        dir.to_str().unwrap(),
    ]));
    for f in [
        "trajectory.png",
        "trajectory.svg",
        "kinematics.png",
        "kinematics.svg",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let png = std::fs::read(dir.join("kinematics.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // Unwritable figure directory: a clear error, exit 2.
    rejected(
        &flapwing(&["simulate", "--plot", "/proc/flapwing-no"]),
        "proc",
    );
}
