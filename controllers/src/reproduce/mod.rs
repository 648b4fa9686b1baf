//! The paper's comparison, flown: the four SMCs (Table 2 gains) and the PID and SE(3)
//! baselines through every paper scenario, on the chosen plant and on the paper's simplified
//! model, as [`Results`] (`results.json`) and the time series behind the figures ([`Series`]).
//!
//! Kept in the library (not in the example) so that Rust users, the Python front end and the
//! `reproduce` example get the same numbers.
//!
//! # Sections
//!
//! * **Candidates for the main section**, in order of faithfulness to the paper
//!   ([`CANDIDATES`]): `literal` (eq 26–27 as printed: `U1 = Uz`, no tilt clamp), `tilt_limit`
//!   (the same with `|φd|, |θd|` clamped, docs/PAPER.md §2's option), `tilt_compensated`
//!   (clamp, `U1 = Uz/(cos φ cos θ)`, eq 27 with the measured yaw). Each flies with the
//!   divergence stops (tilt past 90°: the thrust points below the horizon and the paper's
//!   decoupled attitude model no longer describes the vehicle; an error past π rad (ψ: 4π) or
//!   10 m). The main section is the first candidate whose every flight completes; the
//!   candidates flown before it stay in `variants`.
//! * `literal_no_stop`: the flights the literal cascade stopped, flown again without the tilt
//!   and error bounds, stopped only by a runaway ([`StopConditions::runaway`]: a non-finite
//!   state or a body rate past [`crate::runner::RUNAWAY_BODY_RATE`]), to show what happens past
//!   the stop. Without the body-rate bound a runaway may overflow one integrator (NaN) and not
//!   another (rapier's state came back finite from 10⁶⁷ rad/s) and count as completed.
//! * `simplified`: the literal cascade on the paper's simplified model
//!   ([`crate::paper_model`]), every scenario: the project's own independent check of the
//!   controllers, and the measurement of what the rigid body adds.
//! * `exp_inv_eps`: SSF-SMC and MSMC with the printed smooth-signum boundary `δ² = e^(−1/ε)`
//!   in the main section's cascade (Table 3's two scenarios).
//! * `ideal` (only when the main section flies with rotor limits): the main set-up with ideal
//!   actuation, to show how the ranking changes with the limits.
//!
//! **Choice**: the reproduction flies *without* the ground collider. The paper's model
//! (eqs 12–23) has no ground reaction; with the collider, the attitude loops' first command
//! (S-SMC asks `U2 ≈ −460 N` at t = 0) rolls the airframe on its edge and the contact throws it
//! up, which changes every hover number. [`ReproduceOptions::ground`] turns it back on.

mod paper;
mod results;
mod summary;

pub use paper::{yaw_ise_theory, PaperRow, Table3Row, PAPER_TABLE3};
pub use results::{
    Channels, Controls, FlightResult, Meta, OrderedMap, Results, ScenarioTable, Series,
    VariantSection,
};

use quadsmc_env::{ActuatorMode, BackendKind, Scenario, SimConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::str::FromStr;
use std::time::Instant;

use crate::allocation::OutputMode;
use crate::cascade::{CascadeOptions, Eq27Yaw, ThrustMode};
use crate::convergence::ConvergenceOptions;
use crate::error::{positive, ControlError};
use crate::metrics::{FlightMetrics, MetricOptions};
use crate::paper_model::{fly_paper_model_observed, PaperInstant};
use crate::presets::SmcGains;
use crate::reaching::{LawKind, SmoothSignBoundary};
use crate::runner::{Flight, FlightJob, FlightOptions, Record, StopConditions, StopReason};
use crate::spec::ControllerSpec;

/// Candidate set-ups of the main section, most faithful first.
pub const CANDIDATES: [&str; 3] = ["literal", "tilt_limit", "tilt_compensated"];

/// Physics steps between two samples of a [`Series`] (10 ms at 1 kHz).
pub const SERIES_EVERY: usize = 10;

/// The full-rate window of [`Series::zoom_wrench`], s: a steady part of every scenario.
pub const ZOOM_WINDOW: (f64, f64) = (10.0, 10.25);

/// What drives the rotors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuation {
    /// The wrench `U1..U4` applied as commanded, unlimited: the paper's model.
    #[default]
    Ideal,
    /// Rotor speeds clamped to `[0, ω_max]` (prioritised allocation of the wrench).
    Rotors,
}

