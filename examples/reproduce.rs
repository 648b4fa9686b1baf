//! Flies the paper's comparison (the four sliding-mode controllers with Table 2's gains, the PID
//! and SE(3) baselines, every scenario; docs/PAPER.md §5) and prints Table 3 beside the paper's
//! values. The figures and the Markdown report are the Python CLI's (`quadsmc reproduce`).
//!
//! ```text
//! cargo run --release --example reproduce -- --json out/results.json
//! ```

use clap::Parser;
use quadsmc_controllers::reproduce::{run, ReproduceOptions};
use quadsmc_env::BackendKind;

#[derive(Parser)]
#[command(about = "Reproduce the comparison of Mahmood, García, Al-Kaff (Drones 2025)")]
struct Args {
    /// Plant backend: rapier or analytic.
    #[arg(long, default_value = "rapier")]
    backend: String,
    /// ideal (the wrench as commanded, the paper's) or rotors (rotor speeds clamped).
    #[arg(long, default_value = "ideal")]
    actuation: String,
    /// Fly with the ground collider (off by default: the paper's model has no ground).
    #[arg(long)]
    ground: bool,
    /// Scenario presets to fly (default: all eight).
    #[arg(long, value_delimiter = ',')]
    scenarios: Option<Vec<String>>,
    /// Controllers to fly (default: smc, s-smc, ssf-smc, msmc, pid, se3).
    #[arg(long, value_delimiter = ',')]
    controllers: Option<Vec<String>>,
    /// Roll/pitch set-point clamp of the tilt-limited candidates, rad.
    #[arg(long, default_value_t = 0.6)]
    tilt_limit: f64,
    /// Only the main section (skip the simplified-model and boundary variants).
    #[arg(long)]
    no_variants: bool,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write results.json here.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
    /// Skip the convergence study (hover at 1, 2, 4, 10 kHz physics on both backends).
    #[arg(long)]
    no_convergence: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut opts = ReproduceOptions {
        backend: args.backend.parse::<BackendKind>()?,
        actuation: args.actuation.parse()?,
        ground: args.ground,
        tilt_limit: args.tilt_limit,
        variants: !args.no_variants,
        convergence: !args.no_convergence,
        seed: args.seed,
        series: false,
        ..Default::default()
    };
    if let Some(s) = args.scenarios {
        opts.scenarios = s;
    }
    if let Some(c) = args.controllers {
        opts.controllers = c;
    }
    let rep = run(&opts)?;
    print!("{}", rep.results.summary());
    if let Some(path) = args.json {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(&path, rep.to_json())?;
        println!("results written to {}", path.display());
    }
    Ok(())
}
