//! `reproduce`: the controllers crate's paper comparison (`quadsmc_controllers::reproduce`),
//! served to the `quadsmc.report` Python module.

use std::collections::BTreeMap;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_controllers::reproduce::{run, OrderedMap, ReproduceOptions, Series};
use quadsmc_controllers::SmcGains;

use crate::convert::to_py;
use crate::error::{interruptible, Result};
use crate::flight::columns;

/// A series as a dict of numpy arrays: `t` `(n,)`, `outputs`/`targets` `(n, 6)`,
/// `wrench`/`rotor_speeds` `(n, 4)`, `zoom_t` `(m,)`, `zoom_wrench` `(m, 4)`.
fn series_dict<'py>(py: Python<'py>, s: Series) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("scenario", s.scenario)?;
    d.set_item("controller", s.controller)?;
    d.set_item("dt", s.dt)?;
    d.set_item("t", PyArray1::from_vec(py, s.t))?;
    d.set_item("outputs", columns(py, &s.outputs)?)?;
    d.set_item("targets", columns(py, &s.targets)?)?;
    d.set_item("wrench", columns(py, &s.wrench)?)?;
    d.set_item("rotor_speeds", columns(py, &s.rotor_speeds)?)?;
    d.set_item("zoom_t", PyArray1::from_vec(py, s.zoom_t))?;
    d.set_item("zoom_wrench", columns(py, &s.zoom_wrench)?)?;
    Ok(d)
}

/// Flies the comparison with the GIL released; returns `(results, series, summary)`: the
/// `results.json` dict, one dict of numpy arrays per flight of the main section, and the
/// terminal summary. `gains` maps controller keys to SMC gains JSON text (e.g. PSO-tuned).
#[pyfunction]
#[pyo3(signature = (
    *,
    backend = "rapier",
    actuation = "ideal",
    ground = false,
    scenarios = None,
    controllers = None,
    seed = 0,
    gains = None,
    tilt_limit = 0.6,
    variants = true,
    series = true,
    convergence = true,
))]
#[allow(clippy::too_many_arguments)]
pub fn reproduce<'py>(
    py: Python<'py>,
    backend: &str,
    actuation: &str,
    ground: bool,
    scenarios: Option<Vec<String>>,
    controllers: Option<Vec<String>>,
    seed: u64,
    gains: Option<BTreeMap<String, String>>,
    tilt_limit: f64,
    variants: bool,
    series: bool,
    convergence: bool,
) -> Result<(Bound<'py, PyAny>, Vec<Bound<'py, PyDict>>, String)> {
    let mut opts = ReproduceOptions {
        backend: backend.parse()?,
        actuation: actuation.parse()?,
        ground,
        seed,
        tilt_limit,
        variants,
        series,
        convergence,
        ..Default::default()
    };
    if let Some(s) = scenarios {
        opts.scenarios = s;
    }
    if let Some(c) = controllers {
        opts.controllers = c;
    }
    if let Some(g) = gains {
        let mut m = OrderedMap::default();
        for (k, text) in g {
            m.0.push((k, SmcGains::from_json(&text)?));
        }
        opts.gains = m;
    }
    let rep = interruptible(py, "reproduce()", |cancel| {
        let mut opts = opts;
        opts.cancel = cancel;
        Ok(run(&opts)?)
    })?;
    let summary = rep.results.summary();
    let results = to_py(py, &rep.results)?;
    let series = rep
        .series
        .into_iter()
        .map(|s| series_dict(py, s))
        .collect::<Result<_>>()?;
    Ok((results, series, summary))
}
