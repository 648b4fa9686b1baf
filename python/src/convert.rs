//! Python ↔ Rust conversions of the hot path: actions in, info dicts out.

use numpy::{
    IxDyn, PyArray, PyArray1, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsmc_env::{EndReason, EpisodeStats, QuadEnv, StepInfo};

/// Names of the four tracked channels, the order of `errors` and of the metrics arrays.
pub const CHANNELS: [&str; 4] = ["x", "y", "z", "yaw"];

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
) -> PyResult<()> {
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
        let r = a.try_readonly()?;
        return copy_checked(r.as_array().iter().map(|v| *v as f64), shape, out);
    }
    if let Ok(a) = obj.cast::<PyArray<f64, IxDyn>>() {
        check_shape(a.shape(), shape)?;
        if a.is_c_contiguous() {
            // SAFETY: as above.
            let s = unsafe { a.as_slice() }.expect("contiguous");
            return copy_checked(s.iter().copied(), shape, out);
        }
        let r = a.try_readonly()?;
        return copy_checked(r.as_array().iter().copied(), shape, out);
    }
    let py = obj.py();
    let np = py.import(intern!(py, "numpy"))?;
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let dtype = a.dtype();
        if dtype.kind() != b'f' {
            return Err(PyTypeError::new_err(format!(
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
            PyTypeError::new_err(format!(
                "action must be an array of real numbers, got {}: {e}",
                type_name(obj)
            ))
        })?;
    let a = arr.cast::<PyUntypedArray>()?;
    let kind = a.dtype().kind();
    if !matches!(kind, b'f' | b'i' | b'u') {
        return Err(PyTypeError::new_err(format!(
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

fn check_shape(got: &[usize], expected: &[usize]) -> PyResult<()> {
    if got != expected {
        return Err(PyValueError::new_err(format!(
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
) -> PyResult<()> {
    for (i, (o, v)) in out.iter_mut().zip(values).enumerate() {
        if !v.is_finite() {
            let at = if shape.len() == 2 {
                format!("[{}, {}]", i / shape[1], i % shape[1])
            } else {
                format!("[{i}]")
            };
            return Err(PyValueError::new_err(format!(
                "action{at} is not finite ({v})"
            )));
        }
        *o = T::from_f64(v.clamp(-f32::MAX as f64, f32::MAX as f64));
    }
    Ok(())
}

/// `{"time": t, "errors": array([ex, ey, ez, eψ])}` of a reset.
pub fn reset_info<'py>(py: Python<'py>, env: &QuadEnv) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "time"), env.simulator().time())?;
    d.set_item(
        intern!(py, "errors"),
        PyArray1::from_slice(py, &env.errors()),
    )?;
    Ok(d)
}

/// The metrics of an episode as a dict (channel arrays in [`CHANNELS`] order).
pub fn metrics_dict<'py>(py: Python<'py>, s: &EpisodeStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "steps"), s.steps)?;
    d.set_item(intern!(py, "seconds"), s.seconds)?;
    d.set_item(intern!(py, "total_reward"), s.total_reward)?;
    d.set_item(intern!(py, "ise"), PyArray1::from_slice(py, &s.ise))?;
    d.set_item(intern!(py, "iae"), PyArray1::from_slice(py, &s.iae))?;
    d.set_item(intern!(py, "max_abs"), PyArray1::from_slice(py, &s.max_abs))?;
    let mse = s.mse();
    d.set_item(intern!(py, "mse"), PyArray1::from_slice(py, &mse))?;
    d.set_item(
        intern!(py, "rmse"),
        PyArray1::from_slice(py, &mse.map(f64::sqrt)),
    )?;
    Ok(d)
}

/// The info dict of a step: time and errors; at the episode's end also `end_reason` and
/// `metrics`.
pub fn step_info<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "time"), info.time)?;
    d.set_item(
        intern!(py, "errors"),
        PyArray1::from_slice(py, &info.errors),
    )?;
    if let Some(end) = info.end {
        add_end(py, &d, end, &info.stats)?;
    }
    Ok(d)
}

fn add_end(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    end: EndReason,
    stats: &EpisodeStats,
) -> PyResult<()> {
    d.set_item(intern!(py, "end_reason"), end.name())?;
    d.set_item(intern!(py, "metrics"), metrics_dict(py, stats)?)?;
    Ok(())
}