quadsmc_env::named_enum!(Actuation {
    Ideal => "ideal",
    Rotors => "rotors",
});

impl Actuation {
    /// The actuator mode that realises it.
    fn mode(&self) -> ActuatorMode {
        match self {
            Actuation::Ideal => ActuatorMode::Wrench,
            Actuation::Rotors => ActuatorMode::RotorSpeeds,
        }
    }

    /// The actuation an actuator mode realises (the inverse of [`Self::mode`]).
    fn of_mode(mode: ActuatorMode) -> Self {
        match mode {
            ActuatorMode::Wrench => Actuation::Ideal,
            ActuatorMode::RotorSpeeds => Actuation::Rotors,
        }
    }
}

/// Any case, surrounding blanks ignored; the actuator modes' names (`wrench`, `rotor_speeds`)
/// are accepted too.
impl FromStr for Actuation {
    type Err = ControlError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let n = s.trim().to_ascii_lowercase();
        Self::from_name(&n)
            .or_else(|| ActuatorMode::from_name(&n).map(Self::of_mode))
            .ok_or_else(|| ControlError::unknown("actuation", s, &Self::NAMES))
    }
}

/// What to fly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReproduceOptions {
    /// Rigid-body backend of the simulator flights.
    pub backend: BackendKind,
    /// Ground collider on (see the module documentation; off by default).
    pub ground: bool,
    /// Scenario preset names (all eight by default).
    pub scenarios: Vec<String>,
    /// Controller keys out of [`ControllerSpec::NAMES`] (all six by default).
    pub controllers: Vec<String>,
    /// What drives the rotors: the paper's ideal wrench or speed-limited rotors.
    pub actuation: Actuation,
    /// Seed of the noise stream of scenarios that do not fix one (`noise` fixes 23341).
    pub seed: u64,
    /// Sliding-mode gains replacing Table 2's, per controller key (e.g. PSO-tuned).
    pub gains: OrderedMap<SmcGains>,
    /// `|φd|, |θd|` clamp of the `tilt_limit` and `tilt_compensated` candidates, rad.
    pub tilt_limit: f64,
    /// Fly the `literal_no_stop`, `simplified` and `exp_inv_eps` sections.
    pub variants: bool,
    /// Record the main section's [`Series`].
    pub series: bool,
    /// Add the convergence study ([`crate::convergence`]): the controllers' hover flown at
    /// 1, 2, 4 and 10 kHz physics on both backends, controller at 1 kHz.
    pub convergence: bool,
    /// How the errors are scored (ISE, MSE, step figures, chattering).
    pub metrics: MetricOptions,
    /// Polled between flights and inside the simulator flights: a cancelled run returns
    /// [`ControlError::Interrupted`]. Never serialised.
    #[serde(skip)]
    pub cancel: quadsmc_env::Cancel,
}

impl ReproduceOptions {
    /// The keywords of Python's `_core.reproduce` (every field), in declaration order; a test
    /// checks them against the struct's fields.
    pub const KEYWORDS: [&'static str; 12] = [
        "backend",
        "ground",
        "scenarios",
        "controllers",
        "actuation",
        "seed",
        "gains",
        "tilt_limit",
        "variants",
        "series",
        "convergence",
        "metrics",
    ];
}

impl Default for ReproduceOptions {
    fn default() -> Self {
        Self {
            backend: BackendKind::Rapier,
            ground: false,
            scenarios: Scenario::PRESETS.iter().map(|s| s.to_string()).collect(),
            controllers: ControllerSpec::NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            actuation: Actuation::Ideal,
            seed: 0,
            gains: OrderedMap::default(),
            // 34°: above the ≈ 25° the fastest trajectory (input_variation, 4.5 m/s² of
            // horizontal acceleration) needs, below the 90° where the thrust stops lifting.
            tilt_limit: 0.6,
            variants: true,
            series: true,
            convergence: true,
            metrics: MetricOptions::default(),
            cancel: quadsmc_env::Cancel::never(),
        }
    }
}

