//! [`TuneOptions`]: a tuning run's settings by name, as the front ends take them (the `tune`
//! example, Python's `quadsmc.tuning.tune` and `quadsmc tune`), built into a
//! [`TuningProblem`] and a [`PsoConfig`] in one place so that every front end has the same
//! defaults (the paper's, docs/PAPER.md §4) and the same errors.

use serde::{Deserialize, Serialize};

use quadsmc_env::{ActuatorMode, BackendKind, Scenario, SimOptions, WindOverride};

use super::{
    tune_with_on, BoundaryHandling, Cost, Executor, Local, Observer, PsoConfig, TuneMethod,
    TuningError, TuningProblem, TuningResult,
};
use crate::cascade::CascadeOptions;
use crate::presets::SmcGains;
use crate::reaching::LawKind;

/// Everything that defines a tuning run except the scenario. Defaults are the paper's settings
/// (Section 5): MSMC, 200 particles × 50 iterations, every gain in `[0, 500]`, w = 0.8,
/// c1 = 0.8, c2 = 1.2, no velocity clamp, absorbing bounds, the scenario's cost (CF2 with a
/// disturbance, CF1 without), no ground, ideal wrench actuators, seed 0. The backend defaults to
/// the analytic integrator (the paper's equations of motion; thousands of flights run in
/// seconds).
///
/// ```
/// use quadsmc_controllers::tuning::TuneOptions;
/// use quadsmc_env::Scenario;
/// let opts: TuneOptions = serde_json::from_str(r#"{"particles": 4, "iterations": 2, "duration": 0.5}"#)?;
/// let (problem, pso) = opts.build(Scenario::preset("hover")?)?;
/// assert_eq!(pso.particles, 4);
/// assert_eq!(problem.dims(), pso.dims());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TuneOptions {
    /// The sliding-mode controller whose gains are searched (its reaching law; also the
    /// paper's names `smc`, `s-smc`, `ssf-smc`, `msmc`).
    #[serde(deserialize_with = "law_by_name")]
    pub controller: LawKind,
    /// The cascade the gains fly in (`None`: the actuator's, [`TuneOptions::cascade_or_default`]:
    /// the paper's for the ideal wrench, [`CascadeOptions::rotor`] for rotor speeds).
    #[serde(deserialize_with = "cascade_by_name")]
    pub cascade: Option<CascadeOptions>,
    /// Further scenarios (preset names or scenario files) every evaluation flies after the
    /// main one; the cost is the mean over the set ([`TuningProblem::extra_scenarios`]).
    /// `"paper"` stands for the eight paper scenarios (those not already in the set).
    pub extra_scenarios: Vec<String>,
    /// The cost; `None` is the paper's for the scenario ([`Cost::for_scenario`]).
    #[serde(deserialize_with = "cost_by_name")]
    pub cost: Option<Cost>,
    /// Swarm size.
    pub particles: usize,
    /// Swarm evaluations, the first being the initial swarm.
    pub iterations: usize,
    /// Seed of the swarm's random generator.
    pub seed: u64,
    /// Flight length override, s (`None`: the scenario's).
    pub duration: Option<f64>,
    /// Lower bound of every searched gain.
    pub lower: f64,
    /// Upper bound of every searched gain.
    pub upper: f64,
    /// Bounds `(name, [lo, hi])` of single gains or groups (`lambda`, `k`, `r`), applied in
    /// order after `lower`/`upper`.
    #[serde(rename = "bound", alias = "bounds")]
    pub bounds: Vec<(String, [f64; 2])>,
    /// Inertia weight `w`.
    pub inertia: f64,
    /// Cognitive coefficient `c1`.
    pub cognitive: f64,
    /// Social coefficient `c2`.
    pub social: f64,
    /// Largest velocity component as a fraction of each dimension's range (`None`: unlimited).
    pub velocity_clamp: Option<f64>,
    /// What happens to a particle that leaves the box.
    pub boundary: BoundaryHandling,
    /// Gains (or groups) `(name, value)` held fixed instead of searched, applied in order.
    pub fix: Vec<(String, f64)>,
    /// Put the paper's Table 2 gains in the initial swarm (as particle 0; the first mean of
    /// `cmaes`/`auto`).
    pub warm_start: bool,
    /// Start from these gains instead (an SMC gains `.json` file, of any law: its λ, k and R
    /// are taken), as `warm_start` does.
    pub initial_gains: Option<String>,
    /// How the gains are searched: the paper's PSO (default) or a cold-start method
    /// ([`TuneMethod`]); every method spends at most `particles × iterations` flights.
    pub method: TuneMethod,
    /// Worker threads of the swarm evaluation (`None`: the current rayon pool, one thread per
    /// core unless the caller installed another). The result does not depend on it.
    pub threads: Option<usize>,
    /// Wind over every scenario the gains are flown on (`None`: the scenarios' own). Dryden
    /// turbulence is seeded alike in every evaluation, so the cost stays deterministic.
    pub wind: Option<WindOverride>,
    /// The vehicle and its simulation: `backend` (default the analytic integrator),
    /// `actuator` (ideal wrench `[U1..U4]`, the paper's, or clamped rotor speeds), `omega_max`
    /// (rad/s, `None`: the default rotors' 400), `motor_time_constant` (s, `None`:
    /// instantaneous rotors), `params` (Table 1 overrides by name: the controller's model and
    /// the plant alike), `ground` (off, as in the reproduction: the paper's model has no
    /// ground). The physics rate is the paper's 1 kHz (not a tuning option:
    /// [`TuneOptions::SIM_KEYWORDS`]). Front ends take these at the top level and keep these
    /// defaults for the ones not given; in the serde form `sim` is a whole [`SimOptions`] (a
    /// field it omits takes `SimOptions`' default).
    pub sim: SimOptions,
}

