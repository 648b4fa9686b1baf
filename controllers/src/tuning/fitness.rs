//! The closed-loop fitness: a flight of the scenario with the particle's gains, its cost, and
//! the penalty for flights that diverge.

use quadsmc_env::{BackendKind, Scenario, SimConfig, Simulator};
use serde::{Deserialize, Serialize};

use super::{Cost, GainSpace, PsoConfig, TuningError};
use crate::cascade::setpoints::CascadeOptions;
use crate::flight::metrics::{FlightMetrics, MetricOptions};
use crate::flight::runner::{Flight, FlightJob, FlightOptions, Record, StopConditions, StopReason};
use crate::sliding_mode::presets::SmcGains;
use crate::sliding_mode::reaching::LawKind;
use crate::spec::ControllerSpec;

/// How failed flights are scored, so that the swarm never prefers one to a finished flight.
///
/// With `B = base`, a flight of planned length `T`:
///
/// | outcome | cost |
/// |---|---|
/// | finished, raw cost `c` | `min(c, B)` (a NaN `c` counts as `B`) |
/// | diverged after `t < T` s (crash, non-finite state, an error, tilt or impact bound) | `B·(2 − t/T)`, in `(B, 2B]` |
/// | infeasible: gains the controller refuses (λ = 0 on the box's edge, ...) | `2B`, as if it diverged at `t = 0` |
///
/// So every failed flight costs strictly more than every finished one, and among failed
/// flights the one that flew longer ranks better (the swarm is drawn towards stability). The
/// cap on finished costs only bites for costs above `B`: the default `B = 10⁶` is far above any
/// CF1 or CF2 a flight inside [`StopConditions::divergence`] can reach (each `|e|` stays below
/// 4π rad or 10 m for 20 s: CF1 < 2·10⁴, CF2 < 500).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Penalty {
    /// The cost cap of a finished flight; diverged flights cost between `base` and `2 base`,
    /// infeasible gains `2 base` (default 10⁶).
    pub base: f64,
}

impl Default for Penalty {
    fn default() -> Self {
        Self { base: 1e6 }
    }
}

impl Penalty {
    /// Checks that `base` is finite and > 0.
    pub fn validate(&self) -> Result<(), TuningError> {
        if !self.base.is_finite() || self.base <= 0.0 {
            return Err(TuningError::invalid(
                "penalty.base",
                format!("must be finite and > 0, got {}", self.base),
            ));
        }
        Ok(())
    }

    /// The cost of a finished flight whose raw cost is `raw`.
    pub fn finished(&self, raw: f64) -> f64 {
        if raw.is_nan() {
            self.base
        } else {
            raw.min(self.base)
        }
    }

    /// The cost of a flight stopped after `flown` of `duration` seconds.
    pub fn diverged(&self, flown: f64, duration: f64) -> f64 {
        let frac = if duration > 0.0 {
            (flown / duration).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // Strictly above `base` even for a flight stopped in its last step.
        (self.base * (2.0 - frac)).max(self.base.next_up())
    }

    /// The cost of gains that cannot be flown.
    pub fn infeasible(&self) -> f64 {
        2.0 * self.base
    }
}

/// How an evaluation ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum Outcome {
    /// Flew its whole length; `raw_cost` before the cap.
    Finished {
        /// The cost of the flight before the cap.
        raw_cost: f64,
    },
    /// Stopped after `time` s.
    Diverged {
        /// Time flown in the scenario that stopped, s.
        time: f64,
        /// Which stop condition fired.
        reason: StopReason,
        /// Which scenario stopped, when the problem flies a set
        /// ([`TuningProblem::extra_scenarios`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        scenario: Option<String>,
    },
    /// The controller could not be built.
    Infeasible {
        /// Why the controller refused the gains.
        reason: String,
    },
}

/// One fitness evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// What the swarm sees (penalised, see [`Penalty`]).
    pub cost: f64,
    /// How the flight ended.
    pub outcome: Outcome,
}