impl ReproduceOptions {
    /// Checks the options before anything flies: the metric options, a positive `tilt_limit`,
    /// at least one scenario, known controller keys, and gains only for SMC keys, of their law
    /// and valid. Scenario names are checked when [`run`] builds the presets.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.metrics.validate()?;
        positive("tilt_limit", self.tilt_limit)?;
        if self.scenarios.is_empty() {
            return Err(ControlError::invalid("scenarios", "is empty"));
        }
        if self.controllers.is_empty() {
            return Err(ControlError::invalid("controllers", "is empty"));
        }
        for c in &self.controllers {
            controller_key(c)?;
        }
        for (k, g) in &self.gains.0 {
            let law = controller_key(k)?.1.ok_or_else(|| {
                ControlError::invalid("gains", format!("`{k}` takes no SMC gains"))
            })?;
            if g.law != law {
                return Err(ControlError::invalid(
                    format!("gains.{k}"),
                    format!("are {} gains", g.law.name()),
                ));
            }
            g.validate()?;
        }
        Ok(())
    }

    fn sim(&self) -> SimConfig {
        let mut sim = SimConfig::default();
        sim.plant.backend = self.backend;
        sim.plant.ground = self.ground;
        sim.actuator.mode = self.actuation.mode();
        sim
    }

    /// The gains flown for an SMC key.
    fn smc_gains(&self, key: &str, law: LawKind) -> SmcGains {
        self.gains
            .get(key)
            .cloned()
            .unwrap_or_else(|| SmcGains::paper(law))
    }
}

/// The normalised key of a controller name and its law (`None` for `pid`, `se3`).
fn controller_key(name: &str) -> Result<(&'static str, Option<LawKind>), ControlError> {
    let n = name.trim().to_ascii_lowercase().replace('_', "-");
    let i = ControllerSpec::NAMES
        .iter()
        .position(|k| *k == n)
        .ok_or_else(|| ControlError::unknown("controller", name, &ControllerSpec::NAMES))?;
    Ok((ControllerSpec::NAMES[i], LawKind::ALL.get(i).copied()))
}

/// A set-up of the flights of one section.
#[derive(Clone, Debug)]
struct Setup {
    name: &'static str,
    description: String,
    /// `None`: the paper's simplified model instead of the simulator.
    simulator: bool,
    cascade: CascadeOptions,
    stop: StopConditions,
    boundary: Option<SmoothSignBoundary>,
    /// Actuation other than the options' (the `ideal` comparison of a `rotors` run).
    actuation: Option<Actuation>,
}

fn divergence_stops() -> StopConditions {
    StopConditions {
        max_impact_speed: None,
        ..StopConditions::divergence()
    }
}

fn candidate(name: &str, tilt_limit: f64) -> Setup {
    let (name, description, cascade) = match name {
        "literal" => (
            "literal",
            "The paper's cascade as printed (eqs 26-27: U1 = Uz, no clamp on the attitude \
             set-points, zero set-point rates), stopped when the tilt passes 90 deg or an error \
             passes pi rad (psi: 4 pi) or 10 m."
                .to_string(),
            CascadeOptions::paper(),
        ),
        "tilt_limit" => (
            "tilt_limit",
            format!(
                "The paper's cascade with the roll and pitch set-points clamped to \
                 {tilt_limit} rad ({:.0} deg) (docs/PAPER.md §2's tilt limit); same stops.",
                tilt_limit.to_degrees()
            ),
            CascadeOptions {
                tilt_limit: Some(tilt_limit),
                ..CascadeOptions::paper()
            },
        ),
        _ => (
            "tilt_compensated",
            format!(
                "Set-points clamped to {tilt_limit} rad, thrust U1 = Uz/(cos phi cos theta), \
                 eq 27 rotated by the measured yaw; same stops."
            ),
            CascadeOptions {
                thrust: ThrustMode::TiltCompensated,
                tilt_limit: Some(tilt_limit),
                eq27_yaw: Eq27Yaw::Measured,
                ..CascadeOptions::paper()
            },
        ),
    };
    Setup {
        name,
        description,
        simulator: true,
        cascade,
        stop: divergence_stops(),
        boundary: None,
        actuation: None,
    }
}

