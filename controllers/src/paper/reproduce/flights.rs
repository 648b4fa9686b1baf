//! The reproduction's flights: one [`Job`] per section, scenario and controller, flown in
//! parallel on the simulator or on the paper's simplified model, each reduced to its
//! [`FlightResult`] (and, for the main section, its [`Series`]).

use quadsmc_env::{Scenario, SimConfig};
use rayon::prelude::*;

use super::options::ReproduceOptions;
use super::results::{FlightResult, OrderedMap, ScenarioTable, Series};
use super::setups::Setup;
use crate::cascade::allocation::OutputMode;
use crate::error::ControlError;
use crate::flight::metrics::FlightMetrics;
use crate::flight::record::{Flight, Record};
use crate::flight::runner::{FlightJob, FlightOptions};
use crate::flight::stop::StopReason;
use crate::paper::paper_model::{fly_paper_model_observed, PaperInstant};
use crate::sliding_mode::reaching::LawKind;
use crate::spec::ControllerSpec;

/// Physics steps between two samples of a [`Series`] (10 ms at 1 kHz).
pub const SERIES_EVERY: usize = 10;

/// The full-rate window of [`Series::zoom_wrench`], s: a steady part of every scenario.
pub const ZOOM_WINDOW: (f64, f64) = (10.0, 10.25);

/// One flight to fly.
pub(super) struct Job<'a> {
    pub(super) setup: &'a Setup,
    pub(super) scenario: &'a Scenario,
    pub(super) key: &'static str,
    pub(super) law: Option<LawKind>,
    pub(super) series: bool,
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

pub(super) type Flown = Vec<(FlightResult, Option<Series>)>;

pub(super) fn fly_all(
    jobs: &[Job],
    opts: &ReproduceOptions,
    sim: &SimConfig,
) -> Result<Flown, ControlError> {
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
pub(super) fn tables_of(jobs: &[Job], flown: &Flown) -> OrderedMap<ScenarioTable> {
    let mut t = OrderedMap::<ScenarioTable>::default();
    for (j, (r, _)) in jobs.iter().zip(flown) {
        t.entry(j.setup.name)
            .entry(&j.scenario.name)
            .0
            .push((j.key.to_string(), r.clone()));
    }
    t
}

pub(super) type Controllers = Vec<(&'static str, Option<LawKind>)>;

pub(super) fn jobs<'a>(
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
