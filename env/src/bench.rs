//! The throughput harness: one timing loop for every native measurement (`cargo run --release
//! --example bench`, `--example vec_scaling`, `quadsmc bench`'s `rust` rows through
//! `_core.bench_native`).
//!
//! A [`Case`] names what is measured: the [`Layer`] (simulator core, one [`QuadEnv`], the
//! [`VecEnv`]), the [`Workload`] (scenario and action pattern), backend, N, substeps, threads
//! and world size. [`run`] builds the layer inside a rayon pool of the case's thread count (so
//! the vector env's default world size is the one of the threads that step it), resets it once
//! with seed 0, and times `repeats` samples of at least `physics_steps` physics steps (and at
//! least `min_seconds` of wall clock) each, continuing the same episodes; an env that ends is
//! reset (`QuadEnv`) or auto-reset (`VecEnv`, same step). Each [`Sample`] has its wall-clock
//! and process CPU time: on a shared machine physics steps per CPU second measure the cost of a
//! step whatever share of the clock the scheduler gave the process.

use crate::{
    BackendKind, Command, ConfigError, Disturbance, EnvConfig, InnerLoop, QuadEnv, Scenario,
    SimConfig, Simulator, VecEnv, ACT_DIM,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Random actions are drawn before timing, in a block of this many env steps (cycled).
pub const ACTION_BLOCK: usize = 4096;

/// The actions a workload steps with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Actions {
    /// The env's hover action (the nominal hover rotor speeds) every step.
    Hover,
    /// Uniform random actions in [-1, 1] (ChaCha8, seed 0), drawn before timing and cycled.
    Random,
}

/// What the vehicles fly: a scenario and an action pattern.
#[derive(Clone, Debug)]
pub struct Workload {
    /// `flight`, `ground` or the scenario's name.
    pub name: String,
    /// The scenario every env flies.
    pub scenario: Scenario,
    /// The actions it is flown with.
    pub actions: Actions,
}

impl Workload {
    /// `flight`: the paper's hover scenario started in the air at (0, 0, 2) m under the hover
    /// action, with the paper's `sin(0.5 t)` disturbance on x, y, z only (it drifts but stays
    /// level: a measurement of flight, not of a tumble or of ground contacts).
    pub fn flight() -> Self {
        let mut s = Scenario::preset("hover").expect("the hover preset exists");
        s.name = "flight".into();
        s.initial_position = [0.0, 0.0, 2.0];
        s.disturbance = Some(Disturbance {
            amplitude: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            ..Disturbance::paper()
        });
        Self {
            name: "flight".into(),
            scenario: s,
            actions: Actions::Hover,
        }
    }

    /// `ground`: what RL training starts with, `QuadSMC-v0`'s workload: the paper's hover
    /// scenario from its start on the ground, uniform random actions (rotor speeds), episodes
    /// reset as they end (rapier's contact solver runs while the vehicle rests, scrapes, tips).
    pub fn ground() -> Self {
        Self {
            name: "ground".into(),
            scenario: Scenario::preset("hover").expect("the hover preset exists"),
            actions: Actions::Random,
        }
    }

    /// `flight`, `ground`, or any scenario (a preset name or a file) flown with the hover
    /// action.
    pub fn named(name: &str) -> Result<Self, ConfigError> {
        Ok(match name {
            "flight" => Self::flight(),
            "ground" => Self::ground(),
            other => {
                let scenario = Scenario::load(other)?;
                Self {
                    name: scenario.name.clone(),
                    scenario,
                    actions: Actions::Hover,
                }
            }
        })
    }

    /// The env configuration of this workload: its scenario at the defaults, with `backend`
    /// and `substeps` physics steps per env step.
    pub fn config(&self, backend: BackendKind, substeps: usize) -> EnvConfig {
        let mut c = EnvConfig::new(self.scenario.clone());
        c.sim.plant.backend = backend;
        c.substeps = substeps;
        c
    }
}

/// The layer a case measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// [`Simulator`] alone under the hover wrench (no env: no observation, reward, actuator
    /// mapping); one physics step per step.
    Simulator,
    /// One [`QuadEnv`].
    Env,
    /// The [`VecEnv`] of `num_envs` envs.
    Vector,
}

