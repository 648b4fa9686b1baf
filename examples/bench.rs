//! Physics throughput of the simulator: `cargo run --release --example bench`.
//!
//! Prints physics steps per second (and per CPU second of the process) for each backend
//! through the simulator core, the single environment (1 and 10 physics substeps per env step)
//! and the vector environment (N = 1, 64, 1024; on one thread and on all cores), and the memory
//! of 1024 environments. Every row is one [`quadsmc::env::bench::Case`] of the harness that
//! `--example vec_scaling` and `quadsmc bench` drive too.
//!
//! The default workload (`--scenario flight`) is the vehicle in the air at 2 m under hover
//! thrust and the paper's `sin(0.5 t)` disturbance on x, y, z only (it drifts but stays level,
//! so the run measures flight, not a tumble). `--scenario ground` is `QuadSMC-v0`'s workload:
//! from the ground with random actions (rapier's contact solver runs: about 2× slower; the
//! simulator-core row is then skipped). Any preset or file works too (with the hover action).

use clap::Parser;
use quadsmc::env::bench::{self, format_rate, Actions, Case, Layer, Workload};
use quadsmc::env::BackendKind;

#[derive(Parser)]
#[command(about = "Physics steps per second of the quadsmc simulator")]
struct Args {
    /// Approximate physics steps per measurement.
    #[arg(long, default_value_t = 2_000_000)]
    steps: u64,
    /// `flight`, `ground`, or a scenario (a preset name or a file).
    #[arg(long, default_value = "flight")]
    scenario: String,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let workload = Workload::named(&args.scenario)?;
    let threads = rayon::current_num_threads();
    println!(
        "quadsmc bench: workload {}, {} rayon threads, physics dt 1 ms",
        workload.name, threads
    );
    println!("(physics steps per second; an env step with 10 substeps counts 10)\n");
    println!("| backend | what | substeps | N | threads | physics steps/s | per CPU s |");
    println!("|---|---|---|---|---|---|---|");
    let mut mem_line = String::new();
    for backend in [BackendKind::Rapier, BackendKind::Analytic] {
        let scale = if backend == BackendKind::Analytic {
            4
        } else {
            1
        };
        let b = backend.name();
        let case = |layer: Layer, substeps: usize, num_envs: usize, threads: usize| Case {
            backend,
            substeps,
            num_envs,
            threads: Some(threads),
            physics_steps: args.steps * scale,
            ..Case::new(layer, workload.clone())
        };
        let row = |what: &str, r: &bench::Report, extra: &str| {
            println!(
                "| {b} | {what} | {} | {} | {} | {}{extra} | {} |",
                r.case.substeps,
                r.case.num_envs,
                r.threads,
                format_rate(r.physics_steps_per_s()),
                format_rate(r.physics_steps_per_cpu_s())
            );
        };
        if workload.actions == Actions::Hover {
            let r = bench::run(&case(Layer::Simulator, 1, 1, 1))?;
            row("simulator core", &r, "");
        }
        for substeps in [1usize, 10] {
            let r = bench::run(&case(Layer::Env, substeps, 1, 1))?;
            row("QuadEnv", &r, "");
        }
        for substeps in [1usize, 10] {
            for num in [1usize, 64, 1024] {
                let mut one_thread = 0.0;
                for t in [1usize, threads] {
                    let r = bench::run(&case(Layer::Vector, substeps, num, t))?;
                    let ratio = if t == 1 {
                        one_thread = r.physics_steps_per_s();
                        String::new()
                    } else {
                        format!(" ({:.2}× one thread)", r.physics_steps_per_s() / one_thread)
                    };
                    row("VecEnv", &r, &ratio);
                    if t == threads && threads == 1 {
                        break;
                    }
                }
            }
        }
        let r = bench::run(&Case {
            physics_steps: 10 * 1024 * 10,
            ..case(Layer::Vector, 10, 1024, threads)
        })?;
        if let (Some(kib), Some((rss, peak))) = (r.kib_per_env, quadsmc::memory_mib()) {
            mem_line += &format!(
                "{b}: 1024 envs hold {:.1} MiB ({kib:.1} KiB each); process RSS {rss:.1} MiB, peak {peak:.1} MiB\n",
                kib * 1024.0 / 1024.0,
            );
        }
    }
    println!("\nmemory: {mem_line}");
    Ok(())
}
