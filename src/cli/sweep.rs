//! `flapwing sweep`: a grid of cases in parallel (thesis §3.2), one CSV row per case, a run
//! summary, optional contour maps; `--shard K/N` for job arrays, joined by `flapwing merge`.

use super::protocol::ProtocolArgs;
use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::analysis::{Pattern, RunOptions};
use flapwing::model::WingParameters;
use flapwing::study::grid::{Grid, Shard, parse_axis};
use flapwing::study::regions;
use flapwing::study::sweep::{self, SweepRow};
use flapwing::study::table;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

#[derive(ClapArgs, Debug)]
pub struct Args {
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// k̂φ values: FROM:TO:STEP, a comma list, or one value [default: 33.92].
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    k_phi: Option<String>,
    /// k̂θ values [default: 30:2010:20].
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    k_theta: Option<String>,
    /// k̂ψ values [default: 2:20:2].
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    k_psi: Option<String>,
    /// M̂max values [default: 21].
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    m_max: Option<String>,
    /// Run only the K-th of N interleaved slices of the grid (1-based), e.g. 3/8.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Output CSV file.
    #[arg(long, short, value_name = "FILE", default_value = "sweep.csv")]
    out: PathBuf,
    /// Draw contour maps (L, PL, amplitudes) and the region map into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the run summary as JSON.
    #[arg(long)]
    json: bool,
}

/// The grid, the base parameters and the protocol from the flags.
pub fn resolve(args: &Args) -> Result<(Grid, WingParameters, RunOptions)> {
    let (params, run) = args.protocol.resolve_with(|_| {})?;
    let thesis = Grid::thesis_3_2();
    let axis = |name, spec: &Option<String>, default: Vec<f64>| -> Result<Vec<f64>> {
        Ok(match spec {
            Some(s) => parse_axis(name, s)?,
            None => default,
        })
    };
    let grid = Grid {
        k_phi: axis("k_phi", &args.k_phi, thesis.k_phi.clone())?,
        k_theta: axis("k_theta", &args.k_theta, thesis.k_theta.clone())?,
        k_psi: axis("k_psi", &args.k_psi, thesis.k_psi.clone())?,
        m_max: axis("m_max", &args.m_max, thesis.m_max.clone())?,
    };
    Ok((grid, params, run))
}

pub fn run(args: Args) -> Result<()> {
    let (grid, params, opts) = resolve(&args)?;
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    if args.plot.is_some() && grid.swept_axes().len() != 2 {
        bail!(
            "--plot needs exactly two swept axes (got {})",
            grid.swept_axes().len()
        );
    }
    if args.plot.is_some() && shard != Shard::ALL {
        bail!("--plot needs the whole grid: use `flapwing merge --plot DIR` on the shards");
    }
    // Fail on an unwritable output before spending minutes computing.
    let mut out = std::fs::File::create(&args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let n = shard.indices(grid.len()).count();
    let bar = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} cases  {per_sec}  ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = args.threads {
            b = b.num_threads(t);
        }
        b.build().context("cannot start worker threads")?
    };
    let start = Instant::now();
    let rows = pool.install(|| sweep::run(&params, &opts, &grid, shard, &|| bar.inc(1)));
    let elapsed = start.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let header = table::header();
    let mut text = header.join(",");
    text.push('\n');
    for r in &rows {
        text.push_str(&table::format_row(&header, r));
        text.push('\n');
    }
    out.write_all(text.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;

    let summary = RunReport::of(&rows, elapsed, grid.len(), shard);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", summary.render(&args.out.display().to_string()));
    }
    if let Some(dir) = &args.plot {
        let cells: Vec<super::sweep_plots::Cell> = rows.iter().map(Into::into).collect();
        let files = super::sweep_plots::draw(dir, &cells)?;
        if !args.json {
            println!("  figures: {} files in {}", files.len(), dir.display());
        }
    }
    Ok(())
}

