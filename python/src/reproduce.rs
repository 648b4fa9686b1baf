//! `reproduce`: the controllers crate's paper comparison (`quadsmc_controllers::reproduce`),
//! served to the `quadsmc.paper.report` Python module.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_controllers::reproduce::{run, ReproduceOptions, Series};

use crate::convert::columns;
use crate::error::{interruptible, Result};
use crate::options::to_py;
use crate::options::{options, Keywords};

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

/// The keywords of `reproduce(**kwargs)`: [`ReproduceOptions`]' fields.
pub const REPRODUCE_KEYWORDS: Keywords<'static> = Keywords {
    what: "reproduce()",
    known: &ReproduceOptions::KEYWORDS,
    sections: &[],
};

/// Flies the comparison with the GIL released; returns `(results, series, summary)`: the
/// `results.json` dict, one dict of numpy arrays per flight of the main section, and the
/// terminal summary. The keywords are [`ReproduceOptions`]' (defaults, units and checks
/// there); `gains` maps controller keys to SMC gains dicts (e.g. PSO-tuned).
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn reproduce<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> Result<(Bound<'py, PyAny>, Vec<Bound<'py, PyDict>>, String)> {
    let opts: ReproduceOptions = options(kwargs, &REPRODUCE_KEYWORDS)?;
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
