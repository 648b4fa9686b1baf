//! PSO gain tuning from the command line: the paper's settings by default.
//!
//! ```text
//! cargo run --release --example tune -- --controller msmc --scenario hover --backend analytic
//! cargo run --release --example tune -- --controller smc --particles 24 --iterations 8 --seed 3 --threads 2
//! ```
//!
//! Writes the best gains as a preset JSON (`--out`, loadable by `SmcGains::load` and every
//! `--controller path.json` option) and a report beside it (`*.report.json`: history, timings,
//! settings, metrics of the best flight). All the logic is in `quadsmc_controllers::tuning`.

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use quadsmc_controllers::tuning::{ActuatorDemand, Observer, Progress, TuneOptions};
use quadsmc_controllers::{CascadeOptions, LawKind};
use quadsmc_env::Scenario;
use std::ops::ControlFlow;
use std::path::PathBuf;

/// The defaults are `TuneOptions::default()` (the paper's settings): one set for this example
/// and for Python's `quadsmc.tuning.tune` / `quadsmc tune`.
#[derive(Parser, Debug)]
#[command(about = "Tune a sliding-mode controller's gains with PSO (the paper's Section 5)")]
struct Args {
    /// smc, s-smc, ssf-smc or msmc (default msmc).
    #[arg(long)]
    controller: Option<String>,
    /// A scenario preset (hover, circle_disturbed, ...) or a .json/.toml scenario file.
    #[arg(long, default_value = "hover")]
    scenario: String,
    /// cf1, cf2, or a weighted sum such as "cf1 + 0.001*energy.u1" (default: the paper's for the
    /// scenario: CF2 with a disturbance, CF1 without).
    #[arg(long)]
    cost: Option<String>,
    /// Swarm size (default 200).
    #[arg(long)]
    particles: Option<usize>,
    /// Swarm evaluations (default 50).
    #[arg(long)]
    iterations: Option<usize>,
    /// Seed of the swarm (default 0).
    #[arg(long)]
    seed: Option<u64>,
    /// analytic or rapier (default analytic).
    #[arg(long)]
    backend: Option<String>,
    /// wrench (ideal U1..U4, the paper's; default) or rotor_speeds (clamped rotor speeds).
    #[arg(long)]
    actuator: Option<String>,
    /// Upper rotor speed, rad/s (default 400; with --actuator rotor_speeds).
    #[arg(long)]
    omega_max: Option<f64>,
    /// First-order motor time constant, s (default: instantaneous rotors).
    #[arg(long, value_name = "SECONDS")]
    motor_lag: Option<f64>,
    /// Override a Table 1 vehicle parameter (m, l, ix, b, d, ...): NAME=VALUE, repeatable.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    param: Vec<String>,
    /// Fly this scenario too in every evaluation (the cost is the mean over the set); `paper`
    /// adds all eight paper scenarios. Repeatable.
    #[arg(long = "extra-scenario", value_name = "SCENARIO")]
    extra_scenario: Vec<String>,
    /// The cascade: paper (U1 = Uz, no tilt clamp) or rotor (tilt-compensated thrust, tilt
    /// set-points clamped). Default: paper for wrench, rotor for rotor_speeds.
    #[arg(long)]
    cascade: Option<String>,
    /// Fly with the ground collider (off by default, as in the reproduction: the paper's model
    /// has no ground).
    #[arg(long)]
    ground: bool,
    /// Where to write the best gains (default tuned/<controller>_<scenario>_<backend>_s<seed>.json).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Lower bound of every dimension (default 0).
    #[arg(long)]
    lower: Option<f64>,
    /// Upper bound of every dimension (default 500).
    #[arg(long)]
    upper: Option<f64>,
    /// Bounds of one gain or group (lambda, k, r): NAME=LO:HI, repeatable, after --lower/--upper.
    #[arg(long = "bound", value_name = "NAME=LO:HI")]
    bound: Vec<String>,
    /// Inertia weight w (default 0.8).
    #[arg(long)]
    inertia: Option<f64>,
    /// Cognitive coefficient c1 (default 0.8).
    #[arg(long)]
    cognitive: Option<f64>,
    /// Social coefficient c2 (default 1.2).
    #[arg(long)]
    social: Option<f64>,
    /// Velocity clamp as a fraction of each dimension's range (default: none, as the paper).
    #[arg(long)]
    velocity_clamp: Option<f64>,
    /// absorb (default), clamp or reflect.
    #[arg(long)]
    boundary: Option<String>,
    /// Fix a gain (or a group: lambda, k, r) instead of searching it: NAME=VALUE, repeatable.
    #[arg(long = "fix", value_name = "NAME=VALUE")]
    fix: Vec<String>,
    /// Put the paper's Table 2 gains in the initial swarm (as particle 0).
    #[arg(long)]
    warm_start: bool,
    /// Flight length override, s (default: the scenario's, 20 s).
    #[arg(long)]
    duration: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Search method: paper (the paper's PSO, default), auto (the best cold-start search),
    /// log-pso, feasible-pso, staged, restarts, cmaes. Every method spends at most
    /// particles x iterations flights.
    #[arg(long, default_value = "paper")]
    method: String,
}

/// A `NAME=VALUE` option (`--fix`, `--param`).
fn name_value(item: &str, flag: &str) -> Result<(String, f64), String> {
    let (name, value) = item
        .split_once('=')
        .ok_or_else(|| format!("{flag} expects NAME=VALUE, got `{item}`"))?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("{flag} {name}: `{value}` is not a number"))?;
    Ok((name.trim().to_string(), value))
}