/// What a sweep did, for the terminal and for JSON.
#[derive(Debug, serde::Serialize)]
pub struct RunReport {
    pub cases: usize,
    pub grid_cases: usize,
    pub shard: String,
    pub wall_s: f64,
    pub cases_per_s: f64,
    pub completed: usize,
    pub stalled: usize,
    pub diverged: usize,
    pub errors: usize,
    pub outside_physical_range: usize,
    pub oval: usize,
    pub figure_of_eight: usize,
    pub erratic: usize,
    pub lifting: usize,
    pub region_cells: usize,
    pub region_agreeing: usize,
    pub best_power_loading: Option<(f64, flapwing::model::Coefficients, f64)>,
    pub total_steps: u64,
}

impl RunReport {
    pub fn of(rows: &[SweepRow], wall_s: f64, grid_cases: usize, shard: Shard) -> Self {
        let mut r = RunReport {
            cases: rows.len(),
            grid_cases,
            shard: format!("{}/{}", shard.k, shard.n),
            wall_s,
            cases_per_s: rows.len() as f64 / wall_s.max(1e-9),
            completed: 0,
            stalled: 0,
            diverged: 0,
            errors: 0,
            outside_physical_range: 0,
            oval: 0,
            figure_of_eight: 0,
            erratic: 0,
            lifting: 0,
            region_cells: 0,
            region_agreeing: 0,
            best_power_loading: None,
            total_steps: 0,
        };
        for row in rows {
            let Ok(s) = &row.result else {
                r.errors += 1;
                continue;
            };
            match s.outcome.name() {
                "completed" => r.completed += 1,
                "stalled" => r.stalled += 1,
                _ => r.diverged += 1,
            }
            r.outside_physical_range += usize::from(!s.within_physical_range);
            match s.pattern {
                Pattern::Oval => r.oval += 1,
                Pattern::FigureOfEight => r.figure_of_eight += 1,
                Pattern::Erratic => r.erratic += 1,
            }
            r.total_steps += s.solver.steps;
            if s.lift_to_weight >= 1.0 {
                r.lifting += 1;
                let better = r
                    .best_power_loading
                    .is_none_or(|(pl, _, _)| s.power_loading_s_per_m > pl);
                if better && s.power_loading_s_per_m.is_finite() {
                    r.best_power_loading =
                        Some((s.power_loading_s_per_m, row.coefficients, s.lift_to_weight));
                }
            }
            let c = row.coefficients;
            if let Some(reg) = regions::thesis_region(c.k_theta, c.k_psi) {
                r.region_cells += 1;
                r.region_agreeing += usize::from(regions::check(reg, s).agrees);
            }
        }
        r
    }

    pub fn render(&self, out: &str) -> String {
        let mut s = format!(
            "sweep: {} cases (shard {} of a {}-case grid) in {:.2} s, {:.0} cases/s -> {out}\n",
            self.cases, self.shard, self.grid_cases, self.wall_s, self.cases_per_s
        );
        s += &format!(
            "  outcome   {} completed, {} stalled, {} diverged, {} errors; {} outside |angle| <= 90 deg\n",
            self.completed, self.stalled, self.diverged, self.errors, self.outside_physical_range
        );
        s += &format!(
            "  pattern   {} figure-of-eight, {} oval, {} erratic; {} cases lift the insect (L >= 1)\n",
            self.figure_of_eight, self.oval, self.erratic, self.lifting
        );
        if self.region_cells > 0 {
            s += &format!(
                "  regions   {} of {} cells in the thesis's four regions behave as §3.2 describes\n",
                self.region_agreeing, self.region_cells
            );
        }
        if let Some((pl, c, l)) = self.best_power_loading {
            s += &format!(
                "  best PL with L >= 1: {pl:.4} s/m (L {l:.3}) at k_phi {} k_theta {} k_psi {} m_max {}\n",
                c.k_phi, c.k_theta, c.k_psi, c.m_max
            );
        }
        s
    }
}
