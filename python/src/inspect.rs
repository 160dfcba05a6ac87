//! `Arm.kinematics` and `Arm.dynamics`: the numbers drmap's indices are made of, at one state,
//! for comparison with an outside library (Pinocchio, MuJoCo) — `drmap::run::inspect`.

use drmap::model::Model;
use drmap::run::inspect;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, numbers};
use crate::errors::py_err;

/// A matrix of rows as a float64 array of shape (rows, cols).
fn matrix<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> PyResult<Bound<'py, PyAny>> {
    let cols = rows.first().map_or(0, Vec::len);
    Ok(array(py, &[rows.len(), cols], rows.concat())?.into_any())
}

/// Positions (and rates) from the user's units (degrees or metres) into the model's.
fn state(model: &Model, value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    model
        .checked_from_user(what, &numbers(value, what)?)
        .map_err(py_err)
}

/// The link points and Jacobians at q.
pub fn kinematics<'py>(
    py: Python<'py>,
    model: &Model,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let k = inspect::kinematics(model, &state(model, q, "q")?).map_err(py_err)?;
    let out = PyDict::new(py);
    let n = model.n();
    out.set_item("skeleton", array(py, &[n + 1, 3], k.skeleton.concat())?)?;
    let jac: Vec<f64> = k
        .link_jacobians
        .iter()
        .flatten()
        .flatten()
        .copied()
        .collect();
    out.set_item("link_jacobians", array(py, &[n, 3, n], jac)?)?;
    out.set_item("task_jacobian", matrix(py, &k.task_jacobian)?)?;
    Ok(out)
}

/// M, h, g, D q̇ and q̈ under τ at (q, q̇).
pub fn dynamics<'py>(
    py: Python<'py>,
    model: &Model,
    q: &Bound<'py, PyAny>,
    qd: Option<&Bound<'py, PyAny>>,
    tau: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = model.n();
    let q = state(model, q, "q")?;
    let qd = qd.map_or(Ok(vec![0.0; n]), |v| state(model, v, "qd"))?;
    let tau = tau.map_or(Ok(vec![0.0; n]), |v| numbers(v, "tau"))?;
    let d = inspect::dynamics(model, &q, &qd, &tau).map_err(py_err)?;
    let out = PyDict::new(py);
    out.set_item("M", matrix(py, &d.mass_matrix)?)?;
    out.set_item("h", array(py, &[n], d.coriolis)?)?;
    out.set_item("g", array(py, &[n], d.gravity)?)?;
    out.set_item("damping", array(py, &[n], d.damping)?)?;
    out.set_item("qdd", array(py, &[n], d.acceleration)?)?;
    Ok(out)
}
