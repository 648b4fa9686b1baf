//! Flies the four sliding-mode controllers with the paper's Table 2 gains through every
//! scenario and prints Table 3 beside the paper's values and MODEL.md's independent check.
//!
//! ```text
//! cargo run --release --example reproduce -- --json out/metrics.json
//! ```

use clap::Parser;
use quadsmc_controllers::reproduce::{run, ReproduceOptions};
use quadsmc_env::BackendKind;
use std::time::Instant;

#[derive(Parser)]
#[command(about = "Reproduce Table 3 of Mahmood, García, Al-Kaff (Drones 2025)")]
struct Args {
    /// Plant backend: rapier or analytic.
    #[arg(long, default_value = "rapier")]
    backend: String,
    /// Fly with the ground collider (off by default: the paper's model has no ground).
    #[arg(long)]
    ground: bool,
    /// Only the paper's δ² = ε reading for SSF-SMC and MSMC (skip the δ² = e^(−1/ε) variants).
    #[arg(long)]
    paper_boundary_only: bool,
    /// Scenario presets to fly (default: all eight).
    #[arg(long, value_delimiter = ',')]
    scenarios: Option<Vec<String>>,
    /// Clamp the roll/pitch set-points to this many radians (off by default, as the paper).
    #[arg(long)]
    tilt_limit: Option<f64>,
    /// Write every metric of every flight as JSON to this path.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut opts = ReproduceOptions {
        backend: args.backend.parse::<BackendKind>()?,
        ground: args.ground,
        both_boundaries: !args.paper_boundary_only,
        ..Default::default()
    };
    opts.cascade.tilt_limit = args.tilt_limit;
    if let Some(s) = args.scenarios {
        opts.scenarios = s;
    }
    let start = Instant::now();
    let report = run(&opts)?;
    let wall = start.elapsed().as_secs_f64();
    print!("{}", report.table());
    println!(
        "\n{} flights of 20 s in {wall:.2} s wall time ({} threads)",
        report.flights.len(),
        rayon::current_num_threads()
    );
    if let Some(path) = args.json {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(&path, report.to_json())?;
        println!("metrics written to {}", path.display());
    }
    Ok(())
}
