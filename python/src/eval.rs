//! `Arm.eval`: every index at given configurations, as `drmap eval` computes them
//! ([`drmap::run::eval`]).

use drmap::model::Model;
use drmap::run::eval::Columns;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, numbers, rank_rule, shape_text};
use crate::errors::{py_err, value_error};
use crate::progress::Watch;

/// Rows `eval` computes between two looks at progress and Ctrl-C; an `eval` of more rows
/// draws a tqdm bar by default.
const EVAL_CHUNK: usize = 4096;

/// The keyword arguments of `Arm.eval`.
pub struct EvalArgs<'a, 'py> {
    pub scale: f64,
    pub weights: Option<&'a Bound<'py, PyAny>>,
    pub rank: &'a str,
    pub rank_tol: f64,
    pub hand_axes: &'a str,
    pub reach_dir: Option<&'a Bound<'py, PyAny>>,
    pub progress: Option<&'a Bound<'py, PyAny>>,
}

/// `Arm.eval` of `model` at `q`: the configurations checked, the values computed without the
/// interpreter, a dict of arrays of shape q.shape[:-1] back.
pub fn eval<'py>(
    py: Python<'py>,
    model: &Model,
    q: &Bound<'py, PyAny>,
    args: EvalArgs<'_, 'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = model.n();
    let (shape, flat) = configurations(py, model, q)?;
    let rows: Vec<&[f64]> = flat.chunks(n).collect();
    let weights = args.weights.map(|w| numbers(w, "--weights")).transpose()?;
    let rank = rank_rule(args.rank, args.rank_tol)?;
    let hand_axes = drmap::model::HandAxes::parse(args.hand_axes).map_err(py_err)?;
    let opts = drmap::run::eval::index_options(args.scale, weights, rank, hand_axes, model)
        .map_err(py_err)?;
    let dir = match args.reach_dir {
        Some(d) => drmap::run::eval::direction(&numbers(d, "--reach-dir")?, model)
            .map_err(|e| value_error(format!("--reach-dir: {e}")))?,
        None => nalgebra::Vector3::z(),
    };
    let columns = Columns::of(model);
    let evaluation = drmap::run::eval::Evaluation {
        model,
        columns: &columns,
        opts: &opts,
        dir,
    };
    let total = rows.len() as u64;
    let mut watch = Watch::new(
        py,
        args.progress,
        total,
        EVAL_CHUNK as u64 + 1,
        "drmap eval",
        "configs",
    )?;
    let result = py.detach(|| -> drmap::Result<Vec<Vec<f64>>> {
        let mut values = Vec::with_capacity(rows.len());
        for (c, chunk) in rows.chunks(EVAL_CHUNK).enumerate() {
            let first = c * EVAL_CHUNK;
            for (i, v) in evaluation.values(chunk).into_iter().enumerate() {
                values.push(
                    v.map_err(|e| drmap::Error::Argument(format!("q row {}: {e}", first + i)))?,
                );
            }
            watch.tick(values.len() as u64, total)?;
        }
        Ok(values)
    });
    let values = watch.finish(py, result)?;
    columns_dict(py, &columns, &shape[..shape.len() - 1], &values)
}

/// `q` as float64 (numpy.asarray), checked: of shape (..., n), every position finite. Returns
/// its shape and its values in C order.
fn configurations(
    py: Python<'_>,
    model: &Model,
    q: &Bound<'_, PyAny>,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let n = model.n();
    let np = py.import("numpy")?;
    let q = np.call_method1("asarray", (q, np.getattr("float64")?))?;
    let q = q.cast_into::<PyArrayDyn<f64>>()?;
    let shape = q.shape().to_vec();
    if shape.last() != Some(&n) {
        return Err(value_error(format!(
            "q has shape {}; expected (..., {n}): one column per joint of the arm '{}' ({}), \
             degrees or metres",
            shape_text(&shape),
            model.name,
            model.joint_names().join(", ")
        )));
    }
    let flat: Vec<f64> = q.readonly().as_array().iter().copied().collect();
    if let Some(r) = flat
        .chunks(n)
        .position(|r| !r.iter().all(|x| x.is_finite()))
    {
        return Err(value_error(format!(
            "q row {r}: {:?} is not a configuration (every position must be finite)",
            &flat[r * n..(r + 1) * n]
        )));
    }
    Ok((shape, flat))
}

/// The values of every row as a dict of arrays of shape `lead`, one per column
/// (`within_limits` as booleans).
fn columns_dict<'py>(
    py: Python<'py>,
    columns: &Columns,
    lead: &[usize],
    values: &[Vec<f64>],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (k, name) in columns.header().iter().enumerate() {
        let column: Vec<f64> = values.iter().map(|v| v[k]).collect();
        if name == "within_limits" {
            let flags: Vec<bool> = column.iter().map(|&x| x == 1.0).collect();
            out.set_item(name, array(py, lead, flags)?)?;
        } else {
            out.set_item(name, array(py, lead, column)?)?;
        }
    }
    Ok(out)
}
