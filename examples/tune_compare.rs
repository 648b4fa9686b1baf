//! Cold-start tuning methods compared at the paper's budget, and the measurements of why the
//! paper's PSO fails from a cold start (docs/TUNING.md, "Cold start").
//!
//! ```text
//! cargo run --release --example tune_compare -- --diagnose            # why the paper's box fails
//! cargo run --release --example tune_compare -- --methods paper,cmaes --seeds 0,1,2 --threads 2
//! cargo run --release --example tune_compare -- --methods auto --rotor-check
//! ```
//!
//! The table is printed as Markdown; every run is also appended as one JSON line to `--out`
//! (default `tuned/compare.jsonl`) as soon as it ends, so a long comparison can be resumed.

use clap::Parser;
use quadsmc_controllers::tuning::{
    tune_with, ActuatorDemand, Outcome, TuneMethod, TuningProblem, TuningResult,
};
use quadsmc_controllers::{LawKind, SmcGains};
use quadsmc_env::{ActuatorMode, BackendKind, Scenario};
use rand::{RngExt, SeedableRng};
use std::io::Write;
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(about = "Compare tuning methods from a cold start at the paper's budget")]
struct Args {
    /// Controllers, comma-separated.
    #[arg(long, default_value = "smc,s-smc,ssf-smc,msmc")]
    controllers: String,
    /// Methods, comma-separated (paper, auto, log-pso, feasible-pso, staged, restarts, cmaes).
    #[arg(
        long,
        default_value = "paper,log-pso,feasible-pso,staged,restarts,cmaes"
    )]
    methods: String,
    /// Seeds, comma-separated.
    #[arg(long, default_value = "0,1,2")]
    seeds: String,
    #[arg(long, default_value_t = 200)]
    particles: usize,
    #[arg(long, default_value_t = 50)]
    iterations: usize,
    #[arg(long, default_value = "hover")]
    scenario: String,
    #[arg(long, default_value = "analytic")]
    backend: String,
    /// wrench (ideal U1..U4, the paper's) or rotor_speeds (rotors clamped to omega_max).
    #[arg(long, default_value = "wrench")]
    actuator: String,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Measure the cold-start landscape instead of tuning.
    #[arg(long)]
    diagnose: bool,
    /// Random draws per measurement in --diagnose.
    #[arg(long, default_value_t = 1000)]
    draws: usize,
    /// Fly each run's gains on the eight paper scenarios with rotor actuation.
    #[arg(long)]
    rotor_check: bool,
    #[arg(long, default_value = "tuned/compare.jsonl")]
    out: PathBuf,
}

fn list(s: &str) -> Vec<String> {
    s.split(',')
        .map(|x| x.trim().to_string())
        .filter(|x| !x.is_empty())
        .collect()
}