impl Default for TuneOptions {
    fn default() -> Self {
        let pso = PsoConfig::paper(1);
        Self {
            controller: LawKind::ModifiedExponential,
            extra_scenarios: Vec::new(),
            cascade: None,
            cost: None,
            particles: pso.particles,
            iterations: pso.iterations,
            seed: pso.seed,
            duration: None,
            lower: pso.bounds[0][0],
            upper: pso.bounds[0][1],
            bounds: Vec::new(),
            inertia: pso.inertia,
            cognitive: pso.cognitive,
            social: pso.social,
            velocity_clamp: pso.velocity_clamp,
            boundary: pso.boundary,
            fix: Vec::new(),
            warm_start: false,
            initial_gains: None,
            method: TuneMethod::Paper,
            threads: None,
            wind: None,
            sim: SimOptions {
                backend: BackendKind::Analytic,
                actuator: ActuatorMode::Wrench,
                ground: false,
                ..SimOptions::default()
            },
        }
    }
}

impl TuneOptions {
    /// The keywords of `quadsmc.tuning.tune` / `_core.tune` after `controller` and `scenario`
    /// (the option fields, the simulator's at the top level), in signature order. `bound` is
    /// [`TuneOptions::bounds`] as the front ends spell it (a dict in order).
    pub const KEYWORDS: [&'static str; 30] = [
        "controller",
        "backend",
        "actuator",
        "vehicle",
        "omega_max",
        "motor_time_constant",
        "params",
        "extra_scenarios",
        "cascade",
        "ground",
        "aero",
        "wind",
        "cost",
        "particles",
        "iterations",
        "seed",
        "duration",
        "lower",
        "upper",
        "bound",
        "inertia",
        "cognitive",
        "social",
        "velocity_clamp",
        "boundary",
        "fix",
        "warm_start",
        "initial_gains",
        "method",
        "threads",
    ];

    /// The fields of [`SimOptions`] a tuning run takes at the top level: all but
    /// `physics_hz` (the paper's 1 kHz).
    pub const SIM_KEYWORDS: [&'static str; 8] = [
        "backend",
        "actuator",
        "vehicle",
        "omega_max",
        "motor_time_constant",
        "params",
        "ground",
        "aero",
    ];

    /// The validated problem and PSO settings for `scenario`; the error names the offending
    /// option.
    pub fn build(&self, scenario: Scenario) -> Result<(TuningProblem, PsoConfig), TuningError> {
        if let Some(t) = self.threads {
            quadsmc_env::limits::count("threads", t, quadsmc_env::limits::MAX_THREADS)?;
        }
        let law = self.controller;
        let mut problem = TuningProblem::paper(law, scenario, self.sim.backend);
        problem.sim = SimOptions {
            physics_hz: 1.0 / problem.sim.physics_dt,
            ..self.sim.clone()
        }
        .build_for(&problem.scenario)?;
        problem.extra_scenarios = self.load_extra_scenarios(&problem.scenario.name)?;
        if let Some(w) = &self.wind {
            let wind = w.spec()?;
            problem.scenario.wind = wind.clone();
            for s in &mut problem.extra_scenarios {
                s.wind = wind.clone();
            }
        }
        problem.cascade = self.cascade_or_default();
        if let Some(c) = &self.cost {
            problem.cost = c.clone();
        }
        problem.flight.duration = self.duration;
        for (name, value) in &self.fix {
            problem.space = problem.space.clone().fix(name, *value)?;
        }
        let mut pso = problem.pso_config(self.seed);
        pso.particles = self.particles;
        pso.iterations = self.iterations;
        pso.bounds = vec![[self.lower, self.upper]; problem.dims()];
        for (name, range) in &self.bounds {
            for d in problem.space.dimensions(name)? {
                pso.bounds[d] = *range;
            }
        }
        pso.inertia = self.inertia;
        pso.cognitive = self.cognitive;
        pso.social = self.social;
        pso.velocity_clamp = self.velocity_clamp;
        pso.boundary = self.boundary;
        match (&self.initial_gains, self.warm_start) {
            (Some(_), true) => {
                return Err(TuningError::invalid(
                    "initial_gains",
                    "give either initial_gains or warm_start, not both",
                ))
            }
            (Some(path), false) => {
                let g = SmcGains::load(path)
                    .map_err(|e| TuningError::invalid("initial_gains", e.to_string()))?;
                let start = SmcGains { law, ..g };
                pso.initial = vec![problem.space.position(&start)?];
            }
            (None, true) => pso.initial = vec![problem.space.position(&SmcGains::paper(law))?],
            (None, false) => {}
        }
        problem.validate()?;
        pso.validate()?;
        Ok((problem, pso))
    }

