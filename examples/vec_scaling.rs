//! Vector-env throughput by workload, N, substeps and threads:
//! `cargo run --release --example vec_scaling -- --num-envs 1,16,256,1024,4096`.
//!
//! Two workloads, both on the rapier backend by default:
//! * `flight`: every vehicle in the air at 2 m under hover thrust with the paper's disturbance
//!   on x, y, z (what `--example bench` measures);
//! * `ground`: what RL training starts with: the paper's hover scenario from its start on the
//!   ground, uniform random actions in [-1, 1] (rotor speeds), same-step auto-reset at every
//!   episode end.
//!
//! Prints one JSON object per line: workload, backend, N, substeps, threads, physics steps/s
//! (median of `--repeats`), the per-env memory of the vector env (RSS growth over building
//! it) and the episodes that ended. `python/quadsmc/scaling_plot.py` plots a file of them.

use clap::Parser;
use quadsmc::env::{BackendKind, Disturbance, EnvConfig, QuadEnv, Scenario, VecEnv};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

#[derive(Parser)]
#[command(about = "Vector-env physics steps per second by workload, N, substeps and threads")]
struct Args {
    /// `flight`, `ground` or both, comma separated.
    #[arg(long, default_value = "flight,ground")]
    workloads: String,
    /// Env counts, comma separated.
    #[arg(long, default_value = "1,4,16,64,256,1024,4096")]
    num_envs: String,
    /// Physics substeps per env step, comma separated.
    #[arg(long, default_value = "1,10")]
    substeps: String,
    /// Thread counts, comma separated.
    #[arg(long, default_value = "1,2")]
    threads: String,
    /// `rapier` or `analytic`.
    #[arg(long, default_value = "rapier")]
    backend: String,
    /// Approximate physics steps per measurement.
    #[arg(long, default_value_t = 1_000_000)]
    steps: u64,
    /// Envs per rapier world (the vector env's chunk stepped by one thread), comma separated;
    /// 0: the vector env's default for N.
    #[arg(long, default_value = "0")]
    world_size: String,
    /// Repeats per case (median kept).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
}

fn list<T: std::str::FromStr>(s: &str, what: &str) -> Result<Vec<T>, String> {
    s.split(',')
        .map(|x| {
            x.trim()
                .parse()
                .map_err(|_| format!("--{what}: cannot read {x:?}"))
        })
        .collect()
}

fn scenario(workload: &str) -> Result<Scenario, Box<dyn std::error::Error>> {
    let mut s = Scenario::preset("hover")?;
    match workload {
        "flight" => {
            s.name = "flight".into();
            s.initial_position = [0.0, 0.0, 2.0];
            s.disturbance = Some(Disturbance {
                amplitude: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                ..Disturbance::paper()
            });
        }
        "ground" => {}
        other => return Err(format!("unknown workload {other:?} (flight, ground)").into()),
    }
    Ok(s)
}

/// Actions for every env and step of one measurement: hover for `flight`, a block of uniform
/// random actions for `ground` (drawn before timing, cycled).
fn actions(workload: &str, hover: [f64; 4], n: usize) -> Vec<Vec<f32>> {
    if workload == "flight" {
        return vec![(0..n).flat_map(|_| hover.map(|x| x as f32)).collect()];
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let blocks = (4096 / n).clamp(1, 64);
    (0..blocks)
        .map(|_| {
            (0..n * 4)
                .map(|_| rng.random_range(-1.0f32..=1.0))
                .collect()
        })
        .collect()
}

/// CPU time of this process (user + system), s, from `/proc/self/stat` (0 where absent): on a
/// shared machine, physics steps per CPU second measure the cost of a step regardless of how
/// much of the wall clock the scheduler gave us.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the command name (which is in parentheses): utime is the 14th field overall.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    // rest starts at field 3 (state, not numeric, filtered out): utime = f[10], stime = f[11].
    if f.len() > 12 {
        (f[10] + f[11]) / 100.0
    } else {
        0.0
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let backend: BackendKind = args.backend.parse()?;
    let num_envs: Vec<usize> = list(&args.num_envs, "num-envs")?;
    let substeps: Vec<usize> = list(&args.substeps, "substeps")?;
    let threads: Vec<usize> = list(&args.threads, "threads")?;
    let world_sizes: Vec<usize> = list(&args.world_size, "world-size")?;
    for workload in args.workloads.split(',') {
        let scen = scenario(workload)?;
        for &k in &substeps {
            let mut config = EnvConfig::new(scen.clone());
            config.sim.plant.backend = backend;
            config.substeps = k;
            let hover = QuadEnv::new(config.clone())?.hover_action();
            for &n in &num_envs {
                for (&t, &ws) in threads
                    .iter()
                    .flat_map(|t| world_sizes.iter().map(move |w| (t, w)))
                {
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build()?;
                    let before = quadsmc::memory_mib();
                    let mut venv = VecEnv::new(config.clone(), n, None)?;
                    if ws > 0 {
                        venv = venv.with_world_size(ws)?;
                    }
                    let ws = venv.world_size();
                    venv.reset(Some(0));
                    let acts = actions(workload, hover, n);
                    let per_env = match (before, quadsmc::memory_mib()) {
                        (Some((a, _)), Some((b, _))) => Some((b - a) * 1024.0 / n as f64),
                        _ => None,
                    };
                    let iters = (args.steps / (n as u64 * k as u64)).max(3);
                    let mut rates = Vec::new();
                    let mut cpu_rates = Vec::new();
                    let mut episodes = 0usize;
                    for _ in 0..args.repeats.max(1) {
                        let cpu0 = cpu_seconds();
                        let (r, e) = pool.install(|| {
                            let start = Instant::now();
                            let mut ended = 0;
                            for i in 0..iters as usize {
                                venv.step(&acts[i % acts.len()]).expect("valid actions");
                                ended += venv
                                    .terminated()
                                    .iter()
                                    .zip(venv.truncated())
                                    .filter(|(a, b)| **a || **b)
                                    .count();
                            }
                            let secs = start.elapsed().as_secs_f64();
                            ((iters * n as u64 * k as u64) as f64 / secs, ended)
                        });
                        let cpu = cpu_seconds() - cpu0;
                        let total = (iters * n as u64 * k as u64) as f64;
                        cpu_rates.push(if cpu > 0.0 { total / cpu } else { f64::NAN });
                        rates.push(r);
                        episodes += e;
                    }
                    rates.sort_by(f64::total_cmp);
                    let median = rates[rates.len() / 2];
                    cpu_rates.sort_by(f64::total_cmp);
                    let cpu_median = cpu_rates[cpu_rates.len() / 2];
                    println!(
                        "{}",
                        serde_json::json!({
                            "workload": workload, "backend": backend.name(), "num_envs": n,
                            "substeps": k, "threads": t, "world_size": ws, "physics_steps_per_s": median,
                            "physics_steps_per_cpu_s": cpu_median,
                            "samples": rates, "kib_per_env": per_env, "episodes": episodes,
                        })
                    );
                }
            }
        }
    }
    Ok(())
}