/// One flight to fly.
struct Job<'a> {
    setup: &'a Setup,
    scenario: &'a Scenario,
    key: &'static str,
    law: Option<LawKind>,
    series: bool,
}

/// Everything [`run`] returns: the results and the main section's time series.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reproduction {
    /// What `results.json` holds.
    pub results: Results,
    /// One per flight of the main section (empty with `series: false`).
    pub series: Vec<Series>,
}

impl Reproduction {
    /// `results.json`'s text (the series are not in it).
    pub fn to_json(&self) -> String {
        self.results.to_json()
    }
}

impl Results {
    /// `results.json`'s text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("results serialise")
    }
}

fn tilt_of(phi: f64, theta: f64) -> f64 {
    (phi.cos() * theta.cos()).clamp(-1.0, 1.0).acos()
}

fn series_of(job: &Job, f: &Flight) -> Series {
    let n = f.samples.len();
    let mut s = Series {
        scenario: job.scenario.name.clone(),
        controller: job.key.to_string(),
        dt: f.signals.dt * SERIES_EVERY as f64,
        t: Vec::with_capacity(n),
        ..Default::default()
    };
    for p in &f.samples {
        s.t.push(p.time);
        let x = p.truth.outputs();
        let target = [
            p.setpoint[0],
            p.setpoint[1],
            p.reference.yaw[0],
            p.reference.position[0],
            p.reference.position[1],
            p.reference.position[2],
        ];
        for i in 0..6 {
            s.outputs[i].push(x[i]);
            s.targets[i].push(target[i]);
        }
    }
    // Block means over each sample's 10 physics steps: a 500 Hz switching sampled every 10th
    // step would alias into a false constant offset; its mean is what the vehicle feels (the
    // switching itself is in the zoom window).
    let sig = &f.signals;
    for p in &f.samples {
        let k = (p.time / sig.dt).round() as usize;
        let b = (k + SERIES_EVERY).min(sig.len());
        let mean = |v: &[f64]| v[k..b].iter().sum::<f64>() / (b - k).max(1) as f64;
        for i in 0..4 {
            s.wrench[i].push(mean(&sig.wrench[i]));
            s.rotor_speeds[i].push(mean(&sig.rotor_speeds[i]));
        }
    }
    let dt = f.signals.dt;
    let a = ((ZOOM_WINDOW.0 / dt).round() as usize).min(f.signals.len());
    let b = ((ZOOM_WINDOW.1 / dt).round() as usize).min(f.signals.len());
    s.zoom_t = (a..b).map(|k| k as f64 * dt).collect();
    for i in 0..4 {
        s.zoom_wrench[i] = f.signals.wrench[i][a..b].to_vec();
    }
    s
}

