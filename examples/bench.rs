//! Physics throughput of the simulator: `cargo run --release --example bench`.
//!
//! Prints physics steps per second for each backend through the simulator core, the single
//! environment (1 and 10 physics substeps per env step) and the vector environment (N = 1, 64,
//! 1024; on one thread and on all cores), and the memory of 1024 environments.
//!
//! The default flight (`--scenario flight`) is the vehicle in the air at 2 m under hover thrust
//! and the paper's `sin(0.5 t)` disturbance on x, y, z only (it drifts but stays level, so the
//! run measures flight, not a tumble). `--scenario ground` measures it resting on the ground
//! (rapier's contact solver runs every step: about 2× slower). Any preset or file works too.

use clap::Parser;
use quadsmc::env::{
    BackendKind, Command, ConfigError, Disturbance, EnvConfig, QuadEnv, Scenario, SimConfig,
    Simulator, VecEnv,
};
use std::time::Instant;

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

fn rate(steps: u64, f: impl FnOnce()) -> f64 {
    let t = Instant::now();
    f();
    steps as f64 / t.elapsed().as_secs_f64()
}

fn fmt(r: f64) -> String {
    if r >= 1e6 {
        format!("{:.2} M", r / 1e6)
    } else {
        format!("{:.0} k", r / 1e3)
    }
}

fn env_config(scenario: &Scenario, backend: BackendKind, substeps: usize) -> EnvConfig {
    let mut c = EnvConfig::new(scenario.clone());
    c.sim.plant.backend = backend;
    c.substeps = substeps;
    c
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let scenario = match args.scenario.as_str() {
        "flight" | "ground" => {
            let mut s = Scenario::preset("hover")?;
            s.name = args.scenario.clone();
            if s.name == "flight" {
                s.initial_position = [0.0, 0.0, 2.0];
                s.disturbance = Some(Disturbance {
                    amplitude: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                    ..Disturbance::paper()
                });
            }
            s
        }
        other => Scenario::load(other)?,
    };
    let threads = rayon::current_num_threads();
    println!(
        "quadsmc bench: scenario {}, {} rayon threads, physics dt 1 ms",
        scenario.name, threads
    );
    println!("(physics steps per second; an env step with 10 substeps counts 10)\n");
    println!("| backend | what | substeps | N | threads | physics steps/s |");
    println!("|---|---|---|---|---|---|");
    let mut mem_line = String::new();
    for backend in [BackendKind::Rapier, BackendKind::Analytic] {
        let scale = if backend == BackendKind::Analytic {
            4
        } else {
            1
        };
        let n = args.steps * scale;
        let b = backend.name();

        let mut cfg = SimConfig::default();
        cfg.plant.backend = backend;
        let mut sim = Simulator::new(cfg, scenario.clone())?;
        let hover = sim.nominal_params().m * sim.nominal_params().g;
        let r = rate(n, || {
            sim.reset(0);
            for _ in 0..n {
                sim.step(Command::Wrench([hover, 0.0, 0.0, 0.0]));
            }
        });
        println!("| {b} | simulator core | 1 | 1 | 1 | {} |", fmt(r));

        for substeps in [1usize, 10] {
            let mut env = QuadEnv::new(env_config(&scenario, backend, substeps))?;
            let a = env.hover_action();
            let env_steps = n / substeps as u64;
            let r = rate(env_steps * substeps as u64, || {
                env.reset(Some(0));
                for _ in 0..env_steps {
                    let s = env.step(&a).expect("valid action");
                    if s.terminated || s.truncated {
                        env.reset(None);
                    }
                }
            });
            println!("| {b} | QuadEnv | {substeps} | 1 | 1 | {} |", fmt(r));
        }

        for substeps in [1usize, 10] {
            for num in [1usize, 64, 1024] {
                let mut one_thread = 0.0;
                for t in [1usize, threads] {
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build()?;
                    let r = pool.install(|| -> Result<f64, ConfigError> {
                        let mut venv =
                            VecEnv::new(env_config(&scenario, backend, substeps), num, None)?;
                        venv.reset(Some(0));
                        let hover =
                            QuadEnv::new(env_config(&scenario, backend, substeps))?.hover_action();
                        let actions: Vec<f32> =
                            (0..num).flat_map(|_| hover.map(|x| x as f32)).collect();
                        let iters = (n / (num as u64 * substeps as u64)).max(2);
                        Ok(rate(iters * num as u64 * substeps as u64, || {
                            for _ in 0..iters {
                                venv.step(&actions).expect("valid actions");
                            }
                        }))
                    })?;
                    let ratio = if t == 1 {
                        one_thread = r;
                        String::new()
                    } else {
                        format!(" ({:.2}× one thread)", r / one_thread)
                    };
                    println!(
                        "| {b} | VecEnv | {substeps} | {num} | {t} | {}{ratio} |",
                        fmt(r)
                    );
                    if t == threads && threads == 1 {
                        break;
                    }
                }
            }
        }
        let before = quadsmc::memory_mib();
        let mut venv = VecEnv::new(env_config(&scenario, backend, 10), 1024, None)?;
        venv.reset(Some(0));
        let actions = vec![0.155f32; 1024 * 4];
        for _ in 0..10 {
            venv.step(&actions)?;
        }
        if let (Some((rss0, _)), Some((rss1, peak))) = (before, quadsmc::memory_mib()) {
            mem_line += &format!(
                "{b}: 1024 envs hold {:.1} MiB ({:.1} KiB each); process RSS {:.1} MiB, peak {:.1} MiB\n",
                rss1 - rss0,
                (rss1 - rss0) * 1024.0 / 1024.0,
                rss1,
                peak
            );
        }
        drop(venv);
    }
    println!("\nmemory: {mem_line}");
    Ok(())
}
