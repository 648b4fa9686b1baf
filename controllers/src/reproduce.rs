//! The paper's Table 3, flown: the four SMCs with Table 2 gains through every scenario.
//!
//! Kept in the library (not in the example) so that the Python front end and the
//! reproduction job call the same code.
//!
//! **Choice**: the reproduction flies *without* the ground collider. The paper's model
//! (eqs 12–23) has no ground reaction; with the collider, the attitude loops' first command
//! (S-SMC asks `U2 ≈ −460 N` at t = 0) rolls the airframe on its edge and the contact throws it
//! up (z = 3.9 cm after 10 ms instead of 0.4 cm), which changes every hover number (SMC hover
//! CF1 9.3 instead of 5.7). `ReproduceOptions::ground` turns it back on.

use quadsmc_env::{BackendKind, Scenario, SimConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

use crate::cascade::CascadeOptions;
use crate::error::ControlError;
use crate::metrics::{performance_improvement, FlightMetrics, MetricOptions};
use crate::model::CHANNELS;
use crate::paper_model::fly_paper_model;
use crate::presets::SmcGains;
use crate::reaching::{LawKind, SmoothSignBoundary};
use crate::runner::{FlightJob, FlightOptions, StopConditions, StopReason};
use crate::smc::SlidingModeController;
use crate::spec::ControllerSpec;

/// A row of Table 3: hover ISE per channel and CF1, disturbed-circle MSE per channel and CF2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table3Row {
    pub hover_ise: [f64; 6],
    pub cf1: f64,
    pub circle_mse: [f64; 6],
    pub cf2: f64,
}

/// The paper's Table 3, controllers in the order SMC, S-SMC, SSF-SMC, MSMC.
pub const PAPER_TABLE3: [Table3Row; 4] = [
    Table3Row {
        hover_ise: [0.0208, 0.0273, 0.6287, 0.3388, 1.7165, 1.0957],
        cf1: 5.2544,
        circle_mse: [2.3744, 4.5995, 0.0437, 0.0041, 0.4863, 0.1941],
        cf2: 7.7022,
    },
    Table3Row {
        hover_ise: [0.0026, 0.0098, 0.4217, 0.3157, 1.5138, 0.8760],
        cf1: 4.1762,
        circle_mse: [1.2538, 0.7766, 0.0457, 1.2738e-4, 0.0911, 0.0016],
        cf2: 2.1689,
    },
    Table3Row {
        hover_ise: [0.0083, 0.0076, 0.1634, 0.2782, 1.2161, 0.9091],
        cf1: 3.4748,
        circle_mse: [0.0540, 0.0521, 0.0370, 2.0740e-4, 3.5796e-4, 1.9995e-4],
        cf2: 0.2128,
    },
    Table3Row {
        hover_ise: [0.0008, 0.0004, 0.0347, 0.2492, 1.0743, 0.8459],
        cf1: 2.9630,
        circle_mse: [0.0226, 0.0343, 0.0262, 1.3440e-4, 2.1168e-4, 3.9379e-6],
        cf2: 0.0835,
    },
];

/// MODEL.md's independent hover check (simplified model, semi-implicit Euler, no ground, μ = 0.1,
/// δ² = ε): ISE per channel and CF1, same controller order.
pub const MODEL_CHECK_HOVER: [([f64; 6], f64); 4] = [
    ([0.0021, 0.0092, 0.617, 0.445, 1.744, 1.074], 5.58),
    ([0.0047, 0.0033, 0.405, 0.278, 1.545, 0.870], 4.22),
    ([0.0027, 0.0038, 0.141, 0.310, 1.207, 0.900], 3.60),
    ([0.0039, 0.048, 0.155, 0.385, 0.993, 0.804], 3.96),
];

/// The linear-theory yaw ISE of a 5 rad step: `5E²/(4λ)` (docs/PAPER.md, Sanity checks).
pub fn yaw_ise_theory(lambda: f64) -> f64 {
    5.0 * 25.0 / (4.0 * lambda)
}

/// What to fly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReproduceOptions {
    pub backend: BackendKind,
    /// Ground collider on (see the module documentation; off by default).
    pub ground: bool,
    /// Scenario preset names (all eight by default).
    pub scenarios: Vec<String>,
    /// Also fly SSF-SMC and MSMC with the printed boundary `δ² = e^(−1/ε)` (hover and disturbed
    /// circle), as MODEL.md asks the report to show both.
    pub both_boundaries: bool,
    /// The cascade of every controller (the paper's by default: `U1 = Uz`, no tilt clamp, zero
    /// set-point rates).
    pub cascade: CascadeOptions,
    /// When a flight counts as diverged and stops: by default a non-finite state, a tilt past
    /// 90° (the thrust points below the horizon; the paper's decoupled attitude model
    /// `φ'' = lU2/Ix, ...` no longer describes the vehicle and the controllers steer the wrong
    /// axes) or an error past π rad (ψ: 4π) or 10 m. Its metrics then cover the flown part only.
    pub stop: StopConditions,
    pub metrics: MetricOptions,
}

