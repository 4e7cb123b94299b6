//! `flapwing bench`: times one case in-process (the whole protocol and analysis, the
//! integration alone, one derivative evaluation) and reports the solver's work. The clock lives
//! here, at the edge; the library stays pure.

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

pub fn run(args: Args) -> Result<()> {
    let (params, opts) = simulate::resolve(&args.case)?;
    let model = WingModel::new(params)?;
    let runs = args.runs.max(1);
    let time = |f: &dyn Fn()| {
        let t = Instant::now();
        f();
        t.elapsed().as_secs_f64()
    };
    // Warm-up, and the work counters.
    let (summary, traj) = analysis::simulate(&model, &opts);
    let full: Vec<f64> = (0..runs)
        .map(|_| time(&|| drop(black_box(analysis::simulate(&model, &opts)))))
        .collect();
    let integ: Vec<f64> = (0..runs)
        .map(|_| time(&|| drop(black_box(protocol::run(&model, &opts)))))
        .collect();
    let anal: Vec<f64> = (0..runs)
        .map(|_| time(&|| drop(black_box(analysis::summary::analyse(&model, &traj, &opts)))))
        .collect();
    let y = traj
        .samples
        .get(traj.samples.len() / 3)
        .map_or_else(|| model.rest_state(), |s| s.1);
    let n_eval = 200_000;
    let per_eval: Vec<f64> = (0..5)
        .map(|_| {
            time(&|| {
                let mut dy = [0.0; 6];
                for i in 0..n_eval {
                    model.rhs(black_box(35.0 + i as f64 * 1e-6), black_box(&y), &mut dy);
                    black_box(&dy);
                }
            }) / n_eval as f64
        })
        .collect();
    let (t_full, t_int, t_anal, t_eval) =
        (median(full), median(integ), median(anal), median(per_eval));
    let st = traj.stats;
    if args.json {
        let v = json!({
            "coefficients": model.coefficients(),
            "rtol": opts.rtol,
            "beats": opts.beats,
            "runs": runs,
            "simulate_s": t_full,
            "integrate_s": t_int,
            "analyse_s": t_anal,
            "steps": st.accepted,
            "rejected": st.rejected,
            "evaluations": st.evaluations,
            "switches": st.switches,
            "slides": st.slides,
            "rhs_eval_s": t_eval,
            "integrate_per_eval_s": t_int / st.evaluations as f64,
            "lift_to_weight": summary.lift_to_weight,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        let c = model.coefficients();
        println!(
            "case k_phi {} k_theta {} k_psi {} m_max {}, {} beats at rtol {:e}, median of {runs} runs",
            c.k_phi, c.k_theta, c.k_psi, c.m_max, opts.beats, opts.rtol
        );
        println!(
            "  simulate (integration + analysis)  {:8.3} ms",
            t_full * 1e3
        );
        println!(
            "  integration alone                  {:8.3} ms",
            t_int * 1e3
        );
        println!(
            "  analysis alone                     {:8.3} ms",
            t_anal * 1e3
        );
        println!(
            "  solver work                        {} steps, {} rejected, {} evaluations",
            st.accepted, st.rejected, st.evaluations
        );
        println!(
            "  lift switches located              {} ({} sliding)",
            st.switches, st.slides
        );
        println!(
            "  one derivative evaluation          {:8.1} ns",
            t_eval * 1e9
        );
        println!(
            "  integration per evaluation         {:8.1} ns",
            t_int / st.evaluations as f64 * 1e9
        );
    }
    Ok(())
}