impl Layer {
    /// `simulator`, `env` or `vector`.
    pub fn name(self) -> &'static str {
        match self {
            Layer::Simulator => "simulator",
            Layer::Env => "env",
            Layer::Vector => "vector",
        }
    }
}

impl std::str::FromStr for Layer {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "simulator" => Ok(Layer::Simulator),
            "env" => Ok(Layer::Env),
            "vector" => Ok(Layer::Vector),
            other => Err(format!("unknown layer {other:?} (simulator, env, vector)")),
        }
    }
}

/// One measurement's settings.
#[derive(Clone, Debug)]
pub struct Case {
    /// What is stepped.
    pub layer: Layer,
    /// What it flies.
    pub workload: Workload,
    /// The plant.
    pub backend: BackendKind,
    /// Physics steps per env step (the simulator layer takes one).
    pub substeps: usize,
    /// Envs of the vector layer (1 otherwise).
    pub num_envs: usize,
    /// Threads of the rayon pool the case runs in; `None`: rayon's default (one per core).
    pub threads: Option<usize>,
    /// Envs per rapier world of the vector layer; `None`: the vector env's default.
    pub world_size: Option<usize>,
    /// Physics steps per sample, at least (rounded up to whole env steps of all envs).
    pub physics_steps: u64,
    /// Wall-clock seconds per sample, at least (0: `physics_steps` alone decides).
    pub min_seconds: f64,
    /// Samples (the reported rates are their medians).
    pub repeats: usize,
    /// Polled after each batch of steps: a cancelled case stops measuring at once (its caller
    /// discards the report; the binding turns Ctrl-C into this).
    pub cancel: crate::Cancel,
}

impl Case {
    /// A case of `layer` and `workload` at the defaults: rapier, 1 substep, N = 1, rayon's
    /// threads, 1 M physics steps, one sample.
    pub fn new(layer: Layer, workload: Workload) -> Self {
        Self {
            layer,
            workload,
            backend: BackendKind::Rapier,
            substeps: 1,
            num_envs: 1,
            threads: None,
            world_size: None,
            physics_steps: 1_000_000,
            min_seconds: 0.0,
            repeats: 1,
            cancel: crate::Cancel::never(),
        }
    }

    /// Physics steps per env step of this case.
    fn physics_per_step(&self) -> u64 {
        match self.layer {
            Layer::Simulator => 1,
            Layer::Env => self.substeps as u64,
            Layer::Vector => (self.substeps * self.num_envs) as u64,
        }
    }
}

/// One timed sample.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Env steps (all envs of a vector env counted; simulator steps for the simulator layer).
    pub env_steps: u64,
    /// Physics steps (env steps × substeps).
    pub physics_steps: u64,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// Process CPU time (every thread), s; NaN where it cannot be read.
    pub cpu_s: f64,
}

/// The samples of a case and what they were taken with.
#[derive(Clone, Debug)]
pub struct Report {
    /// The case (with the substeps and backend of the configuration it ran on).
    pub case: Case,
    /// Threads of the pool that ran it.
    pub threads: usize,
    /// Envs per rapier world (vector layer; 0 otherwise).
    pub world_size: usize,
    /// The timed samples, in order.
    pub samples: Vec<Sample>,
    /// Episodes that ended during the samples.
    pub episodes: u64,
    /// Resident memory the layer added when it was built, KiB per env (`None` where
    /// `/proc/self/status` is absent).
    pub kib_per_env: Option<f64>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

impl Report {
    /// Physics steps per wall second of every sample.
    pub fn physics_rates(&self) -> Vec<f64> {
        self.samples
            .iter()
            .map(|s| s.physics_steps as f64 / s.wall_s)
            .collect()
    }
    /// Median env steps per wall second.
    pub fn env_steps_per_s(&self) -> f64 {
        median(
            self.samples
                .iter()
                .map(|s| s.env_steps as f64 / s.wall_s)
                .collect(),
        )
    }
    /// Median physics steps per wall second.
    pub fn physics_steps_per_s(&self) -> f64 {
        median(self.physics_rates())
    }
    /// Median physics steps per CPU second of the process over the samples whose CPU time
    /// could be read and is not 0 (the clock advances in scheduler ticks); NaN if none.
    pub fn physics_steps_per_cpu_s(&self) -> f64 {
        median(
            self.samples
                .iter()
                .filter(|s| s.cpu_s > 0.0)
                .map(|s| s.physics_steps as f64 / s.cpu_s)
                .collect(),
        )
    }
}

/// CPU time of this process (user + system, every thread, exited ones included), s, from
/// `/proc/self/stat` (10 ms ticks: a sample should last a second or more); NaN where it does
/// not exist. (Summing the live threads' `schedstat` would be finer but loses the time of
/// threads that exit during a sample, such as a previous case's pool.)
pub fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // The fields after the command name (in parentheses) start at field 3 (state, not
    // numeric, filtered out): utime (field 14) is f[10], stime f[11].
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    if f.len() > 12 {
        (f[10] + f[11]) / 100.0
    } else {
        f64::NAN
    }
}