impl Default for ReproduceOptions {
    fn default() -> Self {
        Self {
            backend: BackendKind::Rapier,
            ground: false,
            scenarios: Scenario::PRESETS.iter().map(|s| s.to_string()).collect(),
            both_boundaries: true,
            cascade: CascadeOptions::paper(),
            stop: StopConditions {
                max_impact_speed: None,
                ..StopConditions::divergence()
            },
            metrics: MetricOptions::default(),
        }
    }
}

/// One flown flight of the reproduction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlightRecord {
    /// Controller name, with `(exp)` for the `δ² = e^(−1/ε)` variants.
    pub controller: String,
    pub law: LawKind,
    pub boundary: SmoothSignBoundary,
    pub scenario: String,
    pub epsilon: f64,
    pub stop: Option<StopReason>,
    pub time_flown: f64,
    pub metrics: FlightMetrics,
}

/// Our Table 3 row for one controller, with the paper's and MODEL.md's numbers beside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerRow {
    pub controller: String,
    pub law: LawKind,
    pub boundary: SmoothSignBoundary,
    pub ours: Table3Row,
    /// Paper values (the paper's presets only).
    pub paper: Option<Table3Row>,
    /// MODEL.md's independent hover check: ISE per channel and CF1.
    pub check: Option<([f64; 6], f64)>,
    /// The same controller on the paper's simplified Euler-angle model
    /// ([`crate::paper_model`]), the plant of MODEL.md's check.
    pub simplified: Table3Row,
    /// `5E²/(4λψ)`.
    pub yaw_theory: f64,
    /// Chattering index in hover and in the disturbed circle, rad/s.
    pub chattering_hover: f64,
    pub chattering_circle: f64,
}

/// Everything the reproduction measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReproduceReport {
    pub options: ReproduceOptions,
    pub flights: Vec<FlightRecord>,
    pub rows: Vec<ControllerRow>,
}

struct Variant {
    gains: SmcGains,
    paper_index: Option<usize>,
}

fn variants(both: bool) -> Vec<Variant> {
    let mut v: Vec<Variant> = LawKind::ALL
        .iter()
        .enumerate()
        .map(|(i, &law)| Variant {
            gains: SmcGains::paper(law),
            paper_index: Some(i),
        })
        .collect();
    if both {
        for law in [LawKind::SmoothSign, LawKind::ModifiedExponential] {
            let mut g = SmcGains::paper(law);
            g.boundary = SmoothSignBoundary::ExpInvEps;
            g.name = format!("{} (exp)", g.name);
            v.push(Variant {
                gains: g,
                paper_index: None,
            });
        }
    }
    v
}

