//! Convergence study: every controller on one scenario, controller at a fixed rate with
//! zero-order hold, physics at several rates, on the rapier and the analytic (RK4) backends,
//! plus the paper's simplified model as a reference row. Prints a table; `--json PATH` writes
//! the study (`{"scenario", "control_hz", "rows": [...]}`).
//!
//! ```text
//! cargo run --release --example convergence -- --json out/convergence.json
//! ```

use clap::Parser;
use quadsmc_controllers::convergence::{study, ConvergenceOptions};
use quadsmc_env::BackendKind;
use std::time::Instant;

#[derive(Parser)]
#[command(about = "Backend x physics-rate convergence study of the closed-loop metrics")]
struct Args {
    /// Scenario preset or file.
    #[arg(long, default_value = "hover")]
    scenario: String,
    /// Controllers (default: smc, s-smc, ssf-smc, msmc, pid, se3).
    #[arg(long, value_delimiter = ',')]
    controllers: Option<Vec<String>>,
    /// Physics rates, Hz; each a whole multiple of the control rate.
    #[arg(long, value_delimiter = ',', default_value = "1000,2000,4000,10000")]
    physics_hz: Vec<u32>,
    /// Backends: rapier, analytic.
    #[arg(long, value_delimiter = ',', default_value = "rapier,analytic")]
    backends: Vec<String>,
    /// Control rate, Hz.
    #[arg(long, default_value_t = 1000)]
    control_hz: u32,
    /// Skip the simplified-model reference rows.
    #[arg(long)]
    no_paper_model: bool,
    /// Write the study as JSON to this path.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut opts = ConvergenceOptions {
        scenario: args.scenario,
        physics_hz: args.physics_hz,
        backends: args
            .backends
            .iter()
            .map(|b| b.parse::<BackendKind>())
            .collect::<Result<_, _>>()?,
        control_hz: args.control_hz,
        paper_model: !args.no_paper_model,
        ..Default::default()
    };
    if let Some(c) = args.controllers {
        opts.controllers = c;
    }
    let start = Instant::now();
    let s = study(&opts)?;
    print!("{}", s.table());
    eprintln!(
        "{} flights in {:.1} s",
        s.rows.len(),
        start.elapsed().as_secs_f64()
    );
    if let Some(path) = args.json {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(&path, serde_json::to_string_pretty(&s)?)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