fn main() {
    if let Err(e) = run(Args::parse()) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let backend: BackendKind = args.backend.parse()?;
    let actuator: ActuatorMode = args.actuator.parse()?;
    let scenario = Scenario::load(&args.scenario)?;
    let laws: Vec<LawKind> = list(&args.controllers)
        .iter()
        .map(|c| c.parse())
        .collect::<Result<_, _>>()?;
    let methods: Vec<TuneMethod> = list(&args.methods)
        .iter()
        .map(|m| m.parse())
        .collect::<Result<_, _>>()?;
    let seeds: Vec<u64> = list(&args.seeds)
        .iter()
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    if args.diagnose {
        for &law in &laws {
            let problem = TuningProblem::paper(law, scenario.clone(), backend);
            pool.install(|| diagnose(&problem, args.draws));
        }
        return Ok(());
    }
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&args.out)?;
    println!("| controller | method | Table 2 CF1 | best CF1 (seeds) | median | flights to 2x Table 2 | wall s |");
    println!("|---|---|---|---|---|---|---|");
    for &law in &laws {
        let mut problem = TuningProblem::paper(law, scenario.clone(), backend);
        problem.sim.actuator.mode = actuator;
        let reference = problem.evaluate_gains(&SmcGains::paper(law)).cost;
        for &method in &methods {
            let mut rows = Vec::new();
            for &seed in &seeds {
                let mut pso = problem.pso_config(seed);
                pso.particles = args.particles;
                pso.iterations = args.iterations;
                let r = pool.install(|| tune_with(&problem, &pso, method, &mut ()))?;
                let reach = r
                    .pso
                    .history
                    .iter()
                    .find(|h| h.best_cost <= 2.0 * reference)
                    .map(|h| h.evaluations);
                let line = record(
                    &problem,
                    law,
                    method,
                    seed,
                    reference,
                    reach,
                    &r,
                    args.rotor_check,
                )?;
                writeln!(log, "{line}")?;
                log.flush()?;
                rows.push((r.best_cost, reach, r.pso.wall_time_s));
            }
            let mut costs: Vec<f64> = rows.iter().map(|r| r.0).collect();
            let shown: Vec<String> = costs.iter().map(|c| format!("{c:.3}")).collect();
            costs.sort_by(f64::total_cmp);
            let median = costs[costs.len() / 2];
            let reach: Vec<String> = rows
                .iter()
                .map(|r| r.1.map_or("never".to_string(), |e| e.to_string()))
                .collect();
            let wall: Vec<String> = rows.iter().map(|r| format!("{:.0}", r.2)).collect();
            println!(
                "| {} | {} | {:.3} | {} | {:.3} | {} | {} |",
                law.controller_name(),
                method,
                reference,
                shown.join(" / "),
                median,
                reach.join(" / "),
                wall.join(" / ")
            );
        }
    }
    Ok(())
}

/// One run as a JSON line: costs, gains, actuator demand, the per-iteration share of failed
/// flights and, with `rotor_check`, the eight paper scenarios flown with rotor actuation.
#[allow(clippy::too_many_arguments)]
fn record(
    problem: &TuningProblem,
    law: LawKind,
    method: TuneMethod,
    seed: u64,
    reference: f64,
    reach: Option<usize>,
    r: &TuningResult,
    rotor_check: bool,
) -> Result<String, Box<dyn std::error::Error>> {
    let demand = ActuatorDemand::of_gains(problem, &r.gains)?;
    let mut scenarios = Vec::new();
    if rotor_check {
        for name in Scenario::PRESETS {
            let s = Scenario::preset(name)?;
            let mut p = TuningProblem::paper(law, s, problem.sim.plant.backend);
            p.sim.actuator.mode = ActuatorMode::RotorSpeeds;
            let e = p.evaluate_gains(&r.gains);
            let d = ActuatorDemand::of_gains(&p, &r.gains)?;
            let (flies, time) = match &e.outcome {
                Outcome::Finished { .. } => (true, p.scenario.duration),
                Outcome::Diverged { time, .. } => (false, *time),
                Outcome::Infeasible { .. } => (false, 0.0),
            };
            scenarios.push(serde_json::json!({
                "scenario": name, "flies": flies, "time": time, "cost": e.cost,
                "cost_name": p.cost.to_string(), "demand": d,
            }));
        }
    }
    let failed: Vec<usize> = r.pso.history.iter().map(|h| h.failed).collect();
    Ok(serde_json::json!({
        "controller": law.controller_name(),
        "method": method.name(),
        "actuator": problem.sim.actuator.mode,
        "seed": seed,
        "reference_cf1": reference,
        "best_cost": r.best_cost,
        "flights_to_2x": reach,
        "evaluations": r.pso.evaluations,
        "wall_time_s": r.pso.wall_time_s,
        "threads": r.threads,
        "failed_per_batch": failed,
        "gains": r.gains,
        "demand": demand,
        "rotor_scenarios": scenarios,
    })
    .to_string())
}