    /// The cascade of the run: [`TuneOptions::cascade`], else the paper's for the ideal wrench
    /// and [`CascadeOptions::rotor`] (tilt-compensated thrust, tilt set-points clamped) for
    /// rotor speeds, the cascade the rotor presets fly with.
    pub fn cascade_or_default(&self) -> CascadeOptions {
        self.cascade.unwrap_or(match self.sim.actuator {
            ActuatorMode::Wrench => CascadeOptions::paper(),
            ActuatorMode::RotorSpeeds => CascadeOptions::rotor(),
        })
    }

    /// The scenarios of [`TuneOptions::extra_scenarios`], `"paper"` expanded to the paper's
    /// eight scenarios other than `main` and those already listed.
    fn load_extra_scenarios(&self, main: &str) -> Result<Vec<Scenario>, TuningError> {
        let mut names: Vec<&str> = Vec::new();
        for name in &self.extra_scenarios {
            if name == "paper" {
                names.extend(Scenario::PRESETS.iter().copied());
            } else {
                names.push(name);
            }
        }
        let mut seen = vec![main];
        let mut out = Vec::new();
        for name in names {
            if seen.contains(&name) {
                continue;
            }
            seen.push(name);
            out.push(
                Scenario::load(name)
                    .map_err(|e| TuningError::invalid("extra_scenarios", e.to_string()))?,
            );
        }
        Ok(out)
    }

    /// The thread pool of the run: `None` for the current one.
    pub fn pool(&self) -> Result<Option<rayon::ThreadPool>, TuningError> {
        match self.threads {
            None => Ok(None),
            Some(0) => Err(TuningError::invalid("threads", "must be >= 1, got 0")),
            Some(k) => rayon::ThreadPoolBuilder::new()
                .num_threads(k)
                .build()
                .map(Some)
                .map_err(|e| TuningError::invalid("threads", format!("cannot start {k}: {e}"))),
        }
    }

    /// Tunes `problem` with `pso` (as [`TuneOptions::build`] made them) on
    /// [`TuneOptions::threads`] threads, `observer` seeing the progress.
    pub fn run<O: Observer + Send>(
        &self,
        problem: &TuningProblem,
        pso: &PsoConfig,
        observer: &mut O,
    ) -> Result<TuningResult, TuningError> {
        self.run_on(problem, pso, observer, &mut Local)
    }

    /// [`TuneOptions::run`] with every batch of evaluations flown by `executor` (inside the
    /// pool of [`TuneOptions::threads`], which is [`Local`]'s).
    pub fn run_on<O: Observer + Send>(
        &self,
        problem: &TuningProblem,
        pso: &PsoConfig,
        observer: &mut O,
        executor: &mut (dyn Executor + Send),
    ) -> Result<TuningResult, TuningError> {
        match self.pool()? {
            Some(pool) => {
                pool.install(|| tune_with_on(problem, pso, self.method, observer, executor))
            }
            None => tune_with_on(problem, pso, self.method, observer, executor),
        }
    }
}

/// A value given by name (parsed by `parse`, as the command line and Python spell it) or in its
/// serde form (a map), optionally `None`.
fn by_name_or_form<'de, D, T, E>(
    d: D,
    parse: fn(&str) -> Result<T, E>,
    optional: bool,
) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
    E: std::fmt::Display,
{
    use serde::de::{Error, MapAccess, Visitor};
    struct V<T, E> {
        parse: fn(&str) -> Result<T, E>,
        optional: bool,
    }
    impl<'de, T: Deserialize<'de>, E: std::fmt::Display> Visitor<'de> for V<T, E> {
        type Value = Option<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(if self.optional {
                "a name, a map or None"
            } else {
                "a name or a map"
            })
        }
        fn visit_str<X: Error>(self, v: &str) -> Result<Option<T>, X> {
            (self.parse)(v).map(Some).map_err(X::custom)
        }
        fn visit_none<X: Error>(self) -> Result<Option<T>, X> {
            if self.optional {
                Ok(None)
            } else {
                Err(X::invalid_type(serde::de::Unexpected::Option, &self))
            }
        }
        fn visit_unit<X: Error>(self) -> Result<Option<T>, X> {
            self.visit_none()
        }
        fn visit_some<D2: serde::Deserializer<'de>>(self, d: D2) -> Result<Option<T>, D2::Error> {
            d.deserialize_any(self)
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Option<T>, A::Error> {
            T::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(Some)
        }
    }
    d.deserialize_any(V { parse, optional })
}

fn law_by_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<LawKind, D::Error> {
    by_name_or_form(d, str::parse::<LawKind>, false).map(|v| v.expect("not optional"))
}

fn cascade_by_name<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<CascadeOptions>, D::Error> {
    by_name_or_form(d, CascadeOptions::by_name, true)
}

fn cost_by_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Cost>, D::Error> {
    by_name_or_form(d, str::parse::<Cost>, true)
}