/// Flies the reproduction (flights in parallel, results in a fixed order).
pub fn run(opts: &ReproduceOptions) -> Result<ReproduceReport, ControlError> {
    opts.metrics.validate()?;
    opts.cascade.validate()?;
    let scenarios: Vec<Scenario> = opts
        .scenarios
        .iter()
        .map(|n| Scenario::preset(n))
        .collect::<Result<_, _>>()?;
    let mut sim = SimConfig::default();
    sim.plant.backend = opts.backend;
    sim.plant.ground = opts.ground;
    let all = variants(opts.both_boundaries);
    let mut jobs = Vec::new();
    for (vi, v) in all.iter().enumerate() {
        for s in &scenarios {
            // The printed-boundary variants only where Table 3 reports.
            if v.paper_index.is_none() && !matches!(s.name.as_str(), "hover" | "circle_disturbed") {
                continue;
            }
            jobs.push((
                vi,
                FlightJob {
                    sim,
                    scenario: s.clone(),
                    controller: ControllerSpec::Smc {
                        gains: v.gains.clone(),
                        cascade: opts.cascade,
                    },
                    options: FlightOptions {
                        stop: opts.stop,
                        ..Default::default()
                    },
                },
            ));
        }
    }
    let flights: Vec<FlightRecord> = jobs
        .par_iter()
        .map(|(vi, job)| {
            let f = job.fly()?;
            let g = &all[*vi].gains;
            Ok(FlightRecord {
                controller: g.name.clone(),
                law: g.law,
                boundary: g.boundary,
                scenario: f.scenario.clone(),
                epsilon: g.epsilon_or(job.scenario.epsilon),
                stop: f.stop.clone(),
                time_flown: f.time_flown(),
                metrics: f.metrics(&opts.metrics),
            })
        })
        .collect::<Result<_, ControlError>>()?;

    let simplified = |g: &SmcGains, name: &str| -> Result<FlightMetrics, ControlError> {
        let scenario = Scenario::preset(name)?;
        let mut c = SlidingModeController::builder(g.clone())
            .epsilon(scenario.epsilon)
            .cascade(opts.cascade)
            .build(&sim.nominal)?;
        let s = fly_paper_model(&mut c, &scenario, &sim.nominal, sim.physics_dt)?;
        Ok(FlightMetrics::compute(
            &s.errors,
            &s.wrench,
            &s.rotor_speeds,
            s.dt,
            &opts.metrics,
        ))
    };
    let simplified: Vec<(FlightMetrics, FlightMetrics)> = all
        .par_iter()
        .map(|v| {
            Ok((
                simplified(&v.gains, "hover")?,
                simplified(&v.gains, "circle_disturbed")?,
            ))
        })
        .collect::<Result<_, ControlError>>()?;
    let find = |name: &str, scenario: &str| {
        flights
            .iter()
            .find(|f| f.controller == name && f.scenario == scenario)
    };
    let rows = all
        .iter()
        .zip(&simplified)
        .filter_map(|(v, (sh, sc))| {
            let hover = find(&v.gains.name, "hover")?;
            let circle = find(&v.gains.name, "circle_disturbed")?;
            Some(ControllerRow {
                controller: v.gains.name.clone(),
                law: v.gains.law,
                boundary: v.gains.boundary,
                ours: Table3Row {
                    hover_ise: hover.metrics.ise(),
                    cf1: hover.metrics.cf1,
                    circle_mse: circle.metrics.mse(),
                    cf2: circle.metrics.cf2,
                },
                paper: v.paper_index.map(|i| PAPER_TABLE3[i]),
                check: v.paper_index.map(|i| MODEL_CHECK_HOVER[i]),
                simplified: Table3Row {
                    hover_ise: sh.ise(),
                    cf1: sh.cf1,
                    circle_mse: sc.mse(),
                    cf2: sc.cf2,
                },
                yaw_theory: yaw_ise_theory(v.gains.lambda[2]),
                chattering_hover: hover.metrics.chattering_index,
                chattering_circle: circle.metrics.chattering_index,
            })
        })
        .collect();
    Ok(ReproduceReport {
        options: opts.clone(),
        flights,
        rows,
    })
}

fn fmt_row(out: &mut String, label: &str, v: &[f64; 6], total_name: &str, total: f64, extra: &str) {
    let cells: Vec<String> = v.iter().map(|x| format!("{:>10}", sig(*x))).collect();
    let _ = writeln!(
        out,
        "  {label:<7}{} |{} | {total_name} {:>8}{extra}",
        cells[..3].join(""),
        cells[3..].join(""),
        sig(total)
    );
}

/// A row of relative differences `a/b − 1`.
fn fmt_delta(out: &mut String, label: &str, a: &[f64; 6], b: &[f64; 6], cf_a: f64, cf_b: f64) {
    let d: Vec<String> = (0..6).map(|i| format!("{:>10}", pct(a[i], b[i]))).collect();
    let _ = writeln!(
        out,
        "  {label:<7}{} |{} | CF1 {:>8}",
        d[..3].join(""),
        d[3..].join(""),
        pct(cf_a, cf_b)
    );
}

/// Four significant digits, scientific below 1e-3.
fn sig(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        format!("{x:.3e}")
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.4}")
    }
}

fn pct(ours: f64, other: f64) -> String {
    format!("{:+.0}%", (ours / other - 1.0) * 100.0)
}

