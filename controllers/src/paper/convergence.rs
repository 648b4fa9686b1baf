//! Convergence in the physics time step: the same flights at several physics rates, on both
//! plant backends, with the controller at a fixed rate.
//!
//! A closed-loop number such as the hover CF1 is only a property of the *controller and plant*
//! once it no longer changes when the plant is integrated more finely. This module flies every
//! controller with its control period fixed (1 kHz by default, the paper's) and its command held
//! (zero-order hold) over several physics steps, at physics rates of 1, 2, 4 and 10 kHz, on
//! the rapier rigid body (first-order, symplectic-Euler-like) and on the analytic Newton–Euler
//! RK4 integrator, and — where its rate equals the control rate — on the paper's simplified
//! Euler-angle model ([`crate::paper::paper_model`]) as a reference row.
//!
//! Reading the rows: between the two backends at the same rate the plant *equations* are the
//! same (the shared force model), so their difference is integration error; between the
//! backends at the finest rate and the simplified model the difference is *model* (full rigid
//! body against the paper's Euler-angle equations); what remains against the paper's value is
//! the controller's own sensitivity and the paper's unstated choices.
//!
//! ```no_run
//! use quadsmc_controllers::convergence::{study, ConvergenceOptions};
//! let s = study(&ConvergenceOptions::default()).unwrap();
//! println!("{}", serde_json::to_string_pretty(&s).unwrap());
//! ```

use quadsmc_env::{BackendKind, Scenario, SimConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::paper_model::{fly_paper_model_observed, PaperInstant};
use crate::cascade::allocation::OutputMode;
use crate::error::ControlError;
use crate::flight::metrics::{Channels, FlightMetrics, MetricOptions};
use crate::flight::runner::{FlightJob, FlightOptions, Record, StopConditions};
use crate::spec::ControllerSpec;

/// The backend name of the simplified-model reference rows.
pub const PAPER_MODEL: &str = "paper_model";

/// What to fly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConvergenceOptions {
    /// A preset name or a scenario file ([`Scenario::load`]); `hover` by default.
    pub scenario: String,
    /// Controllers by name ([`ControllerSpec::by_name`]); all six by default.
    pub controllers: Vec<String>,
    /// Control rate, Hz (1000: the paper's 1 ms). Every physics rate must be a whole multiple.
    pub control_hz: u32,
    /// Physics rates, Hz (1000, 2000, 4000, 10000 by default).
    pub physics_hz: Vec<u32>,
    /// Plant backends (rapier and analytic by default).
    pub backends: Vec<BackendKind>,
    /// Whether to add the simplified-model reference rows. It is integrated at the control rate
    /// only (semi-implicit Euler, one step per control step, as the paper's own model).
    pub paper_model: bool,
    /// Seed of the noise stream, for scenarios with measurement noise.
    pub seed: u64,
}

impl Default for ConvergenceOptions {
    fn default() -> Self {
        Self {
            scenario: "hover".into(),
            controllers: ControllerSpec::NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            control_hz: 1000,
            physics_hz: vec![1000, 2000, 4000, 10000],
            backends: vec![BackendKind::Rapier, BackendKind::Analytic],
            paper_model: true,
            seed: 0,
        }
    }
}