/// Resident memory of this process, KiB (`/proc/self/status`).
fn rss_kib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// `blocks` rows of `width` uniform random actions in [-1, 1] (ChaCha8, seed 0).
fn random_actions(blocks: usize, width: usize) -> Vec<Vec<f32>> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    (0..blocks)
        .map(|_| {
            (0..width)
                .map(|_| rng.random_range(-1.0f32..=1.0))
                .collect()
        })
        .collect()
}

/// Times `repeats` samples of `step` (one call = one env step, returning the episodes it
/// ended), each of at least `batch` calls and `min_seconds`.
fn timed(case: &Case, mut step: impl FnMut() -> u64) -> (Vec<Sample>, u64) {
    let per = case.physics_per_step();
    let batch = case.physics_steps.div_ceil(per).max(1);
    let mut samples = Vec::new();
    let mut episodes = 0;
    for _ in 0..case.repeats.max(1) {
        let cpu0 = cpu_seconds();
        let start = Instant::now();
        let mut calls = 0u64;
        loop {
            for _ in 0..batch {
                episodes += step();
            }
            calls += batch;
            if start.elapsed().as_secs_f64() >= case.min_seconds || case.cancel.is_cancelled() {
                break;
            }
        }
        let wall_s = start.elapsed().as_secs_f64();
        let cpu_s = cpu_seconds() - cpu0;
        let env_steps = match case.layer {
            Layer::Vector => calls * case.num_envs as u64,
            _ => calls,
        };
        samples.push(Sample {
            env_steps,
            physics_steps: calls * per,
            wall_s,
            cpu_s,
        });
    }
    (samples, episodes)
}

/// Measures `case` on its workload's configuration (see the module doc).
pub fn run(case: &Case) -> Result<Report, ConfigError> {
    let config = case.workload.config(case.backend, case.substeps);
    run_config(case, config, None)
}

