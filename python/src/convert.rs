//! Python ↔ Rust conversions shared by the modules: JSON-shaped values (dicts in, dicts out),
//! scenarios, seeds, and float arrays in (actions, observations).

use std::collections::BTreeMap;

use numpy::{
    IxDyn, PyArray, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};
use quadsmc_env::{NoiseSpec, QuadParams, Scenario};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::{Error, Result};

/// `TypeError(message)`.
pub fn type_error(message: impl Into<String>) -> Error {
    Error::Py(PyTypeError::new_err(message.into()))
}

/// A dict (or any JSON-serialisable object) as JSON text, through Python's `json` module (its
/// float repr round-trips exactly).
pub fn to_json(obj: &Bound<'_, PyAny>, what: &str) -> Result<String> {
    let py = obj.py();
    let json = py.import("json")?;
    let kw = PyDict::new(py);
    kw.set_item("allow_nan", false)?;
    json.getattr("dumps")?
        .call((obj,), Some(&kw))
        .and_then(|s| s.extract::<String>())
        .map_err(|e| {
            if e.is_instance_of::<PyValueError>(py) {
                Error::invalid(what, "contains a NaN or infinite number")
            } else {
                type_error(format!("`{what}` is not JSON-serialisable: {e}"))
            }
        })
}

/// A serde value from a Python dict; the error names `what` and the offending field.
pub fn from_dict<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> Result<T> {
    if !obj.is_instance_of::<PyDict>() {
        return Err(type_error(format!(
            "`{what}` must be a dict, got {}",
            obj.get_type().name()?
        )));
    }
    let text = to_json(obj, what)?;
    serde_json::from_str(&text).map_err(|e| {
        // serde_json names the position, not the field (a 3-element pair says "trailing
        // characters"): name the key the error is in.
        let field = match key_before(&text, e.column()) {
            // A missing field is reported at the object's end, after some other key.
            Some(k)
                if e.line() == 1
                    && !e.to_string().starts_with("missing field")
                    && !e.to_string().contains(&format!("`{k}`")) =>
            {
                format!("{what}.{k}")
            }
            _ => what.to_string(),
        };
        Error::invalid(&field, e)
    })
}

/// The last object key that starts before `column` (1-based) of one-line JSON `text`.
fn key_before(text: &str, column: usize) -> Option<String> {
    let head = text.get(..column.min(text.len()))?;
    let end = head.rfind("\":")?;
    let start = head[..end].rfind('"')?;
    Some(head[start + 1..end].to_string())
}

/// A serde value as a Python object (through JSON).
pub fn to_py<'py, T: Serialize>(py: Python<'py>, value: &T) -> Result<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| Error::invalid("result", e))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?)
}

/// A scenario from a preset name, a `.json`/`.toml` path, or a dict in the file format.
pub fn scenario_from_py(obj: &Bound<'_, PyAny>) -> Result<Scenario> {
    if obj.is_instance_of::<PyDict>() {
        let text = to_json(obj, "scenario")?;
        return Ok(Scenario::from_str_format(&text, false)?);
    }
    let os = obj.py().import("os")?;
    let path: String = if obj.is_instance_of::<PyString>() {
        obj.extract()?
    } else {
        os.call_method1("fspath", (obj,))
            .and_then(|p| p.extract())
            .map_err(|_| {
                type_error(format!(
                    "`scenario` must be a preset name, a path or a dict, got {}",
                    obj.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })?
    };
    Ok(Scenario::load(&path)?)
}

/// The measurement-noise override: `None` keeps the scenario's, `False` removes it, `True` or
/// `"paper"` is the paper's scenario-5 noise, a dict is `{"power", "sample_time", "seed"}`.
fn noise_from_py(obj: &Bound<'_, PyAny>) -> Result<Option<NoiseSpec>> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(obj.extract::<bool>()?.then(NoiseSpec::paper));
    }
    if obj.is_instance_of::<PyString>() {
        let s: String = obj.extract()?;
        return match s.as_str() {
            "paper" => Ok(Some(NoiseSpec::paper())),
            "off" | "none" => Ok(None),
            _ => Err(Error::value(format!(
                "unknown noise `{s}` (expected \"paper\", \"off\", a bool or a dict with power, sample_time, seed)"
            ))),
        };
    }
    let spec: NoiseSpec = from_dict(obj, "noise")?;
    spec.validate()?;
    Ok(Some(spec))
}

/// The scenario (`None`: hover) with the `noise` and `plant_params` overrides applied.
pub fn scenario_with(
    scenario: Option<&Bound<'_, PyAny>>,
    noise: Option<&Bound<'_, PyAny>>,
    plant_params: Option<BTreeMap<String, f64>>,
) -> Result<Scenario> {
    let mut scenario = match scenario {
        Some(s) => scenario_from_py(s)?,
        None => Scenario::preset("hover")?,
    };
    if let Some(n) = noise {
        scenario.noise = noise_from_py(n)?;
    }
    if let Some(overrides) = plant_params {
        for (name, value) in overrides {
            QuadParams::default()
                .get(&name)
                .map_err(|e| Error::value(format!("in `plant_params`: {e}")))?;
            scenario.params.overrides.insert(name, value);
        }
    }
    scenario.validate()?;
    Ok(scenario)
}

/// Table 1's parameters of `p` by name.
pub fn params_dict(p: &QuadParams) -> BTreeMap<&'static str, f64> {
    QuadParams::NAMES
        .iter()
        .map(|n| (*n, p.get(n).expect("known name")))
        .collect()
}

