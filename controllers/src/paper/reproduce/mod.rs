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
//!   state or a body rate past [`crate::flight::runner::RUNAWAY_BODY_RATE`]), to show what happens past
//!   the stop. Without the body-rate bound a runaway may overflow one integrator (NaN) and not
//!   another (rapier's state came back finite from 10⁶⁷ rad/s) and count as completed.
//! * `simplified`: the literal cascade on the paper's simplified model
//!   ([`crate::paper::paper_model`]), every scenario: the project's own independent check of the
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

mod flights;
mod options;
mod results;
mod setups;
mod summary;
mod table3;

pub use flights::{SERIES_EVERY, ZOOM_WINDOW};
pub use options::{Actuation, ReproduceOptions};
pub use results::{
    Controls, FlightResult, Meta, OrderedMap, Results, ScenarioTable, Series, VariantSection,
};
pub use setups::CANDIDATES;
pub use table3::{yaw_ise_theory, PaperRow, Table3Row, PAPER_TABLE3};
// Per-channel figures as `results.json` writes them; defined with the metrics.
pub use crate::flight::metrics::Channels;

use serde::{Deserialize, Serialize};
use std::time::Instant;

use crate::error::ControlError;
use crate::flight::stop::StopConditions;
use crate::paper::convergence::ConvergenceOptions;
use crate::sliding_mode::presets::SmcGains;
use crate::sliding_mode::reaching::SmoothSignBoundary;
use crate::spec::ControllerSpec;
use flights::{fly_all, jobs, tables_of, Controllers};
use options::controller_key;
use quadsmc_env::Scenario;
use setups::{candidate, Setup};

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

/// Flies the reproduction (flights in parallel, results in a fixed order, bit for bit the
/// same for the same options apart from `meta.wall_time_s`).
pub fn run(opts: &ReproduceOptions) -> Result<Reproduction, ControlError> {
    opts.validate()?;
    let start = Instant::now();
    // The wind override, checked once: `Some(None)` removes the scenarios' own wind.
    let wind = opts.wind.as_ref().map(|w| w.spec()).transpose()?;
    // Each scenario once, in the order given (as the controllers below).
    let mut names: Vec<&String> = Vec::new();
    for n in &opts.scenarios {
        if !names.contains(&n) {
            names.push(n);
        }
    }
    let scenarios: Vec<Scenario> = names
        .into_iter()
        .map(|n| {
            let mut s = Scenario::load(n)?;
            if let Some(w) = &wind {
                s.wind = w.clone();
            }
            Ok::<_, quadsmc_env::ConfigError>(s)
        })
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
    let sim = opts.sim()?;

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
        Some(crate::paper::convergence::study(&ConvergenceOptions {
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
            aero: sim.aero,
            vehicle: sim.vehicle,
            wind: wind.flatten(),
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
