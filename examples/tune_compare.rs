//! The tuning methods compared through the API: every [`TuneMethod`] on the same problem
//! (the paper's, hover, analytic backend), budget and seeds, against the cost of the paper's
//! Table 2 gains. Each method spends at most `particles × iterations` flights.
//!
//! ```text
//! cargo run --release --example tune_compare                                  # a small budget
//! cargo run --release --example tune_compare -- --particles 200 --iterations 50 --seeds 0,1,2
//! ```
//!
//! The second line is the paper's budget (docs/TUNING.md, "Cold start"): hours on two cores.

use clap::Parser;
use quadsmc_controllers::tuning::{tune_with, TuneMethod, TuningProblem};
use quadsmc_controllers::{LawKind, SmcGains};
use quadsmc_env::{BackendKind, Scenario};

#[derive(Parser, Debug)]
#[command(about = "Compare the tuning methods from a cold start at equal budget")]
struct Args {
    /// Swarm size (the paper's: 200).
    #[arg(long, default_value_t = 20)]
    particles: usize,
    /// Swarm evaluations (the paper's: 50).
    #[arg(long, default_value_t = 5)]
    iterations: usize,
    /// Seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0")]
    seeds: Vec<u64>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    println!("| controller | method | Table 2 cost | best cost (seeds) | flights to 2x Table 2 |");
    println!("|---|---|---|---|---|");
    for law in LawKind::ALL {
        let problem = TuningProblem::paper(law, Scenario::preset("hover")?, BackendKind::Analytic);
        let table2 = problem.evaluate_gains(&SmcGains::paper(law)).cost;
        // `auto` is another name for one of the others.
        for method in TuneMethod::ALL
            .into_iter()
            .filter(|m| *m != TuneMethod::Auto)
        {
            let (mut best, mut reach) = (Vec::new(), Vec::new());
            for &seed in &args.seeds {
                let mut pso = problem.pso_config(seed);
                pso.particles = args.particles;
                pso.iterations = args.iterations;
                match tune_with(&problem, &pso, method, &mut ()) {
                    Ok(r) => {
                        best.push(format!("{:.3}", r.best_cost));
                        let first = r.pso.history.iter().find(|h| h.best_cost <= 2.0 * table2);
                        reach.push(first.map_or("never".into(), |h| h.evaluations.to_string()));
                    }
                    // A budget below one CMA-ES generation flies nothing: no gains to show.
                    Err(e) => {
                        best.push(format!("({e})"));
                        reach.push("-".into());
                    }
                }
            }
            println!(
                "| {} | {method} | {table2:.3} | {} | {} |",
                law.controller_name(),
                best.join(" / "),
                reach.join(" / ")
            );
        }
    }
    Ok(())
}
