//! `Arm.map` and the `Map` it returns: Python's arguments as the command line's job and backend
//! ([`drmap::run::select`]), the map computed in memory without the interpreter
//! ([`drmap::run::plan`]), and its vectors handed to numpy without a copy.

use drmap::model::Model;
use drmap::run::map::MapValues;
use drmap::run::plan::MapPlan;
use drmap::run::select::{BackendChoice, BackendSpec, JobSpec};
use drmap::values::OwnedBlock;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{array, assignments, axis_range, names, numbers, rank_rule, shape_text, text};
use crate::errors::{internal, py_err, value_error};
use crate::progress::Watch;

/// The keyword arguments of `Arm.map`.
pub struct MapArgs<'a, 'py> {
    pub axes: Option<&'a Bound<'py, PyAny>>,
    pub set: Option<&'a Bound<'py, PyAny>>,
    pub slice: Option<&'a Bound<'py, PyAny>>,
    pub index: Option<&'a Bound<'py, PyAny>>,
    pub links: Option<&'a Bound<'py, PyAny>>,
    pub backend: &'a str,
    pub precision: &'a str,
    pub shard: Option<&'a Bound<'py, PyAny>>,
    pub scale: f64,
    pub weights: Option<&'a Bound<'py, PyAny>>,
    pub rank: &'a str,
    pub reach_dir: Option<&'a Bound<'py, PyAny>>,
    pub hand_axes: &'a str,
    pub ignore_limits: bool,
    pub adapter: Option<String>,
    pub progress: Option<&'a Bound<'py, PyAny>>,
}

/// `Arm.map` of `model`: the job and its shard checked by the crate, then the backend, then
/// the map computed without the interpreter.
pub fn map(py: Python<'_>, model: &Model, args: MapArgs<'_, '_>) -> PyResult<Map> {
    let spec = job_spec(&args)?;
    let shard = match args.shard {
        None => None,
        Some(s) => Some(match s.extract::<(u64, u64)>() {
            Ok((k, n)) => format!("{k}/{n}"),
            Err(_) => text(s)?,
        }),
    };
    let plan = MapPlan::new(model.clone(), &spec, shard.as_deref()).map_err(py_err)?;
    let backend = BackendSpec {
        choice: BackendChoice::parse(args.backend).map_err(py_err)?,
        precision: crate::convert::precision(args.precision)?,
        adapter: args.adapter,
    };
    let mut watch = Watch::new(py, args.progress, plan.cells(), 0, "drmap map", "cells")?;
    let mut notes = Vec::new();
    let result = py.detach(|| {
        plan.compute(&backend, &mut |m| notes.push(m), &mut |done, total| {
            watch.tick(done, total)
        })
    });
    let values = watch.finish(py, result)?;
    Map::new(py, &plan, values, notes)
}

/// The job of `map`'s arguments in the command line's words; the crate checks it.
fn job_spec(args: &MapArgs<'_, '_>) -> PyResult<JobSpec> {
    let mut spec = JobSpec {
        slice: args.slice.map(text).transpose()?,
        scale: args.scale,
        rank: rank_rule(args.rank, 1e-9)?,
        hand_axes: drmap::model::HandAxes::parse(args.hand_axes).map_err(py_err)?,
        ignore_limits: args.ignore_limits,
        ..JobSpec::default()
    };
    if let Some(axes) = args.axes {
        let d = axes.cast::<PyDict>().map_err(|_| {
            value_error(
                "axes: expected a dict {joint: (from, to, steps)}, e.g. {\"q2\": (1, 179, 179)}",
            )
        })?;
        for (k, v) in d.iter() {
            spec.axes.push(format!("{}={}", text(&k)?, axis_range(&v)?));
        }
    }
    if let Some(set) = args.set {
        spec.set = assignments(set, "set", "{joint: expression}")?
            .into_iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
    }
    if let Some(index) = args.index {
        spec.index = names(index, "index")?;
    }
    if let Some(links) = args.links {
        spec.links = match links.extract::<usize>() {
            Ok(j) => vec![j],
            Err(_) => links.extract::<Vec<usize>>().map_err(|_| {
                value_error("links: expected a link number (1-based) or a list of them")
            })?,
        };
    }
    spec.weights = args.weights.map(|w| numbers(w, "--weights")).transpose()?;
    if let Some(d) = args.reach_dir {
        spec.reach_dir = Some(
            numbers(d, "--reach-dir")?
                .iter()
                .map(f64::to_string)
                .collect::<Vec<_>>()
                .join(","),
        );
    }
    Ok(spec)
}