/// A seed from Python: `None` or an integer in `[0, 2**64)`.
pub fn seed_from_py(seed: Option<&Bound<'_, PyAny>>) -> Result<Option<u64>> {
    match seed {
        None => Ok(None),
        Some(s) if s.is_none() => Ok(None),
        Some(s) => s.extract::<u64>().map(Some).map_err(|_| {
            Error::value(format!(
                "seed must be None or an integer in [0, 2**64), got {}",
                s.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        }),
    }
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A numeric element an action can be copied into.
pub trait ActionElem: Copy {
    fn from_f64(v: f64) -> Self;
}

impl ActionElem for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

impl ActionElem for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
}

/// Copies an action (a float ndarray, or a sequence of real numbers) of exactly `shape` into
/// `out` (row-major). Wrong kinds of data raise `TypeError`, wrong shapes and non-finite values
/// `ValueError`; nothing is clipped here.
pub fn read_action<T: ActionElem>(
    obj: &Bound<'_, PyAny>,
    shape: &[usize],
    out: &mut [T],
) -> Result<()> {
    debug_assert_eq!(out.len(), shape.iter().product::<usize>());
    // Fast paths: float32 / float64 arrays of the right shape.
    if let Ok(a) = obj.cast::<PyArray<f32, IxDyn>>() {
        check_shape(a.shape(), shape)?;
        if a.is_c_contiguous() {
            // SAFETY: the GIL is held and no Rust code borrows this array mutably; the values
            // are copied out before the GIL can be released.
            let s = unsafe { a.as_slice() }.expect("contiguous");
            return copy_checked(s.iter().map(|v| *v as f64), shape, out);
        }
        let r = a.try_readonly().map_err(PyErr::from)?;
        return copy_checked(r.as_array().iter().map(|v| *v as f64), shape, out);
    }
    if let Ok(a) = obj.cast::<PyArray<f64, IxDyn>>() {
        check_shape(a.shape(), shape)?;
        if a.is_c_contiguous() {
            // SAFETY: as above.
            let s = unsafe { a.as_slice() }.expect("contiguous");
            return copy_checked(s.iter().copied(), shape, out);
        }
        let r = a.try_readonly().map_err(PyErr::from)?;
        return copy_checked(r.as_array().iter().copied(), shape, out);
    }
    let py = obj.py();
    let np = py.import(intern!(py, "numpy"))?;
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let dtype = a.dtype();
        if dtype.kind() != b'f' {
            return Err(type_error(format!(
                "action must be a floating-point array (float32 or float64), got dtype {}",
                dtype.str()?
            )));
        }
        check_shape(a.shape(), shape)?;
        let f64s = a.call_method1(intern!(py, "astype"), (np.getattr("float64")?,))?;
        return read_action(&f64s, shape, out);
    }
    // Sequences and scalars: through numpy, accepting real numbers only.
    let arr = np
        .call_method1(intern!(py, "asarray"), (obj,))
        .map_err(|e| {
            type_error(format!(
                "action must be an array of real numbers, got {}: {e}",
                type_name(obj)
            ))
        })?;
    let a = arr.cast::<PyUntypedArray>().map_err(PyErr::from)?;
    let kind = a.dtype().kind();
    if !matches!(kind, b'f' | b'i' | b'u') {
        return Err(type_error(format!(
            "action must be an array of real numbers, got {} of dtype {}",
            type_name(obj),
            a.dtype().str()?
        )));
    }
    check_shape(a.shape(), shape)?;
    let f64s = arr.call_method1(intern!(py, "astype"), (np.getattr("float64")?,))?;
    read_action(&f64s, shape, out)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn check_shape(got: &[usize], expected: &[usize]) -> Result<()> {
    if got != expected {
        return Err(Error::value(format!(
            "action has shape {}, expected {}",
            shape_str(got),
            shape_str(expected)
        )));
    }
    Ok(())
}

/// Copies finite values into `out`; the first non-finite one is a `ValueError` naming its index.
/// (Finite values beyond the f32 range saturate at its ends: the env clips to [-1, 1] anyway.)
fn copy_checked<T: ActionElem>(
    values: impl Iterator<Item = f64>,
    shape: &[usize],
    out: &mut [T],
) -> Result<()> {
    for (i, (o, v)) in out.iter_mut().zip(values).enumerate() {
        if !v.is_finite() {
            let at = if shape.len() == 2 {
                format!("[{}, {}]", i / shape[1], i % shape[1])
            } else {
                format!("[{i}]")
            };
            return Err(Error::value(format!("action{at} is not finite ({v})")));
        }
        *o = T::from_f64(v.clamp(-f32::MAX as f64, f32::MAX as f64));
    }
    Ok(())
}