impl Evaluation {
    /// Diverged or infeasible.
    pub fn failed(&self) -> bool {
        !matches!(self.outcome, Outcome::Finished { .. })
    }
}

/// A tuning problem: which controller gains, flown on which scenario and simulator, scored how.
///
/// Serialisable, so a front end can describe a run in JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuningProblem {
    /// Simulator: backend, actuators, nominal vehicle.
    #[serde(default)]
    pub sim: SimConfig,
    /// The flight every evaluation flies (the first of the set, and the one the report's best
    /// metrics and actuator demand describe).
    pub scenario: Scenario,
    /// Further scenarios every evaluation flies after `scenario`, to tune for a set of tasks
    /// rather than one: the cost is the mean of the cost over the set, and a failure in any
    /// scenario fails the evaluation (penalised by the share of the set's total time flown
    /// before it, see [`Penalty`]). Empty: the paper's one-scenario problem.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extra_scenarios: Vec<Scenario>,
    /// What is searched and what is fixed.
    pub space: GainSpace,
    /// The cascade the controller flies with (the paper's by default).
    #[serde(default)]
    pub cascade: CascadeOptions,
    /// What a finished flight costs.
    pub cost: Cost,
    /// What a failed flight costs.
    #[serde(default)]
    pub penalty: Penalty,
    /// Flight settings. Recording is always off in the fitness; `stop` is the divergence test
    /// (default [`StopConditions::divergence`]).
    #[serde(default = "tuning_flight")]
    pub flight: FlightOptions,
    /// Metric settings (default [`MetricOptions::cheap`]; chattering figures are switched on
    /// when the cost uses them).
    #[serde(default = "MetricOptions::cheap")]
    pub metrics: MetricOptions,
}

fn tuning_flight() -> FlightOptions {
    FlightOptions {
        stop: StopConditions::divergence(),
        ..FlightOptions::default()
    }
}

impl TuningProblem {
    /// The paper's problem for `law` on `scenario`: all 12 (18) gains searched, the paper's μ, ε
    /// and cascade, ideal actuation on `backend`, the scenario's paper cost
    /// ([`Cost::for_scenario`]), divergence bounds, the default penalty.
    pub fn paper(law: LawKind, scenario: Scenario, backend: BackendKind) -> Self {
        // As in the reproduction: the paper's model has no ground reaction, and with the
        // collider the paper-style gains' first attitude commands roll the airframe on its edge,
        // so tuned gains would not be comparable with Table 2. Set `sim.plant.ground = true` to
        // tune for take-off from the ground.
        Self {
            sim: crate::flight::runner::paper_sim(backend),
            cost: Cost::for_scenario(&scenario),
            scenario,
            extra_scenarios: Vec::new(),
            space: GainSpace::paper(law),
            cascade: CascadeOptions::paper(),
            penalty: Penalty::default(),
            flight: tuning_flight(),
            metrics: MetricOptions::cheap(),
        }
    }

    /// The PSO's dimensions.
    pub fn dims(&self) -> usize {
        self.space.dims()
    }

    /// The paper's PSO settings for this problem's dimensions (200 × 50, `[0, 500]`,
    /// w = 0.8, c1 = 0.8, c2 = 1.2), seed `seed`.
    pub fn pso_config(&self, seed: u64) -> PsoConfig {
        PsoConfig {
            seed,
            ..PsoConfig::paper(self.dims())
        }
    }

    /// Checks the whole problem (builds the simulator and the base controller once); the error
    /// names the first invalid field.
    pub fn validate(&self) -> Result<(), TuningError> {
        if self.dims() == 0 {
            return Err(TuningError::invalid("space", "no gain is searched"));
        }
        self.cost.validate()?;
        self.penalty.validate()?;
        self.flight.validate()?;
        self.metrics.validate()?;
        self.cascade.validate()?;
        let output = self.output();
        for scenario in self.scenarios() {
            let sim = Simulator::new(self.sim, scenario.clone())?;
            // At least one physics step: an empty flight would cost nothing (a free lunch).
            crate::flight::runner::flight_steps(self.planned(scenario), self.sim.physics_dt)?;
            ControllerSpec::Smc {
                gains: self.space.base.clone(),
                cascade: self.cascade,
            }
            .build(sim.nominal_params(), scenario, output)?;
        }
        Ok(())
    }

