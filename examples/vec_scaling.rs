//! Vector-env throughput by workload, N, substeps and threads:
//! `cargo run --release --example vec_scaling -- --num-envs 1,16,256,1024,4096`.
//!
//! Two workloads ([`quadsmc::env::bench::Workload`]), both on the rapier backend by default:
//! * `flight`: every vehicle in the air at 2 m under hover thrust with the paper's disturbance
//!   on x, y, z (what `--example bench` measures by default);
//! * `ground`: what RL training starts with: the paper's hover scenario from its start on the
//!   ground, uniform random actions in [-1, 1] (rotor speeds), same-step auto-reset at every
//!   episode end.
//!
//! Every case is one run of the harness `--example bench` and `quadsmc bench` drive
//! (`quadsmc_env::bench`): the vector env is built and stepped in a pool of the case's threads.
//! Prints one JSON object per line: workload, backend, N, substeps, threads, world size,
//! physics steps/s and per CPU second (medians of `--repeats`), the samples, the per-env
//! memory of the vector env (RSS growth over building it) and the episodes that ended.
//! `python -m quadsmc.perf.scaling` plots a file of them.

use clap::Parser;
use quadsmc::env::bench::{self, Case, Layer, Workload};
use quadsmc::env::BackendKind;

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
    /// 0: the vector env's default for N and the thread count.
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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let backend: BackendKind = args.backend.parse()?;
    let num_envs: Vec<usize> = list(&args.num_envs, "num-envs")?;
    let substeps: Vec<usize> = list(&args.substeps, "substeps")?;
    let threads: Vec<usize> = list(&args.threads, "threads")?;
    let world_sizes: Vec<usize> = list(&args.world_size, "world-size")?;
    for name in args.workloads.split(',') {
        if !matches!(name, "flight" | "ground") {
            return Err(format!("unknown workload {name:?} (flight, ground)").into());
        }
        let workload = Workload::named(name)?;
        for &k in &substeps {
            for &n in &num_envs {
                for &t in &threads {
                    for &ws in &world_sizes {
                        let case = Case {
                            backend,
                            substeps: k,
                            num_envs: n,
                            threads: Some(t),
                            world_size: (ws > 0).then_some(ws),
                            physics_steps: args.steps,
                            repeats: args.repeats,
                            ..Case::new(Layer::Vector, workload.clone())
                        };
                        let r = bench::run(&case)?;
                        println!(
                            "{}",
                            serde_json::json!({
                                "workload": name, "backend": backend.name(), "num_envs": n,
                                "substeps": k, "threads": r.threads, "world_size": r.world_size,
                                "physics_steps_per_s": r.physics_steps_per_s(),
                                "physics_steps_per_cpu_s": r.physics_steps_per_cpu_s(),
                                "samples": r.physics_rates(), "kib_per_env": r.kib_per_env,
                                "episodes": r.episodes,
                            })
                        );
                    }
                }
            }
        }
    }
    Ok(())
}
