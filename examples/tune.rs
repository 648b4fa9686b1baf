//! Gain tuning through the API, on a small budget: a [`TuneOptions`] (the paper's settings by
//! default: MSMC, every gain in `[0, 500]`, hover's cost CF1) with the best cold-start method
//! (`auto`), built into a tuning problem and search settings for a scenario, run with an observer
//! that prints each batch, and the best gains saved as a preset. The command line with every option is `quadsmc tune`
//! (docs/TUNING.md); it builds the same `TuneOptions`.
//!
//! ```text
//! cargo run --release --example tune -- --particles 24 --iterations 8 --seed 3
//! ```
//!
//! `--options JSON` takes a whole `TuneOptions` in its JSON form instead (what `quadsmc tune`
//! builds from its flags), `--scenario` the scenario and `--out` where the gains go: the
//! per-vehicle rotor presets were made this way (docs/VEHICLES.md).

use clap::Parser;
use quadsmc_controllers::tuning::{OnIteration, Progress, TuneMethod, TuneOptions};
use quadsmc_env::Scenario;

#[derive(Parser, Debug)]
#[command(
    about = "Tune MSMC's gains on hover with the cold-start search (auto), on a small budget"
)]
struct Args {
    /// Candidates per batch (`TuneOptions::default()` has the paper's swarm).
    #[arg(long, default_value_t = 24)]
    particles: usize,
    /// Batches (`TuneOptions::default()` has the paper's iterations).
    #[arg(long, default_value_t = 8)]
    iterations: usize,
    /// Seed of the swarm.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A whole `TuneOptions` as JSON (overrides the three options above).
    #[arg(long)]
    options: Option<String>,
    /// The scenario (a preset's name or a file).
    #[arg(long, default_value = "hover")]
    scenario: String,
    /// Where to save the best gains (default: the temporary directory).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let opts = match &args.options {
        Some(json) => serde_json::from_str(json)?,
        None => TuneOptions {
            particles: args.particles,
            iterations: args.iterations,
            seed: args.seed,
            // The paper's PSO (the default method) finds no flying gains in the `[0, 500]` box
            // from a cold start on a small budget (docs/TUNING.md); `auto` does.
            method: TuneMethod::Auto,
            ..TuneOptions::default()
        },
    };
    let (problem, pso) = opts.build(Scenario::load(&args.scenario)?)?;
    println!(
        "tuning {} on {} (cost {}, method {}): {} gains, {} particles x {} iterations",
        opts.controller.controller_name(),
        problem.scenario.name,
        problem.cost,
        opts.method,
        problem.dims(),
        pso.particles,
        pso.iterations
    );
    let mut progress = OnIteration(|p: &Progress<'_>| {
        let r = p.record;
        println!(
            "batch {:>3}: best {:.6} after {} flights (median of this batch {:.4}, {} failed)",
            r.iteration, r.best_cost, r.evaluations, r.iteration_median, r.failed
        );
    });
    let result = opts.run(&problem, &pso, &mut progress)?;
    println!(
        "best cost {:.6} after {} flights in {:.1} s",
        result.best_cost, result.pso.evaluations, result.pso.wall_time_s
    );
    println!(
        "  lambda {:.5?}\n  k      {:.5?}",
        result.gains.lambda, result.gains.k
    );
    let out = args
        .out
        .unwrap_or_else(|| std::env::temp_dir().join("quadsmc_tune_example.json"));
    result.gains.save(&out)?;
    println!("gains: {} (load with SmcGains::load)", out.display());
    Ok(())
}