    /// Every scenario an evaluation flies, in order: `scenario`, then `extra_scenarios`.
    pub fn scenarios(&self) -> impl Iterator<Item = &Scenario> {
        std::iter::once(&self.scenario).chain(&self.extra_scenarios)
    }

    /// The planned length of a flight of `scenario`, s.
    fn planned(&self, scenario: &Scenario) -> f64 {
        self.flight.duration.unwrap_or(scenario.duration)
    }

    /// [`ControlError::Interrupted`](crate::ControlError::Interrupted) once the flights'
    /// cancellation token (`flight.cancel`) is cancelled: the run stops after the batch.
    pub fn check_cancelled(&self) -> Result<(), TuningError> {
        if self.flight.cancel.is_cancelled() {
            return Err(crate::ControlError::Interrupted.into());
        }
        Ok(())
    }

    fn output(&self) -> crate::cascade::allocation::OutputMode {
        self.flight.output.unwrap_or_else(|| {
            crate::cascade::allocation::OutputMode::for_actuator(&self.sim.actuator)
        })
    }

    fn metric_options(&self) -> MetricOptions {
        let mut m = self.metrics;
        if m.chattering.is_none() && self.cost.needs_chattering() {
            m.chattering = MetricOptions::default().chattering;
        }
        m
    }

    /// The flight the fitness flies for `gains` on the problem's first scenario (recording
    /// off).
    pub fn job(&self, gains: &SmcGains) -> FlightJob {
        self.job_on(&self.scenario, gains)
    }

    /// The flight the fitness flies for `gains` on `scenario` (recording off).
    pub fn job_on(&self, scenario: &Scenario, gains: &SmcGains) -> FlightJob {
        FlightJob {
            sim: self.sim,
            scenario: scenario.clone(),
            controller: ControllerSpec::Smc {
                gains: gains.clone(),
                cascade: self.cascade,
            },
            options: FlightOptions {
                record: Record::Off,
                ..self.flight
            },
        }
    }

    /// Flies `gains` and returns the flight with the metrics the cost is computed from.
    pub fn fly(&self, gains: &SmcGains) -> Result<(Flight, FlightMetrics), TuningError> {
        let flight = self.job(gains).fly()?;
        let metrics = flight.metrics(&self.metric_options());
        Ok((flight, metrics))
    }