impl ConvergenceOptions {
    /// Checks the options; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.controllers.is_empty() {
            return Err(ControlError::invalid("controllers", "must not be empty"));
        }
        if self.physics_hz.is_empty() && !self.paper_model {
            return Err(ControlError::invalid(
                "physics_hz",
                "must not be empty (or ask for the paper_model rows)",
            ));
        }
        if !self.physics_hz.is_empty() && self.backends.is_empty() {
            return Err(ControlError::invalid("backends", "must not be empty"));
        }
        if self.control_hz == 0 {
            return Err(ControlError::invalid("control_hz", "must be > 0"));
        }
        for &hz in &self.physics_hz {
            if hz == 0 || hz % self.control_hz != 0 {
                return Err(ControlError::invalid(
                    "physics_hz",
                    format!(
                        "{hz} is not a whole multiple of control_hz = {}",
                        self.control_hz
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// One flight of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceRow {
    /// Controller name as given in the options (`msmc`, `pid`, ...).
    pub controller: String,
    /// `rapier`, `analytic` or [`PAPER_MODEL`].
    pub backend: String,
    /// Physics rate, Hz.
    pub physics_hz: u32,
    /// The paper's hovering cost CF1 (eq 52): `10 ISE_φ + 10 ISE_θ + ISE_ψ + Σ_xyz (ISE + 0.5 Mp
    /// + 0.3 ts)`, of the flown part.
    pub cf1: f64,
    /// The disturbed-flight cost CF2 (eq 53): the sum of the channels' MSE.
    pub cf2: f64,
    /// ISE per channel, of the flown part: rad²·s for the angles (against the commanded
    /// attitude set-points for φ, θ), m²·s for the position.
    pub ise: Channels,
    /// Whether the flight ran its whole length (it stops early only on a non-finite state).
    pub completed: bool,
    /// Seconds flown.
    pub time_flown: f64,
    /// Largest body rate `|Ω|` at the control instants, rad/s: how hard the flight drives the
    /// integrator (one physics step turns the body by up to `|Ω| dt` rad).
    pub max_body_rate: f64,
}

/// The study: one row per controller × backend × physics rate, then the reference rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceStudy {
    /// Scenario name.
    pub scenario: String,
    /// Control rate, Hz.
    pub control_hz: u32,
    /// The flights, controllers × backends × physics rates, then the simplified-model rows.
    pub rows: Vec<ConvergenceRow>,
}

impl ConvergenceStudy {
    /// The row of `controller` on `backend` at `physics_hz`, if flown.
    pub fn row(&self, controller: &str, backend: &str, physics_hz: u32) -> Option<&ConvergenceRow> {
        self.rows.iter().find(|r| {
            r.controller == controller && r.backend == backend && r.physics_hz == physics_hz
        })
    }

    /// A plain-text table, one row per flight.
    pub fn table(&self) -> String {
        let mut out = format!(
            "scenario {}, control {} Hz (zero-order hold)\n{:8} {:11} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9} {}\n",
            self.scenario,
            self.control_hz,
            "ctrl",
            "backend",
            "kHz",
            "CF1",
            "ISE φ",
            "ISE θ",
            "ISE ψ",
            "ISE x",
            "ISE y",
            "ISE z",
            "max|Ω|",
            "completed"
        );
        for r in &self.rows {
            let i = &r.ise;
            out += &format!(
                "{:8} {:11} {:>6} {:>8.4} {:>8.5} {:>8.5} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>9.1} {}\n",
                r.controller,
                r.backend,
                r.physics_hz as f64 / 1000.0,
                r.cf1,
                i.phi,
                i.theta,
                i.psi,
                i.x,
                i.y,
                i.z,
                r.max_body_rate,
                if r.completed {
                    "yes".to_string()
                } else {
                    format!("no ({:.2} s)", r.time_flown)
                }
            );
        }
        out
    }
}

/// Metric settings of the study: the chattering figures (FFTs over up to 200 000 samples) are
/// skipped, they are not what this study is about.
fn metric_options() -> MetricOptions {
    MetricOptions {
        chattering: None,
        ..Default::default()
    }
}

/// Flies the study, in parallel (rayon). Each flight is deterministic and the rows come back in
/// a fixed order (controller, backend, rate as given; the reference rows last), so the result
/// does not depend on the thread count.
///
/// The simulator is the reproduction configuration: ideal wrench actuation, no ground, Table 1
/// nominal parameters; controllers are built as [`ControllerSpec::by_name`] builds them
/// (Table 2 gains and the paper cascade for the sliding-mode family).
pub fn study(opts: &ConvergenceOptions) -> Result<ConvergenceStudy, ControlError> {
    opts.validate()?;
    let scenario = Scenario::load(&opts.scenario)?;
    let specs = opts
        .controllers
        .iter()
        .map(|c| ControllerSpec::by_name(c))
        .collect::<Result<Vec<_>, _>>()?;

    let mut jobs = Vec::new();
    let mut labels = Vec::new();
    for (name, spec) in opts.controllers.iter().zip(&specs) {
        for &backend in &opts.backends {
            for &hz in &opts.physics_hz {
                let mut sim = SimConfig::default();
                sim.plant.backend = backend;
                sim.plant.ground = false;
                sim.physics_dt = 1.0 / hz as f64;
                let every = (hz / opts.control_hz) as usize;
                let options = FlightOptions {
                    control_every: every,
                    // One sample per control step, for the body rates.
                    record: Record::Every(every),
                    stop: StopConditions::none(),
                    seed: opts.seed,
                    ..Default::default()
                };
                jobs.push(FlightJob {
                    sim,
                    scenario: scenario.clone(),
                    controller: spec.clone(),
                    options,
                });
                labels.push((name.clone(), backend.name().to_string(), hz));
            }
        }
    }
    let metrics = metric_options();
    let flown = crate::flight::runner::fly_batch_map(&jobs, |f| {
        let m = f.metrics(&metrics);
        let max_body_rate = f
            .samples
            .iter()
            .map(|s| {
                let [p, q, r] = s.truth.body_rates;
                (p * p + q * q + r * r).sqrt()
            })
            .fold(0.0, f64::max);
        (m, f.completed(), f.time_flown(), max_body_rate)
    });
    let mut rows = Vec::with_capacity(flown.len() + specs.len());
    for ((controller, backend, physics_hz), result) in labels.into_iter().zip(flown) {
        let (m, completed, time_flown, max_body_rate) = result?;
        rows.push(ConvergenceRow {
            controller,
            backend,
            physics_hz,
            cf1: m.cf1,
            cf2: m.cf2,
            ise: Channels::from(m.channels.map(|c| c.ise)),
            completed,
            time_flown,
            max_body_rate,
        });
    }

    if opts.paper_model {
        let reference: Vec<Result<ConvergenceRow, ControlError>> = opts
            .controllers
            .par_iter()
            .zip(&specs)
            .map(|(name, spec)| paper_model_row(name, spec, &scenario, opts))
            .collect();
        for r in reference {
            rows.push(r?);
        }
    }
    Ok(ConvergenceStudy {
        scenario: scenario.name.clone(),
        control_hz: opts.control_hz,
        rows,
    })
}

/// The simplified-model reference row: the paper's Euler-angle model at the control rate, the
/// same controller, the scenario's plant parameters, noise and disturbance.
fn paper_model_row(
    name: &str,
    spec: &ControllerSpec,
    scenario: &Scenario,
    opts: &ConvergenceOptions,
) -> Result<ConvergenceRow, ControlError> {
    let nominal = SimConfig::default().nominal;
    let mut controller = spec.build(&nominal, scenario, OutputMode::Wrench)?;
    let dt = 1.0 / opts.control_hz as f64;
    let mut max_body_rate = 0.0f64;
    let s = fly_paper_model_observed(
        controller.as_mut(),
        scenario,
        &nominal,
        dt,
        opts.seed,
        &mut |i: PaperInstant<'_>| {
            let [p, q, r] = i.body_rates;
            max_body_rate = max_body_rate.max((p * p + q * q + r * r).sqrt());
        },
    )?;
    let completed = s.len() == (scenario.duration / dt).round() as usize;
    let m = FlightMetrics::compute(&s.errors, &s.wrench, &s.rotor_speeds, dt, &metric_options());
    Ok(ConvergenceRow {
        controller: name.to_string(),
        backend: PAPER_MODEL.into(),
        physics_hz: opts.control_hz,
        cf1: m.cf1,
        cf2: m.cf2,
        ise: Channels::from(m.channels.map(|c| c.ise)),
        completed,
        time_flown: s.len() as f64 * dt,
        max_body_rate,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_checked() {
        let bad = ConvergenceOptions {
            physics_hz: vec![1000, 1500],
            ..Default::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("physics_hz") && e.contains("1500"), "{e}");
        let bad = ConvergenceOptions {
            controllers: vec!["lqr".into()],
            ..Default::default()
        };
        let e = study(&bad).unwrap_err().to_string();
        assert!(e.contains("lqr"), "{e}");
    }

    #[test]
    fn json_shape() {
        let s = study(&ConvergenceOptions {
            controllers: vec!["pid".into()],
            physics_hz: vec![1000],
            backends: vec![BackendKind::Analytic],
            ..Default::default()
        })
        .unwrap();
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["scenario"], "hover");
        assert_eq!(v["control_hz"], 1000);
        let rows = v["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 2); // analytic 1 kHz + the simplified model
        for r in rows {
            for key in ["controller", "backend", "physics_hz", "cf1", "completed"] {
                assert!(r.get(key).is_some(), "{key} in {r}");
            }
            for ch in ["phi", "theta", "psi", "x", "y", "z"] {
                assert!(r["ise"][ch].as_f64().unwrap() >= 0.0);
            }
            assert!(r["max_body_rate"].as_f64().unwrap().is_finite());
        }
        assert_eq!(rows[1]["backend"], PAPER_MODEL);
        // The ZOH check: control at 1 kHz on 2 kHz physics must give a (slightly) different
        // flight than 1 kHz physics, yet the same to well within a per cent for a PID hover.
        let s2 = study(&ConvergenceOptions {
            controllers: vec!["pid".into()],
            physics_hz: vec![2000],
            backends: vec![BackendKind::Analytic],
            paper_model: false,
            ..Default::default()
        })
        .unwrap();
        let (a, b) = (s.rows[0].cf1, s2.rows[0].cf1);
        assert!(a != b && ((a - b) / a).abs() < 0.01, "{a} vs {b}");
    }
}