/// The maps of one `Arm.map` call: a read-only mapping from each map's name (`drmm_2`, …) to
/// its numpy array (the grid's shape, axes in the order given; float32 or float64; NaN where the
/// index is undefined), with `axes` (each axis' sample values, degrees), `meta` (what map.json
/// holds: the arm, slice, backend, statistics and peaks, timings) and `notes` (what the command
/// line would have printed, such as which backend `auto` chose).
#[pyclass(frozen, mapping, module = "drmap")]
pub struct Map {
    names: Vec<String>,
    arrays: Py<PyDict>,
    axes: Py<PyDict>,
    meta: Py<PyAny>,
    notes: Vec<String>,
    shape: Vec<usize>,
}

impl Map {
    /// The arrays take over the computed vectors: nothing is copied.
    fn new(py: Python<'_>, plan: &MapPlan, values: MapValues, notes: Vec<String>) -> PyResult<Map> {
        let MapValues { meta, maps } = values;
        let shape = plan.shape();
        let names = plan.names();
        let arrays = PyDict::new(py);
        for (name, values) in names.iter().zip(maps) {
            match values {
                OwnedBlock::F32(v) => arrays.set_item(name, array(py, &shape, v)?)?,
                OwnedBlock::F64(v) => arrays.set_item(name, array(py, &shape, v)?)?,
            }
        }
        let axes = PyDict::new(py);
        for (name, samples) in plan.axes() {
            let steps = samples.len();
            axes.set_item(name, array(py, &[steps], samples)?)?;
        }
        let json = serde_json::to_string(&meta).map_err(|e| internal(format!("map.json: {e}")))?;
        let meta = py.import("json")?.call_method1("loads", (json,))?;
        Ok(Map {
            names,
            arrays: arrays.unbind(),
            axes: axes.unbind(),
            meta: meta.unbind(),
            notes,
            shape,
        })
    }
}

#[pymethods]
impl Map {
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.arrays.bind(py).get_item(key)?.ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no map '{key}' (this one holds {})",
                self.names.join(", ")
            ))
        })
    }

    fn __len__(&self) -> usize {
        self.names.len()
    }

    fn __contains__(&self, key: &Bound<'_, PyAny>) -> bool {
        key.extract::<String>()
            .is_ok_and(|k| self.names.contains(&k))
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(PyList::new(py, &self.names)?.try_iter()?.into_any())
    }

    /// The maps' names, in the order asked for.
    fn keys(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The arrays, in the order of `keys()`.
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.arrays
            .bind(py)
            .values()
            .cast_into::<PyList>()
            .map_err(Into::into)
    }

    /// (name, array) pairs, in the order of `keys()`.
    fn items<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.arrays
            .bind(py)
            .items()
            .cast_into::<PyList>()
            .map_err(Into::into)
    }

    /// The array of `key`, or `default`.
    #[pyo3(signature = (key, default=None))]
    fn get<'py>(
        &self,
        py: Python<'py>,
        key: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self.arrays.bind(py).get_item(key)? {
            Some(a) => a,
            None => default.unwrap_or_else(|| py.None().into_bound(py)),
        })
    }

    /// Each axis' sample values, degrees: {name: array}, in the order of the arrays' dimensions.
    #[getter]
    fn axes<'py>(&self, py: Python<'py>) -> Bound<'py, PyDict> {
        self.axes
            .bind(py)
            .copy()
            .unwrap_or_else(|_| PyDict::new(py))
    }

    /// What map.json holds: the arm, the slice, the options, the backend and precision, each
    /// map's statistics and peak, and the timings.
    #[getter]
    fn meta<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.meta.bind(py).clone()
    }

    /// What the command line would have printed on the way (which backend `auto` chose, and why).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// The arrays' shape.
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.shape)
    }

    fn __repr__(&self) -> String {
        format!(
            "Map({} of shape {})",
            self.names.join(", "),
            shape_text(&self.shape)
        )
    }
}