/// Measures `case` on `config` (its scenario, backend and substeps instead of the workload's;
/// the workload gives the actions) with `inner`, the loop of the action modes that need one.
pub fn run_config(
    case: &Case,
    config: EnvConfig,
    inner: Option<&InnerLoop>,
) -> Result<Report, ConfigError> {
    crate::limits::count("num_envs", case.num_envs, crate::limits::MAX_NUM_ENVS)?;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = case.threads {
        builder = builder.num_threads(t);
    }
    if let Some(t) = case.threads {
        crate::limits::count("threads", t, crate::limits::MAX_NUM_ENVS)?;
    }
    let pool = builder
        .build()
        .map_err(|e| ConfigError::invalid("threads", e.to_string()))?;
    let mut case = case.clone();
    case.substeps = config.substeps;
    case.backend = config.sim.plant.backend;
    if case.layer != Layer::Vector {
        case.num_envs = 1;
    }
    pool.install(|| {
        let threads = rayon::current_num_threads();
        let (samples, episodes, world_size, kib_per_env) = match case.layer {
            Layer::Simulator => {
                if case.workload.actions != Actions::Hover {
                    return Err(ConfigError::invalid(
                        "workload",
                        format!(
                            "the simulator layer flies the hover wrench only, not {:?}'s random actions",
                            case.workload.name
                        ),
                    ));
                }
                let mut sim_config = SimConfig::default();
                sim_config.plant.backend = case.backend;
                let mut sim = Simulator::new(sim_config, config.scenario.clone())?;
                let hover = sim.nominal_params().m * sim.nominal_params().g;
                sim.reset(0);
                let (s, e) = timed(&case, || {
                    sim.step(Command::Wrench([hover, 0.0, 0.0, 0.0]));
                    0
                });
                (s, e, 0, None)
            }
            Layer::Env => {
                let mut env = QuadEnv::with_inner_loop(config.clone(), inner.cloned())?;
                env.reset(Some(0));
                let acts: Vec<[f64; ACT_DIM]> = match case.workload.actions {
                    Actions::Hover => vec![env.hover_action()],
                    Actions::Random => random_actions(ACTION_BLOCK, ACT_DIM)
                        .into_iter()
                        .map(|a| std::array::from_fn(|j| a[j] as f64))
                        .collect(),
                };
                let mut i = 0;
                let (s, e) = timed(&case, || {
                    let r = env.step(&acts[i % acts.len()]).expect("valid action");
                    i += 1;
                    if r.terminated || r.truncated {
                        env.reset(None);
                        1
                    } else {
                        0
                    }
                });
                (s, e, 0, None)
            }
            Layer::Vector => {
                let n = case.num_envs;
                let before = rss_kib();
                let mut venv = VecEnv::new(config.clone(), n, inner)?;
                if let Some(ws) = case.world_size {
                    venv = venv.with_world_size(ws)?;
                }
                let kib = match (before, rss_kib()) {
                    (Some(a), Some(b)) => Some((b - a) / n as f64),
                    _ => None,
                };
                venv.reset(Some(0));
                let acts: Vec<Vec<f32>> = match case.workload.actions {
                    Actions::Hover => {
                        let hover = venv.envs()[0].hover_action();
                        vec![(0..n).flat_map(|_| hover.map(|x| x as f32)).collect()]
                    }
                    Actions::Random => random_actions((ACTION_BLOCK / n).clamp(1, 64), n * ACT_DIM),
                };
                let mut i = 0;
                let (s, e) = timed(&case, || {
                    venv.step(&acts[i % acts.len()]).expect("valid actions");
                    i += 1;
                    venv.terminated()
                        .iter()
                        .zip(venv.truncated())
                        .filter(|(a, b)| **a || **b)
                        .count() as u64
                });
                (s, e, venv.world_size(), kib)
            }
        };
        Ok(Report {
            case: case.clone(),
            threads,
            world_size,
            samples,
            episodes,
            kib_per_env,
        })
    })
}

/// `r` as `1.23 M` or `456 k`.
pub fn format_rate(r: f64) -> String {
    if r >= 1e6 {
        format!("{:.2} M", r / 1e6)
    } else {
        format!("{:.0} k", r / 1e3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_layer_reports_whole_env_steps_and_finite_rates() {
        for (layer, workload) in [
            (Layer::Simulator, Workload::flight()),
            (Layer::Env, Workload::ground()),
            (Layer::Vector, Workload::ground()),
            (Layer::Vector, Workload::flight()),
        ] {
            let case = Case {
                substeps: 2,
                num_envs: 3,
                threads: Some(1),
                physics_steps: 50,
                repeats: 2,
                ..Case::new(layer, workload)
            };
            let r = run(&case).unwrap();
            assert_eq!(r.samples.len(), 2);
            for s in &r.samples {
                let per = match layer {
                    Layer::Simulator => 1,
                    Layer::Env => 2,
                    Layer::Vector => 6,
                };
                assert!(s.physics_steps >= 50 && s.physics_steps % per == 0);
                assert!(s.wall_s > 0.0);
            }
            assert!(r.physics_steps_per_s().is_finite() && r.physics_steps_per_s() > 0.0);
            assert_eq!(r.world_size > 0, layer == Layer::Vector);
        }
    }

    #[test]
    fn the_simulator_layer_has_no_random_actions() {
        assert!(run(&Case::new(Layer::Simulator, Workload::ground())).is_err());
        assert!(Workload::named("no such scenario").is_err());
        assert_eq!(Workload::named("hover").unwrap().actions, Actions::Hover);
    }
}