impl Args {
    /// The run's options: the flags given over `TuneOptions::default()`.
    fn options(&self) -> Result<TuneOptions, Box<dyn std::error::Error>> {
        let mut o = TuneOptions::default();
        if let Some(c) = &self.controller {
            o.controller = c.parse()?;
        }
        if let Some(b) = &self.backend {
            o.sim.backend = b.parse()?;
        }
        if let Some(a) = &self.actuator {
            o.sim.actuator = a.parse()?;
        }
        o.sim.ground = self.ground;
        o.sim.omega_max = self.omega_max;
        o.sim.motor_time_constant = self.motor_lag;
        for p in &self.param {
            let (name, value) = name_value(p, "--param")?;
            o.sim.params.insert(name, value);
        }
        o.extra_scenarios = self.extra_scenario.clone();
        o.cascade = self
            .cascade
            .as_deref()
            .map(CascadeOptions::by_name)
            .transpose()?;
        if let Some(c) = &self.cost {
            o.cost = Some(c.parse()?);
        }
        o.particles = self.particles.unwrap_or(o.particles);
        o.iterations = self.iterations.unwrap_or(o.iterations);
        o.seed = self.seed.unwrap_or(o.seed);
        o.duration = self.duration;
        o.lower = self.lower.unwrap_or(o.lower);
        o.upper = self.upper.unwrap_or(o.upper);
        for b in &self.bound {
            let bad = || format!("--bound expects NAME=LO:HI, got `{b}`");
            let (name, range) = b.split_once('=').ok_or_else(bad)?;
            let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
            let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
            let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
            o.bounds.push((name.trim().to_string(), [lo, hi]));
        }
        o.inertia = self.inertia.unwrap_or(o.inertia);
        o.cognitive = self.cognitive.unwrap_or(o.cognitive);
        o.social = self.social.unwrap_or(o.social);
        o.velocity_clamp = self.velocity_clamp;
        if let Some(b) = &self.boundary {
            o.boundary = b.parse()?;
        }
        for f in &self.fix {
            o.fix.push(name_value(f, "--fix")?);
        }
        o.warm_start = self.warm_start;
        o.method = self.method.parse()?;
        o.threads = self.threads;
        Ok(o)
    }
}

struct Bar {
    bar: ProgressBar,
    particles: usize,
}

impl Observer for Bar {
    fn on_evaluation(&self, _done: usize, _of: usize) {
        self.bar.inc(1);
    }

    fn on_iteration(&mut self, p: &Progress<'_>) -> ControlFlow<()> {
        let r = p.record;
        self.bar.set_message(format!("best {:.5}", r.best_cost));
        self.bar.println(format!(
            "iteration {:>3}/{}: best {:.6}  (this iteration: best {:.6}, median {:.4}, failed {}/{})  {:.1} s",
            r.iteration, p.iterations, r.best_cost, r.iteration_best, r.iteration_median, r.failed, self.particles, p.elapsed_s
        ));
        ControlFlow::Continue(())
    }
}

fn main() {
    if let Err(e) = run(Args::parse()) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let opts = args.options()?;
    let (problem, pso) = opts.build(Scenario::load(&args.scenario)?)?;
    let law = opts.controller;
    let total = (pso.particles * pso.iterations) as u64;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} flights, {per_sec}, eta {eta} {msg}",
        )?
        .progress_chars("=> "),
    );
    println!(
        "tuning {} on {} ({} backend, {} actuator, cost {}) with method {}: {} gains ({}), {} particles x {} iterations, seed {}, {} threads",
        law.controller_name(),
        problem
            .scenarios()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(" + "),
        opts.sim.backend.name(),
        opts.sim.actuator.name(),
        problem.cost,
        opts.method.name(),
        problem.dims(),
        problem.space.names().join(" "),
        pso.particles,
        pso.iterations,
        pso.seed,
        opts.threads.unwrap_or_else(rayon::current_num_threads)
    );
    let mut observer = Bar {
        bar,
        particles: pso.particles,
    };
    let result = opts.run(&problem, &pso, &mut observer)?;
    observer.bar.finish_and_clear();

    let out = args.out.unwrap_or_else(|| {
        PathBuf::from(format!(
            "tuned/{}_{}_{}_s{}.json",
            law.controller_name().to_ascii_lowercase(),
            problem.scenario.name,
            opts.sim.backend.name(),
            opts.seed
        ))
    });
    result.gains.save(&out)?;
    let report_path = out.with_extension("report.json");
    result.report(&problem, &pso).save(&report_path)?;

    let g = &result.gains;
    // An evaluation flies every scenario of the set.
    let per = problem.scenarios().count();
    println!(
        "best cost {:.6} after {} evaluations ({} flights) in {:.1} s ({:.1} flights/s on {} threads)",
        result.best_cost,
        result.pso.evaluations,
        result.pso.evaluations * per,
        result.pso.wall_time_s,
        result.pso.evaluations_per_s() * per as f64,
        result.threads
    );
    println!("  lambda {:.5?}", g.lambda);
    println!("  k      {:.5?}", g.k);
    if law == LawKind::ModifiedExponential {
        println!("  R      {:.5?}", g.r);
    }
    if let Some(m) = &result.best_metrics {
        println!("  ISE {:.4?}  CF1 {:.4}  CF2 {:.4}", m.ise(), m.cf1, m.cf2);
    }
    let demand = ActuatorDemand::of_gains(&problem, g)?;
    println!(
        "  rotors: peak {:.0} rad/s, RMS {:.0?} rad/s, at or above omega_max = {:.0} rad/s for {:.1} % of the flight",
        demand.rotor_peak,
        demand.rotor_rms,
        demand.omega_max,
        100.0 * demand.saturation_share
    );
    println!(
        "gains: {}\nreport: {}",
        out.display(),
        report_path.display()
    );
    Ok(())
}
