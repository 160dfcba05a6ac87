//! Python's arguments in the command line's words, and the crate's vectors as numpy arrays.

use drmap::indices::RankRule;
use drmap::values::Precision;
use numpy::ndarray::{Array, IxDyn};
use numpy::{PyArray, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::errors::{internal, value_error};

/// Text for the crate's parsers: a string as it is, anything else as `str()` makes it.
pub fn text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(value.str()?.to_cow()?.into_owned())
}

/// Names from a string (comma-separated, as on the command line) or a sequence of strings.
pub fn names(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<String>> {
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(s
            .to_cow()?
            .split(',')
            .map(|x| x.trim().to_string())
            .collect());
    }
    value
        .try_iter()
        .map_err(|_| value_error(format!("{what}: expected a string or a list of strings")))?
        .map(|item| {
            item?
                .extract::<String>()
                .map_err(|_| value_error(format!("{what}: expected a string or a list of strings")))
        })
        .collect()
}

/// `{name: value}` or `[(name, value), ...]` as `NAME=TEXT` strings, the command line's form.
pub fn assignments(
    value: &Bound<'_, PyAny>,
    what: &str,
    form: &str,
) -> PyResult<Vec<(String, String)>> {
    let items: Vec<Bound<'_, PyAny>> = if let Ok(d) = value.cast::<PyDict>() {
        d.items().iter().collect()
    } else {
        value
            .try_iter()
            .map_err(|_| value_error(format!("{what}: expected a dict {form}")))?
            .collect::<PyResult<_>>()?
    };
    items
        .iter()
        .map(|item| {
            let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item
                .extract()
                .map_err(|_| value_error(format!("{what}: expected a dict {form}")))?;
            Ok((text(&k)?, text(&v)?))
        })
        .collect()
}

/// An axis value: `"from:to:steps"` or `(from, to, steps)`.
pub fn axis_range(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.cast::<PyString>().is_ok() {
        return text(value);
    }
    match value.try_iter() {
        Ok(parts) => {
            let parts: Vec<String> = parts.map(|p| text(&p?)).collect::<PyResult<_>>()?;
            Ok(parts.join(":"))
        }
        Err(_) => text(value),
    }
}

/// `"generic"` or `"numerical"`.
pub fn rank_rule(name: &str, tol: f64) -> PyResult<RankRule> {
    match name {
        "generic" => Ok(RankRule::Generic),
        "numerical" => Ok(RankRule::Numerical { tol }),
        other => Err(value_error(format!(
            "rank '{other}': expected generic or numerical"
        ))),
    }
}

/// `"f32"` or `"f64"`.
pub fn precision(name: &str) -> PyResult<Precision> {
    match name {
        "f32" => Ok(Precision::F32),
        "f64" => Ok(Precision::F64),
        other => Err(value_error(format!(
            "precision '{other}': expected f32 or f64"
        ))),
    }
}

/// Numbers from a sequence (or a comma-separated string, as on the command line).
pub fn numbers(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(s) = value.cast::<PyString>() {
        return drmap::export::csv::parse_numbers(&s.to_cow()?)
            .map_err(|e| value_error(format!("{what}: {e}")));
    }
    value
        .extract::<Vec<f64>>()
        .map_err(|_| value_error(format!("{what}: expected a sequence of numbers")))
}

/// A numpy array of `shape` that takes over `values` (no copy).
pub fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    values: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = Array::from_shape_vec(IxDyn(shape), values).map_err(internal)?;
    Ok(PyArray::from_owned_array(py, a))
}

/// `(3, 5)`, as Python writes a shape.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