impl ReproduceReport {
    /// The human-readable report: Table 3 beside the paper and MODEL.md's check, the yaw
    /// theory, chattering, the performance improvements and a summary of every flight.
    pub fn table(&self) -> String {
        let mut o = String::new();
        let ch = CHANNELS.map(|c| format!("{c:>10}")).join("");
        let _ = writeln!(
            o,
            "Backend: {}, ground: {}, cascade: {:?}. ISE/MSE in rad²·s, m²·s / rad², m².",
            self.options.backend.name(),
            if self.options.ground { "on" } else { "off" },
            self.options.cascade
        );
        let _ = writeln!(
            o,
            "Rows: ours = this plant; simpl. = the same controller on the paper's simplified model \
             (MODEL.md check's plant); paper = Table 3; check = MODEL.md's independent check."
        );
        let _ = writeln!(o, "\nHover (scenario 1): ISE per channel, CF1");
        let _ = writeln!(o, "  {:<7}{}", "", ch);
        for r in &self.rows {
            let _ = writeln!(o, "{}", r.controller);
            let chat = format!("   chattering {:.2} rad/s", r.chattering_hover);
            fmt_row(&mut o, "ours", &r.ours.hover_ise, "CF1", r.ours.cf1, &chat);
            fmt_row(
                &mut o,
                "simpl.",
                &r.simplified.hover_ise,
                "CF1",
                r.simplified.cf1,
                "",
            );
            if let Some(p) = &r.paper {
                fmt_row(&mut o, "paper", &p.hover_ise, "CF1", p.cf1, "");
            }
            if let Some((ise, cf1)) = &r.check {
                fmt_row(&mut o, "check", ise, "CF1", *cf1, "");
                fmt_delta(
                    &mut o,
                    "Δs/chk",
                    &r.simplified.hover_ise,
                    ise,
                    r.simplified.cf1,
                    *cf1,
                );
                fmt_delta(&mut o, "Δo/chk", &r.ours.hover_ise, ise, r.ours.cf1, *cf1);
            }
            let _ = writeln!(
                o,
                "  yaw ISE {} vs 5E²/(4λ) = {} ({}){}",
                sig(r.ours.hover_ise[2]),
                sig(r.yaw_theory),
                pct(r.ours.hover_ise[2], r.yaw_theory),
                r.paper
                    .map(|p| format!(", vs paper {}", pct(r.ours.hover_ise[2], p.hover_ise[2])))
                    .unwrap_or_default()
            );
        }
        let _ = writeln!(
            o,
            "\nDisturbed circle (scenario 2 with d = sin 0.5t): MSE per channel, CF2"
        );
        let _ = writeln!(o, "  {:<7}{}", "", ch);
        for r in &self.rows {
            let _ = writeln!(o, "{}", r.controller);
            let chat = format!("   chattering {:.2} rad/s", r.chattering_circle);
            fmt_row(&mut o, "ours", &r.ours.circle_mse, "CF2", r.ours.cf2, &chat);
            fmt_row(
                &mut o,
                "simpl.",
                &r.simplified.circle_mse,
                "CF2",
                r.simplified.cf2,
                "",
            );
            if let Some(p) = &r.paper {
                fmt_row(&mut o, "paper", &p.circle_mse, "CF2", p.cf2, "");
            }
        }
        let paper_rows: Vec<&ControllerRow> =
            self.rows.iter().filter(|r| r.paper.is_some()).collect();
        if let Some(msmc) = paper_rows
            .iter()
            .find(|r| r.law == LawKind::ModifiedExponential)
        {
            let _ = writeln!(
                o,
                "\nPerformance improvement of MSMC, PI = (1 − CF_MSMC/CF_other)·100 %"
            );
            for r in paper_rows
                .iter()
                .filter(|r| r.law != LawKind::ModifiedExponential)
            {
                let p = r.paper.expect("paper row");
                let mp = msmc.paper.expect("paper row");
                let _ = writeln!(
                    o,
                    "  vs {:<8} CF1 ours {:>7.1}% paper {:>7.1}%   CF2 ours {:>7.1}% paper {:>7.1}%",
                    r.controller,
                    performance_improvement(msmc.ours.cf1, r.ours.cf1),
                    performance_improvement(mp.cf1, p.cf1),
                    performance_improvement(msmc.ours.cf2, r.ours.cf2),
                    performance_improvement(mp.cf2, p.cf2),
                );
            }
        }
        let _ = writeln!(
            o,
            "\nEvery flight: CF1, CF2, chattering index (rad/s), peak |U1..U4|, end"
        );
        for f in &self.flights {
            let m = &f.metrics;
            let _ = writeln!(
                o,
                "  {:<14} {:<17} CF1 {:>9} CF2 {:>9} chat {:>8.2} peak [{}] {}",
                f.controller,
                f.scenario,
                sig(m.cf1),
                sig(m.cf2),
                m.chattering_index,
                m.control.peak.map(sig).join(", "),
                match &f.stop {
                    None => "completed".to_string(),
                    Some(s) => format!("stopped at {:.2} s: {s:?}", f.time_flown),
                }
            );
        }
        o
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("report serialises")
    }
}