/// Prints the measurements of docs/TUNING.md "Why the paper's PSO fails from a cold start".
fn diagnose(problem: &TuningProblem, draws: usize) {
    let law = problem.space.law();
    let n = problem.dims();
    let paper = problem
        .space
        .position(&SmcGains::paper(law))
        .expect("same law");
    let names = problem.space.names();
    let attitude: Vec<bool> = names
        .iter()
        .map(|s| ["phi", "theta", "psi"].iter().any(|c| s.ends_with(c)))
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let uniform = |rng: &mut rand_chacha::ChaCha8Rng| -> f64 { rng.random::<f64>() * 500.0 };
    let log_uniform = |rng: &mut rand_chacha::ChaCha8Rng| -> f64 {
        (1e-5f64.ln() + rng.random::<f64>() * (500.0f64.ln() - 1e-5f64.ln())).exp()
    };
    type Draw<'a> = &'a dyn Fn(&mut rand_chacha::ChaCha8Rng) -> f64;
    let cases: [(&str, Draw, Option<bool>); 4] = [
        ("uniform [0,500], all gains", &uniform, None),
        ("log-uniform [1e-5,500], all gains", &log_uniform, None),
        (
            "uniform attitude gains, position at Table 2",
            &uniform,
            Some(true),
        ),
        (
            "uniform position gains, attitude at Table 2",
            &uniform,
            Some(false),
        ),
    ];
    println!(
        "## {} ({} gains), {} draws each",
        law.controller_name(),
        n,
        draws
    );
    for (label, draw, only) in cases {
        let xs: Vec<Vec<f64>> = (0..draws)
            .map(|_| {
                (0..n)
                    .map(|d| match only {
                        Some(att) if attitude[d] != att => paper[d],
                        _ => draw(&mut rng),
                    })
                    .collect()
            })
            .collect();
        use rayon::prelude::*;
        let evals: Vec<_> = xs.par_iter().map(|x| problem.evaluate(x)).collect();
        let mut times: Vec<f64> = evals
            .iter()
            .filter_map(|e| match e.outcome {
                Outcome::Diverged { time, .. } => Some(time),
                _ => None,
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let finished: Vec<f64> = evals
            .iter()
            .filter_map(|e| match e.outcome {
                Outcome::Finished { raw_cost } => Some(raw_cost),
                _ => None,
            })
            .collect();
        let q = |p: f64| {
            if times.is_empty() {
                f64::NAN
            } else {
                times[((times.len() - 1) as f64 * p) as usize]
            }
        };
        let best = finished.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{label}: {} of {draws} finish ({:.2} %), best finished CF1 {best:.3}; diverged at t = {:.3} / {:.3} / {:.3} / {:.3} s (10/50/90/max %)",
            finished.len(),
            100.0 * finished.len() as f64 / draws as f64,
            q(0.1),
            q(0.5),
            q(0.9),
            q(1.0)
        );
    }
    // One-dimensional slices through Table 2: which values of each gain fly.
    let grid: Vec<f64> = (0..=40)
        .map(|i| (1e-5f64.ln() + i as f64 / 40.0 * (500.0f64.ln() - 1e-5f64.ln())).exp())
        .collect();
    let mut p_uniform = 1.0;
    let mut p_log = 1.0;
    for d in 0..n {
        let ok: Vec<f64> = grid
            .iter()
            .copied()
            .filter(|&v| {
                let mut x = paper.clone();
                x[d] = v;
                !problem.evaluate(&x).failed()
            })
            .collect();
        let (lo, hi) = (
            ok.first().copied().unwrap_or(f64::NAN),
            ok.last().copied().unwrap_or(f64::NAN),
        );
        let share_u = if ok.is_empty() {
            0.0
        } else {
            ((hi.min(500.0) - lo) / 500.0).max(0.0)
        };
        let share_l = ok.len() as f64 / grid.len() as f64;
        p_uniform *= share_u;
        p_log *= share_l;
        println!(
            "  {:<12} flies for {:.3e} .. {:.3e} ({} of 41 log-grid points), Table 2 {:.4}; uniform share {:.3}, log share {:.3}",
            names[d],
            lo,
            hi,
            ok.len(),
            paper[d],
            share_u,
            share_l
        );
    }
    println!(
        "  product of the 1-D flyable shares (independence assumed): uniform {p_uniform:.2e}, log {p_log:.2e}"
    );
}