fn fly_job(
    job: &Job,
    opts: &ReproduceOptions,
    sim: &SimConfig,
) -> Result<(FlightResult, Option<Series>), ControlError> {
    let spec = match job.law {
        Some(law) => {
            let mut gains = opts.smc_gains(job.key, law);
            if let Some(b) = job.setup.boundary {
                gains.boundary = b;
            }
            ControllerSpec::Smc {
                gains,
                cascade: job.setup.cascade,
            }
        }
        None => ControllerSpec::by_name(job.key)?,
    };
    let mut sim = *sim;
    if let Some(a) = job.setup.actuation {
        sim.actuator.mode = a.mode();
    }
    let sim = &sim;
    if job.setup.simulator {
        let f = FlightJob {
            sim: *sim,
            scenario: job.scenario.clone(),
            controller: spec,
            options: FlightOptions {
                stop: job.setup.stop,
                seed: opts.seed,
                record: Record::Every(SERIES_EVERY),
                cancel: opts.cancel,
                ..Default::default()
            },
        }
        .fly()?;
        let m = f.metrics(&opts.metrics);
        let max_tilt = f
            .samples
            .iter()
            .map(|p| tilt_of(p.truth.euler[0], p.truth.euler[1]))
            .chain(match &f.stop {
                Some(StopReason::Tilt { tilt }) => Some(*tilt),
                _ => None,
            })
            .fold(0.0, f64::max);
        let mut r = FlightResult::new(&m, f.stop.clone(), f.time_flown(), f.completed(), max_tilt);
        let after = (1.0 / f.signals.dt).round() as usize;
        r.min_thrust = f.signals.wrench[0]
            .iter()
            .skip(after)
            .copied()
            .reduce(f64::min);
        r.max_setpoint = f
            .samples
            .iter()
            .map(|p| p.setpoint[0].abs().max(p.setpoint[1].abs()))
            .fold(0.0, f64::max);
        let s = job.series.then(|| series_of(job, &f));
        Ok((r, s))
    } else {
        let mut c = spec.build(&sim.nominal, job.scenario, OutputMode::Wrench)?;
        let (mut max_tilt, mut min_thrust, mut max_setpoint) = (0.0f64, f64::INFINITY, 0.0f64);
        let s = fly_paper_model_observed(
            c.as_mut(),
            job.scenario,
            &sim.nominal,
            sim.physics_dt,
            opts.seed,
            &mut |i: PaperInstant<'_>| {
                max_tilt = max_tilt.max(tilt_of(i.outputs[0], i.outputs[1]));
                let sp = i.output.setpoint;
                max_setpoint = max_setpoint.max(sp[0].abs().max(sp[1].abs()));
                if i.time >= 1.0 {
                    min_thrust = min_thrust.min(i.output.wrench[0]);
                }
            },
        )?;
        let n = (job.scenario.duration / s.dt).round() as usize;
        let completed = s.len() == n;
        let m = FlightMetrics::compute(&s.errors, &s.wrench, &s.rotor_speeds, s.dt, &opts.metrics);
        let stop = (!completed).then_some(StopReason::NonFinite);
        let mut r = FlightResult::new(&m, stop, s.len() as f64 * s.dt, completed, max_tilt);
        r.min_thrust = min_thrust.is_finite().then_some(min_thrust);
        r.max_setpoint = max_setpoint;
        Ok((r, None))
    }
}

type Flown = Vec<(FlightResult, Option<Series>)>;

fn fly_all(jobs: &[Job], opts: &ReproduceOptions, sim: &SimConfig) -> Result<Flown, ControlError> {
    jobs.par_iter()
        .map(|j| {
            if opts.cancel.is_cancelled() {
                return Err(ControlError::Interrupted);
            }
            fly_job(j, opts, sim)
        })
        .collect()
}

/// The flights of each set-up, grouped by set-up name, scenarios and controllers in job order.
fn tables_of(jobs: &[Job], flown: &Flown) -> OrderedMap<ScenarioTable> {
    let mut t = OrderedMap::<ScenarioTable>::default();
    for (j, (r, _)) in jobs.iter().zip(flown) {
        t.entry(j.setup.name)
            .entry(&j.scenario.name)
            .0
            .push((j.key.to_string(), r.clone()));
    }
    t
}

type Controllers = Vec<(&'static str, Option<LawKind>)>;

fn jobs<'a>(
    setup: &'a Setup,
    scenarios: &'a [Scenario],
    controllers: &Controllers,
    keep: impl Fn(&Scenario, &'static str) -> bool,
    series: bool,
) -> Vec<Job<'a>> {
    let mut v = Vec::new();
    for s in scenarios {
        for &(key, law) in controllers {
            if keep(s, key) {
                v.push(Job {
                    setup,
                    scenario: s,
                    key,
                    law,
                    series,
                });
            }
        }
    }
    v
}

