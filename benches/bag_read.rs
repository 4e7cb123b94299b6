//! What checking CRCs costs the commands that read recordings: every message of
//! `bags/live-tuning.mcap` read (the read of `replay`), the read and decoding of
//! `replay --to-node` (`RecordedRun::from_bag`), and `export --csv` into a temporary directory,
//! each with every CRC checked (chunks and data section, as the commands run) and with none
//! (a switch for this measurement only).
//!
//! Criterion gives each one's wall time; then the cost as a ratio of CPU times, checked /
//! unchecked, taken pair by pair with the two run in turn (the order swapped every pair), so that
//! the machine's drift during the run moves both alike: the median ratio over the pairs, with
//! its min and max.
//!
//! `cargo bench --bench bag_read`

use criterion::Criterion;
use flapwing::bag::export;
use flapwing::bag::messages::ReadOptions;
use flapwing::bag::reader::Bag;
use flapwing::bag::rerun::RecordedRun;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn options(check: bool) -> ReadOptions {
    ReadOptions {
        check_crcs: check,
        ..ReadOptions::default()
    }
}

/// The three workloads, by name, as functions of the CRC switch.
type Workload<'a> = (&'static str, Box<dyn Fn(bool) + 'a>);

fn workloads<'a>(bag: &'a Bag, dir: &'a Path) -> Vec<Workload<'a>> {
    vec![
        (
            "read",
            Box::new(move |check| {
                let mut read = bag.read(options(check));
                let n = (&mut read)
                    .map(|m| m.expect("message").data.len())
                    .sum::<usize>();
                black_box((n, read.data_section().expect("crc")));
            }),
        ),
        (
            "to-node-read",
            Box::new(move |check| {
                black_box(RecordedRun::from_bag(bag, options(check)).expect("run"));
            }),
        ),
        (
            "export",
            Box::new(move |check| {
                black_box(export::export_csv(bag, dir, None, options(check)).expect("export"));
            }),
        ),
    ]
}

/// This thread's CPU time (user + system) in seconds: on a shared machine, time taken by other
/// processes does not count, as wall time would.
fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID needs nothing else.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// CPU seconds of `reps` runs.
fn time(f: &dyn Fn(bool), check: bool, reps: usize) -> f64 {
    let t = thread_cpu_seconds();
    for _ in 0..reps {
        f(check);
    }
    thread_cpu_seconds() - t
}

/// Checked / unchecked, pair by pair: (median, min, max) over `pairs`, each side of a pair as
/// many runs as take about 50 ms.
fn paired(f: &dyn Fn(bool), pairs: usize) -> (f64, f64, f64) {
    let once = time(f, true, 1).max(1e-6);
    let reps = ((0.05 / once).ceil() as usize).clamp(1, 1000);
    let mut ratios: Vec<f64> = (0..pairs)
        .map(|i| {
            let (with, without) = if i % 2 == 0 {
                let a = time(f, true, reps);
                (a, time(f, false, reps))
            } else {
                let b = time(f, false, reps);
                (time(f, true, reps), b)
            };
            with / without
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    (ratios[pairs / 2], ratios[0], ratios[pairs - 1])
}

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("bags/live-tuning.mcap");
    let bag = Bag::open(&path).expect("sample recording");
    let dir: PathBuf =
        std::env::temp_dir().join(format!("flapwing-bench-export-{}", std::process::id()));
    let work = workloads(&bag, &dir);
    let mut c = Criterion::default()
        .without_plots()
        .sample_size(30)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .configure_from_args();
    for (name, f) in &work {
        for (tag, check) in [("crc", true), ("no-crc", false)] {
            c.bench_function(&format!("{name}/{tag}"), |b| b.iter(|| f(check)));
        }
    }
    c.final_summary();
    // `cargo test --benches` runs this without `--bench`: one pair each, as a smoke test.
    let pairs = if std::env::args().any(|a| a == "--bench") {
        41
    } else {
        1
    };
    println!(
        "CRC cost, checked / unchecked time, run in turn (median [min max] of {pairs} pairs):"
    );
    for (name, f) in &work {
        let (median, lo, hi) = paired(f.as_ref(), pairs);
        println!("  {name:14} {median:.4} [{lo:.4} {hi:.4}]");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
