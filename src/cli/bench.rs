//! `flapwing bench`: times one case in-process (the whole protocol and analysis, the
//! integration alone, the analysis alone, one derivative evaluation), on the wall clock and in
//! the thread's CPU time, and reports the solver's work. The clock lives here, at the edge; the
//! library stays pure.

use super::simulate;
use anyhow::Result;
use clap::Args as ClapArgs;
use flapwing::analysis::{self, protocol};
use flapwing::model::WingModel;
use flapwing::solver::OdeSystem;
use serde_json::json;
use std::hint::black_box;
use std::time::Instant;

#[derive(ClapArgs, Debug)]
pub struct Args {
    #[command(flatten)]
    case: simulate::CaseArgs,
    /// Timed repetitions of the case (the median is reported).
    #[arg(long, default_value_t = 21)]
    runs: usize,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// This thread's CPU time, s: unlike the wall clock, it does not count the time the thread
/// waits for a core on a loaded machine.
fn thread_cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes only into `ts`, a valid timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Medians of a repeated measurement: (wall, CPU) seconds.
fn timed(runs: usize, f: &dyn Fn()) -> (f64, f64) {
    let (mut wall, mut cpu) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
    for _ in 0..runs {
        let (t, c) = (Instant::now(), thread_cpu());
        f();
        cpu.push(thread_cpu() - c);
        wall.push(t.elapsed().as_secs_f64());
    }
    (median(wall), median(cpu))
}

pub fn run(args: Args) -> Result<()> {
    let (params, opts) = simulate::resolve(&args.case)?;
    let model = WingModel::new(params)?;
    let runs = args.runs.max(1);
    // Warm-up, and the work counters.
    let (summary, traj) = analysis::simulate(&model, &opts);
    let full = timed(runs, &|| drop(black_box(analysis::simulate(&model, &opts))));
    let integ = timed(runs, &|| drop(black_box(protocol::run(&model, &opts))));
    let anal = timed(runs, &|| {
        drop(black_box(analysis::summary::analyse(&model, &traj, &opts)))
    });
    let y = traj
        .samples
        .get(traj.samples.len() / 3)
        .map_or_else(|| model.rest_state(), |s| s.1);
    let n_eval = 200_000;
    let per_eval = timed(5, &|| {
        let mut dy = [0.0; 6];
        for i in 0..n_eval {
            model.rhs(black_box(35.0 + i as f64 * 1e-6), black_box(&y), &mut dy);
            black_box(&dy);
        }
    });
    let per_eval = (per_eval.0 / n_eval as f64, per_eval.1 / n_eval as f64);
    let st = traj.stats;
    let evals = st.evaluations as f64;
    if args.json {
        let v = json!({
            "coefficients": model.coefficients(),
            "rtol": opts.rtol,
            "beats": opts.beats,
            "runs": runs,
            "simulate_s": full.0,
            "integrate_s": integ.0,
            "analyse_s": anal.0,
            "simulate_cpu_s": full.1,
            "integrate_cpu_s": integ.1,
            "analyse_cpu_s": anal.1,
            "steps": st.accepted,
            "rejected": st.rejected,
            "evaluations": st.evaluations,
            "repeated_beats": traj.repeated_beats,
            "switches": st.switches,
            "slides": st.slides,
            "rhs_eval_s": per_eval.0,
            "rhs_eval_cpu_s": per_eval.1,
            "integrate_per_eval_s": integ.0 / evals,
            "integrate_per_eval_cpu_s": integ.1 / evals,
            "lift_to_weight": summary.lift_to_weight,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        let c = model.coefficients();
        println!(
            "case k_phi {} k_theta {} k_psi {} m_max {}, {} beats at rtol {:e}, median of {runs} runs",
            c.k_phi, c.k_theta, c.k_psi, c.m_max, opts.beats, opts.rtol
        );
        println!("                                         wall         CPU");
        let row = |name: &str, (w, c): (f64, f64), unit: f64, label: &str| {
            println!(
                "  {name:<34} {:8.3} {label} {:8.3} {label}",
                w * unit,
                c * unit
            );
        };
        row("simulate (integration + analysis)", full, 1e3, "ms");
        row("integration alone", integ, 1e3, "ms");
        row("analysis alone", anal, 1e3, "ms");
        row("one derivative evaluation", per_eval, 1e9, "ns");
        row(
            "integration per evaluation",
            (integ.0 / evals, integ.1 / evals),
            1e9,
            "ns",
        );
        println!(
            "  solver work                        {} steps, {} rejected, {} evaluations",
            st.accepted, st.rejected, st.evaluations
        );
        println!(
            "  wingbeats repeated                 {} of {} (settled motion, not integrated)",
            traj.repeated_beats, opts.beats
        );
        println!(
            "  lift switches located              {} ({} sliding)",
            st.switches, st.slides
        );
    }
    Ok(())
}