/// Flies the reproduction (flights in parallel, results in a fixed order, bit for bit the
/// same for the same options apart from `meta.wall_time_s`).
pub fn run(opts: &ReproduceOptions) -> Result<Reproduction, ControlError> {
    opts.validate()?;
    let start = Instant::now();
    let scenarios: Vec<Scenario> = opts
        .scenarios
        .iter()
        .map(|n| Scenario::preset(n))
        .collect::<Result<_, _>>()?;
    let mut controllers: Controllers = Vec::new();
    for c in &opts.controllers {
        let k = controller_key(c)?;
        if !controllers.contains(&k) {
            controllers.push(k);
        }
    }
    // The paper's order, whatever order they were asked in.
    controllers.sort_by_key(|(k, _)| ControllerSpec::NAMES.iter().position(|n| n == k));
    let sim = opts.sim();

    let mut variants = OrderedMap::<VariantSection>::default();
    let mut flights = 0;
    let mut tried = Vec::new();
    let mut main = None;
    let mut literal_stopped: Vec<(String, &'static str)> = Vec::new();
    for (ci, name) in CANDIDATES.iter().enumerate() {
        let setup = candidate(name, opts.tilt_limit);
        let js = jobs(&setup, &scenarios, &controllers, |_, _| true, opts.series);
        let flown = fly_all(&js, opts, &sim)?;
        flights += js.len();
        let done = flown.iter().filter(|(r, _)| r.completed).count();
        if *name == "literal" {
            literal_stopped = js
                .iter()
                .zip(&flown)
                .filter(|(_, (r, _))| !r.completed)
                .map(|(j, _)| (j.scenario.name.clone(), j.key))
                .collect();
        }
        tried.push(format!("{name}: {done} of {} flights completed", js.len()));
        let table = tables_of(&js, &flown).0.remove(0).1;
        let last = ci + 1 == CANDIDATES.len();
        let all_done = done == js.len();
        if all_done || last {
            let series: Vec<Series> = flown.into_iter().filter_map(|(_, s)| s).collect();
            drop(js);
            main = Some((setup, table, series, all_done));
            break;
        }
        variants.0.push((
            name.to_string(),
            VariantSection {
                description: setup.description.clone(),
                scenarios: table,
            },
        ));
    }
    let (main_setup, main_table, series, all_done) = main.expect("at least one candidate");
    let main_reason = if all_done {
        format!(
            "The first of the candidates ({}), in order of faithfulness to the paper, whose \
             every flight reaches the scenario's end: {}.",
            CANDIDATES.join(", "),
            tried.join("; ")
        )
    } else {
        format!(
            "No candidate ({}) completes every flight ({}); the main section is the last, \
             its stopped flights marked.",
            CANDIDATES.join(", "),
            tried.join("; ")
        )
    };

    if opts.variants {
        let no_stop = Setup {
            name: "literal_no_stop",
            description: "The literal cascade's stopped flights flown again without the tilt \
                          and error bounds, stopped only by a runaway (a non-finite state or a \
                          body rate past 1e4 rad/s): what happens past the stop."
                .into(),
            stop: StopConditions::runaway(),
            ..candidate("literal", opts.tilt_limit)
        };
        let simplified = Setup {
            name: "simplified",
            description: "The literal cascade on the paper's simplified Euler-angle model \
                          (eqs 12-17, semi-implicit Euler at 1 ms, ideal actuation, no ground; \
                          controllers/src/paper_model.rs), stopped only by a non-finite state."
                .into(),
            simulator: false,
            stop: StopConditions::none(),
            ..candidate("literal", opts.tilt_limit)
        };
        let exp = Setup {
            name: "exp_inv_eps",
            description: format!(
                "SSF-SMC and MSMC with the smooth-signum boundary as printed, \
                 delta^2 = exp(-1/eps), in the main section's set-up ({}).",
                main_setup.name
            ),
            boundary: Some(SmoothSignBoundary::ExpInvEps),
            ..main_setup.clone()
        };
        let ideal = Setup {
            name: "ideal",
            description: format!(
                "The main section's set-up ({}) with ideal actuation (the wrench as commanded, \
                 as the paper): the rankings without rotor limits.",
                main_setup.name
            ),
            actuation: Some(Actuation::Ideal),
            ..main_setup.clone()
        };
        let mut js = jobs(
            &no_stop,
            &scenarios,
            &controllers,
            |s, k| literal_stopped.iter().any(|(n, c)| *n == s.name && *c == k),
            false,
        );
        js.extend(jobs(
            &simplified,
            &scenarios,
            &controllers,
            |_, _| true,
            false,
        ));
        js.extend(jobs(
            &exp,
            &scenarios,
            &controllers,
            |s, k| {
                matches!(s.name.as_str(), "hover" | "circle_disturbed")
                    && matches!(k, "ssf-smc" | "msmc")
            },
            false,
        ));
        if opts.actuation != Actuation::Ideal {
            js.extend(jobs(&ideal, &scenarios, &controllers, |_, _| true, false));
        }
        let flown = fly_all(&js, opts, &sim)?;
        flights += js.len();
        let tables = tables_of(&js, &flown);
        for setup in [&no_stop, &simplified, &exp, &ideal] {
            if let Some(t) = tables.get(setup.name) {
                variants.0.push((
                    setup.name.to_string(),
                    VariantSection {
                        description: setup.description.clone(),
                        scenarios: t.clone(),
                    },
                ));
            }
        }
    }

    let smc_keys = controllers.iter().filter_map(|&(k, l)| l.map(|l| (k, l)));
    let gains = OrderedMap(
        smc_keys
            .clone()
            .map(|(k, l)| (k.to_string(), opts.smc_gains(k, l)))
            .collect(),
    );
    let gains_source = OrderedMap(
        smc_keys
            .clone()
            .map(|(k, _)| {
                let src = if opts.gains.get(k).is_some() {
                    "tuned"
                } else {
                    "table2"
                };
                (k.to_string(), src.to_string())
            })
            .collect(),
    );
    let table2 = OrderedMap(
        smc_keys
            .clone()
            .filter(|(k, _)| opts.gains.get(k).is_some())
            .map(|(k, l)| (k.to_string(), SmcGains::paper(l)))
            .collect(),
    );
    let paper = OrderedMap(
        smc_keys
            .map(|(k, l)| (k.to_string(), PAPER_TABLE3[l as usize].into()))
            .collect(),
    );
    let convergence = if opts.convergence {
        Some(crate::convergence::study(&ConvergenceOptions {
            controllers: opts.controllers.clone(),
            seed: opts.seed,
            ..ConvergenceOptions::default()
        })?)
    } else {
        None
    };
    let results = Results {
        meta: Meta {
            main: main_setup.name.to_string(),
            main_description: main_setup.description.clone(),
            main_reason,
            backend: opts.backend.name().to_string(),
            ground: opts.ground,
            actuation: opts.actuation.name().to_string(),
            physics_hz: 1.0 / sim.physics_dt,
            control_hz: 1.0 / sim.physics_dt,
            gains_source,
            seed: opts.seed,
            version: env!("CARGO_PKG_VERSION").to_string(),
            wall_time_s: start.elapsed().as_secs_f64(),
            flights,
        },
        scenarios: main_table,
        variants,
        paper,
        gains,
        table2,
        convergence,
    };
    Ok(Reproduction { results, series })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actuation_names_aliases_and_error() {
        assert_eq!(Actuation::NAMES, ["ideal", "rotors"]);
        for a in [Actuation::Ideal, Actuation::Rotors] {
            assert_eq!(a.name().parse::<Actuation>().unwrap(), a);
            assert_eq!(
                serde_json::to_string(&a).unwrap(),
                format!("\"{}\"", a.name())
            );
            assert_eq!(Actuation::of_mode(a.mode()), a);
        }
        assert_eq!(" Wrench ".parse::<Actuation>().unwrap(), Actuation::Ideal);
        assert_eq!(
            "ROTOR_SPEEDS".parse::<Actuation>().unwrap(),
            Actuation::Rotors
        );
        let e = "magic".parse::<Actuation>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown actuation `magic` (expected one of: ideal, rotors)"
        );
    }
}