    /// The fitness of the PSO position `x`.
    pub fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self.space.gains(x) {
            Ok(g) => self.evaluate_gains(&g),
            Err(e) => self.infeasible(e),
        }
    }

    /// The fitness of a gain set (e.g. reloaded from a preset file): every scenario of the set
    /// flown in order, stopping at the first that fails.
    pub fn evaluate_gains(&self, gains: &SmcGains) -> Evaluation {
        let n = 1 + self.extra_scenarios.len();
        let (mut raw_sum, mut done) = (0.0, 0.0);
        for (i, scenario) in self.scenarios().enumerate() {
            let flight = match self.job_on(scenario, gains).fly() {
                Ok(f) => f,
                Err(e) => return self.infeasible(e.into()),
            };
            if let Some(reason) = flight.stop.clone() {
                // The share of the whole set's time flown: with one scenario exactly the
                // paper problem's `t / T`.
                let rest: f64 = self.scenarios().skip(i + 1).map(|s| self.planned(s)).sum();
                let total = done + flight.duration + rest;
                return Evaluation {
                    cost: self.penalty.diverged(done + flight.time_flown(), total),
                    outcome: Outcome::Diverged {
                        time: flight.time_flown(),
                        reason,
                        scenario: (n > 1).then(|| scenario.name.clone()),
                    },
                };
            }
            raw_sum += self.cost.value(&flight.metrics(&self.metric_options()));
            done += flight.duration;
        }
        let raw_cost = raw_sum / n as f64;
        Evaluation {
            cost: self.penalty.finished(raw_cost),
            outcome: Outcome::Finished { raw_cost },
        }
    }

    fn infeasible(&self, e: TuningError) -> Evaluation {
        Evaluation {
            cost: self.penalty.infeasible(),
            outcome: Outcome::Infeasible {
                reason: e.to_string(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn penalty_rule() {
        let p = Penalty { base: 100.0 };
        assert_eq!(p.finished(3.0), 3.0);
        assert_eq!(p.finished(1e9), 100.0);
        assert_eq!(p.finished(f64::NAN), 100.0);
        assert_eq!(p.finished(f64::INFINITY), 100.0);
        assert_eq!(p.diverged(0.0, 20.0), 200.0);
        assert_eq!(p.diverged(10.0, 20.0), 150.0);
        assert!(p.diverged(20.0, 20.0) > 100.0);
        assert!(p.diverged(19.999, 20.0) > p.finished(1e300));
        // Longer survival ranks better.
        assert!(p.diverged(5.0, 20.0) < p.diverged(1.0, 20.0));
        assert_eq!(p.infeasible(), 200.0);
        let e = Penalty { base: 0.0 }.validate().unwrap_err().to_string();
        assert!(e.contains("penalty.base"), "{e}");
    }

    fn short(law: LawKind, backend: BackendKind) -> TuningProblem {
        let mut p = TuningProblem::paper(law, Scenario::preset("hover").unwrap(), backend);
        p.flight.duration = Some(2.0);
        p
    }

    #[test]
    fn outcomes() {
        let p = short(LawKind::Saturation, BackendKind::Analytic);
        p.validate().unwrap();
        let paper = p
            .space
            .position(&SmcGains::paper(LawKind::Saturation))
            .unwrap();
        let ok = p.evaluate(&paper);
        assert!(!ok.failed(), "{ok:?}");
        assert!(ok.cost > 0.0 && ok.cost < p.penalty.base);

        // λ = 0: infeasible, the largest penalty.
        let zero = p.evaluate(&[0.0; 12]);
        assert!(
            matches!(zero.outcome, Outcome::Infeasible { .. }),
            "{zero:?}"
        );
        assert_eq!(zero.cost, 2.0 * p.penalty.base);

        // A bad length is infeasible too, not a panic.
        assert!(p.evaluate(&[1.0; 3]).failed());

        // Violent attitude gains on a 1 kHz loop: diverges early.
        let mut wild = paper.clone();
        wild[0] = 500.0; // λ_φ
        wild[6] = 500.0; // k_φ
        wild[1] = 500.0;
        wild[7] = 500.0;
        let e = p.evaluate(&wild);
        if let Outcome::Diverged { time, .. } = e.outcome {
            assert!(time < 2.0);
            assert!(e.cost > p.penalty.base);
        } else {
            assert!(e.cost <= p.penalty.base, "{e:?}");
        }
    }

    #[test]
    fn bad_problems_are_named() {
        let mut p = short(LawKind::Sign, BackendKind::Analytic);
        p.penalty.base = f64::NAN;
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("penalty.base"));
        let mut p = short(LawKind::Sign, BackendKind::Analytic);
        p.flight.control_every = 0;
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("control_every"));
        let mut p = short(LawKind::Sign, BackendKind::Analytic);
        p.sim.physics_dt = -1.0;
        assert!(p.validate().unwrap_err().to_string().contains("physics_dt"));
        let p = TuningProblem {
            space: GainSpace::paper(LawKind::Sign).tune_only(&[]).unwrap(),
            ..short(LawKind::Sign, BackendKind::Analytic)
        };
        assert!(p.validate().unwrap_err().to_string().contains("space"));
    }

    #[test]
    fn json_round_trip() {
        let p = short(LawKind::ModifiedExponential, BackendKind::Rapier);
        let text = serde_json::to_string(&p).unwrap();
        let back: TuningProblem = serde_json::from_str(&text).unwrap();
        assert_eq!(back, p);
    }
}
