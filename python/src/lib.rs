//! The compiled half of the Python package `drmap` (README.md#python): the crate's arms, indices,
//! maps and simulations, numpy in and out. Every check and computation is the crate's own
//! (`drmap::run::select`, `drmap::run::eval`, `drmap::run::map`, `drmap::analysis::simulate`); this file only turns
//! Python's arguments into the crate's descriptions and its results into numpy arrays. The
//! interpreter is released while the crate computes; it is taken back, at most every 0.1 s, to
//! report progress and to notice Ctrl-C.

use drmap::analysis::simulate::{Policy, Simulation, from_user};
use drmap::engine::{Job, Precision};
use drmap::export::map::Shard;
use drmap::indices::RankRule;
use drmap::model::Model;
use drmap::run::eval::Columns;
use drmap::run::map::{MapValues, compute_map};
use drmap::run::select::{ArmSource, ArmSpec, BackendChoice, BackendSpec, JobSpec};
use drmap::values::OwnedBlock;
use numpy::ndarray::{Array, IxDyn};
use numpy::{PyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyError, PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How often, at most, a computation takes the interpreter back for progress and Ctrl-C.
const TICK: Duration = Duration::from_millis(100);

/// Rows `eval` computes between two looks at progress and Ctrl-C; an `eval` of more rows
/// draws a tqdm bar by default.
const EVAL_CHUNK: usize = 4096;

/// Samples from which a simulation draws a tqdm bar by default.
const SIMULATE_BAR_FROM: u64 = 10_000;

/// The crate's error as a Python exception: `RuntimeError` for the GPU device and the
/// adapter (and a simulation that diverged), `KeyboardInterrupt` for an interrupt, `ValueError`
/// for everything else (bad arguments, files, slices, arms), each with the command line's
/// message.
fn py_err(e: drmap::Error) -> PyErr {
    use drmap::Error as E;
    match e {
        E::NoAdapter(_) | E::Device(_) | E::Simulation(_) | E::Accuracy(_) => {
            PyRuntimeError::new_err(e.to_string())
        }
        E::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A `ValueError` with `message`.
fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// Progress and Ctrl-C while the crate computes without the interpreter: every [`TICK`] (and at
/// the end) it takes the interpreter back, runs Python's signal handlers (so Ctrl-C raises
/// `KeyboardInterrupt` here) and reports (done, total) to a callback or a tqdm bar. A Python
/// exception from either stops the computation and is kept, to be raised once it has stopped.
struct Watch {
    report: Report,
    last: Instant,
    shown: u64,
    error: Option<PyErr>,
}

/// Where progress goes.
enum Report {
    /// Nowhere.
    Silent,
    /// `callback(done, total)`.
    Callback(Py<PyAny>),
    /// A `tqdm.auto.tqdm` bar.
    Bar(Py<PyAny>),
}

impl Watch {
    /// `progress`: None (the default) or True for a tqdm bar where tqdm is installed (drawn once
    /// a run lasts more than a second; by default only for runs of at least `bar_from` steps),
    /// False for none, or a callable taking (done, total). `unit` names the steps.
    fn new(
        py: Python<'_>,
        progress: Option<&Bound<'_, PyAny>>,
        total: u64,
        bar_from: u64,
        desc: &str,
        unit: &str,
    ) -> PyResult<Watch> {
        let bar = match progress {
            None => total >= bar_from,
            Some(p) if p.is_callable() => false,
            Some(p) => p.is_truthy()?,
        };
        let report = match progress {
            Some(p) if p.is_callable() => Report::Callback(p.clone().unbind()),
            _ if bar => match py.import("tqdm.auto") {
                Ok(tqdm) => {
                    let kwargs = PyDict::new(py);
                    kwargs.set_item("total", total)?;
                    kwargs.set_item("desc", desc)?;
                    kwargs.set_item("unit", unit)?;
                    kwargs.set_item("unit_scale", true)?;
                    kwargs.set_item("delay", 1.0)?;
                    kwargs.set_item("leave", false)?;
                    Report::Bar(tqdm.getattr("tqdm")?.call((), Some(&kwargs))?.unbind())
                }
                Err(_) => Report::Silent,
            },
            _ => Report::Silent,
        };
        Ok(Watch {
            report,
            last: Instant::now(),
            shown: 0,
            error: None,
        })
    }

    /// Called by the computation after each step; an `Err` stops it.
    fn tick(&mut self, done: u64, total: u64) -> drmap::Result<()> {
        if done < total && self.last.elapsed() < TICK {
            return Ok(());
        }
        self.last = Instant::now();
        Python::attach(|py| {
            let reported = py.check_signals().and_then(|()| match &self.report {
                Report::Silent => Ok(()),
                Report::Callback(f) => f.call1(py, (done, total)).map(drop),
                Report::Bar(bar) => {
                    let step = done.saturating_sub(self.shown);
                    self.shown = done;
                    bar.call_method1(py, "update", (step,)).map(drop)
                }
            });
            reported.map_err(|e| {
                self.error = Some(e);
                drmap::Error::Interrupted
            })
        })
    }

    /// The run's outcome as Python sees it: the kept exception first, then the crate's error.
    /// Closes the bar.
    fn finish<T>(self, py: Python<'_>, result: drmap::Result<T>) -> PyResult<T> {
        if let Report::Bar(bar) = &self.report {
            bar.call_method0(py, "close")?;
        }
        match (self.error, result) {
            (Some(e), _) => Err(e),
            (None, r) => r.map_err(py_err),
        }
    }
}

/// Text for the crate's parsers: a string as it is, anything else as `str()` makes it.
fn text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(value.str()?.to_cow()?.into_owned())
}

/// Names from a string (comma-separated, as on the command line) or a sequence of strings.
fn names(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<String>> {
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
fn assignments(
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
fn axis_range(value: &Bound<'_, PyAny>) -> PyResult<String> {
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
fn rank_rule(name: &str, tol: f64) -> PyResult<RankRule> {
    match name {
        "generic" => Ok(RankRule::Generic),
        "numerical" => Ok(RankRule::Numerical { tol }),
        other => Err(value_error(format!(
            "rank '{other}': expected generic or numerical"
        ))),
    }
}

/// `"f32"` or `"f64"`.
fn precision(name: &str) -> PyResult<Precision> {
    match name {
        "f32" => Ok(Precision::F32),
        "f64" => Ok(Precision::F64),
        other => Err(value_error(format!(
            "precision '{other}': expected f32 or f64"
        ))),
    }
}

/// Numbers from a sequence (or a comma-separated string, as on the command line).
fn numbers(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(s) = value.cast::<PyString>() {
        return drmap::export::csv::parse_numbers(&s.to_cow()?)
            .map_err(|e| value_error(format!("{what}: {e}")));
    }
    value
        .extract::<Vec<f64>>()
        .map_err(|_| value_error(format!("{what}: expected a sequence of numbers")))
}

/// A numpy array of `shape` that takes over `values` (no copy).
fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    values: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = Array::from_shape_vec(IxDyn(shape), values)
        .map_err(|e| PyRuntimeError::new_err(format!("internal: {e}")))?;
    Ok(PyArray::from_owned_array(py, a))
}

/// A robot arm: a serial chain of revolute and prismatic joints, planar (TOML, presets `paper`,
/// `paper-rod`) or spatial (URDF, presets `pa10`, `panda`). Positions are in degrees (revolute)
/// or metres (prismatic), q1 first.
#[pyclass(frozen, module = "drmap")]
struct Arm {
    model: Model,
}

/// Loads an arm with the keyword arguments of a URDF chain.
fn load(
    source: ArmSource,
    tip: Option<String>,
    task: Option<String>,
    lock: Option<&Bound<'_, PyAny>>,
    base: Option<String>,
    gravity: Option<f64>,
) -> PyResult<Arm> {
    let lock = match lock {
        None => Vec::new(),
        Some(l) => assignments(l, "lock", "{joint: position}")?
            .into_iter()
            .map(|(name, value)| drmap::run::select::parse_lock(&format!("{name}={value}")))
            .collect::<drmap::Result<_>>()
            .map_err(py_err)?,
    };
    let spec = ArmSpec {
        source,
        tip,
        base,
        task,
        lock,
        gravity,
    };
    Ok(Arm {
        model: spec.load().map_err(py_err)?,
    })
}

#[pymethods]
impl Arm {
    /// A built-in arm: `paper`, `paper-rod` (planar, 4 links), `pa10`, `panda` (spatial, URDF
    /// shipped with drmap; `tip`, `task`, `lock`, `base` cut their chain as for `from_urdf`).
    #[staticmethod]
    #[pyo3(signature = (name, *, tip=None, task=None, lock=None, base=None, gravity=None))]
    fn preset(
        name: String,
        tip: Option<String>,
        task: Option<String>,
        lock: Option<&Bound<'_, PyAny>>,
        base: Option<String>,
        gravity: Option<f64>,
    ) -> PyResult<Arm> {
        load(ArmSource::Preset(name), tip, task, lock, base, gravity)
    }

    /// A planar arm from its TOML description (docs/conventions.md#planar-toml-format).
    #[staticmethod]
    #[pyo3(signature = (path, *, gravity=None))]
    fn from_toml(path: PathBuf, gravity: Option<f64>) -> PyResult<Arm> {
        load(ArmSource::Toml(path), None, None, None, None, gravity)
    }

    /// A spatial serial arm from a URDF file: `tip` the hand's link (needed where the tree
    /// branches), `task` "position" (3 rows, the default) or "pose" (6), `lock` the positions of
    /// joints off the chain ({name: degrees or metres}, default 0), `base` the chain's base link
    /// (default the root), `gravity` its magnitude along −z (m/s², default 9.81).
    #[staticmethod]
    #[pyo3(signature = (path, *, tip=None, task=None, lock=None, base=None, gravity=None))]
    fn from_urdf(
        path: PathBuf,
        tip: Option<String>,
        task: Option<String>,
        lock: Option<&Bound<'_, PyAny>>,
        base: Option<String>,
        gravity: Option<f64>,
    ) -> PyResult<Arm> {
        load(ArmSource::Urdf(path), tip, task, lock, base, gravity)
    }

    /// The arm's name.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// The number of movable joints.
    #[getter]
    fn n(&self) -> usize {
        self.model.n()
    }

    /// The joints' names, q1 first (`q1`… for planar arms, the URDF's names otherwise).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names()
    }

    /// Each joint's unit: `deg` (revolute) or `m` (prismatic).
    #[getter]
    fn units(&self) -> Vec<&'static str> {
        self.model.joints.iter().map(|j| j.unit()).collect()
    }

    /// Each joint's (lower, upper) limits in degrees or metres, or None for a continuous joint.
    #[getter]
    fn limits(&self) -> Vec<Option<(f64, f64)>> {
        self.model
            .joints
            .iter()
            .map(|j| j.limits.map(|[lo, hi]| (j.to_user(lo), j.to_user(hi))))
            .collect()
    }

    /// Whether the arm is planar: revolute joints about x, links along z at q = 0, moving in
    /// the y–z plane (a TOML arm, or a URDF written so), which the fast paths compute.
    #[getter]
    fn planar(&self) -> bool {
        self.model.is_planar() || self.model.as_planar().is_some()
    }

    /// The names of the values `eval` returns, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        Columns::of(&self.model).header()
    }

    fn __repr__(&self) -> String {
        format!(
            "Arm('{}', n={}, joints=[{}])",
            self.model.name,
            self.model.n(),
            self.model.joint_names().join(", ")
        )
    }

    /// Every index of every link that has it at the configurations `q` (array-like of shape
    /// (..., n), degrees or metres), as `drmap eval` computes them (the f64 reference): a dict
    /// from `drmm_2`, `rmm_2`, `drmsi`, `manip_j`, `dynmanip_j`, `reach_j`, … (and
    /// `within_limits` for URDF arms) to float64 arrays of shape q.shape[:-1], NaN where an index
    /// is undefined. `scale` and `weights` shape the DRMSI, `rank` is "generic" or "numerical"
    /// (with `rank_tol`), `reach_dir` the direction of reach_j (x, y, z; or y, z for a planar
    /// arm). `progress` as for `map` (by default a bar only for more than 4096 rows).
    #[pyo3(signature = (q, *, scale=1.0, weights=None, rank="generic", rank_tol=1e-9, reach_dir=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        scale: f64,
        weights: Option<&Bound<'py, PyAny>>,
        rank: &str,
        rank_tol: f64,
        reach_dir: Option<&Bound<'py, PyAny>>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = &self.model;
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
        let rows: Vec<&[f64]> = flat.chunks(n).collect();
        if let Some(r) = rows.iter().position(|r| !r.iter().all(|x| x.is_finite())) {
            return Err(value_error(format!(
                "q row {r}: {:?} is not a configuration (every position must be finite)",
                rows[r]
            )));
        }
        let weights = weights.map(|w| numbers(w, "--weights")).transpose()?;
        let opts = drmap::run::eval::index_options(scale, weights, rank_rule(rank, rank_tol)?, n)
            .map_err(py_err)?;
        let dir = match reach_dir {
            Some(d) => drmap::run::eval::direction(&numbers(d, "--reach-dir")?, model)
                .map_err(|e| value_error(format!("--reach-dir: {e}")))?,
            None => nalgebra::Vector3::z(),
        };
        let columns = Columns::of(model);
        let mut watch = Watch::new(
            py,
            progress,
            rows.len() as u64,
            EVAL_CHUNK as u64 + 1,
            "drmap eval",
            "configs",
        )?;
        let total = rows.len() as u64;
        let result = py.detach(|| -> drmap::Result<Vec<Vec<f64>>> {
            let mut values = Vec::with_capacity(rows.len());
            for (c, chunk) in rows.chunks(EVAL_CHUNK).enumerate() {
                let first = c * EVAL_CHUNK;
                for (i, v) in drmap::run::eval::evaluate(model, &columns, chunk, &opts, &dir)
                    .into_iter()
                    .enumerate()
                {
                    values.push(v.map_err(|e| {
                        drmap::Error::Argument(format!("q row {}: {e}", first + i))
                    })?);
                }
                watch.tick(values.len() as u64, total)?;
            }
            Ok(values)
        });
        let values = watch.finish(py, result)?;
        let out = PyDict::new(py);
        let lead = &shape[..shape.len() - 1];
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

    /// Maps indices over a slice of configuration space, as `drmap map` does, in memory.
    ///
    /// `axes` {joint: (from, to, steps)} (or "from:to:steps") sweeps 1 to 3 joints, named `qK`
    /// or by their own (URDF) names, in degrees or metres (numpy.linspace sampling); `set` {joint: expression} fixes the others or sets
    /// them to linear expressions of the axes ("-q2/2", 30); joints neither swept nor set are 0.
    /// `slice` names a built-in slice ("paper") or a slice file (TOML) instead, whose axes
    /// `axes` may replace. `index` the indices (drmm, rmm, drmsi, manip, dynmanip, reach),
    /// `links` their links (default every link each exists for). `backend` "auto", "gpu",
    /// "cpu" or "reference"; `precision` "f32" or "f64" (the reference computes in f64).
    /// `shard` "K/N" or (K, N) computes part K of N of the grid (a 1-D array of its cells).
    /// `progress`: None (the default) or True draws a tqdm bar where tqdm is installed, once the
    /// map lasts more than a second; False none; or a callable taking (done, total). Ctrl-C
    /// stops the map with KeyboardInterrupt.
    ///
    /// Returns a `Map`: a mapping from names (`drmm_2`, …) to arrays of the grid's shape
    /// (float32 or float64, NaN where undefined), with `.axes` (each axis' sample values) and
    /// `.meta` (what map.json holds).
    #[pyo3(signature = (axes=None, *, set=None, slice=None, index=None, links=None, backend="auto", precision="f32", shard=None, scale=1.0, weights=None, rank="generic", reach_dir=None, ignore_limits=false, adapter=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn map(
        &self,
        py: Python<'_>,
        axes: Option<&Bound<'_, PyAny>>,
        set: Option<&Bound<'_, PyAny>>,
        slice: Option<&Bound<'_, PyAny>>,
        index: Option<&Bound<'_, PyAny>>,
        links: Option<&Bound<'_, PyAny>>,
        backend: &str,
        precision: &str,
        shard: Option<&Bound<'_, PyAny>>,
        scale: f64,
        weights: Option<&Bound<'_, PyAny>>,
        rank: &str,
        reach_dir: Option<&Bound<'_, PyAny>>,
        ignore_limits: bool,
        adapter: Option<String>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Map> {
        let job = self.job(
            axes,
            set,
            slice,
            index,
            links,
            scale,
            weights,
            rank,
            reach_dir,
            ignore_limits,
        )?;
        let shard = match shard {
            None => None,
            Some(s) => {
                let text = match s.extract::<(u64, u64)>() {
                    Ok((k, n)) => format!("{k}/{n}"),
                    Err(_) => text(s)?,
                };
                Some(Shard::parse(&text, job.len()).map_err(py_err)?)
            }
        };
        let spec = BackendSpec {
            choice: BackendChoice::parse(backend).map_err(py_err)?,
            precision: self::precision(precision)?,
            adapter,
        };
        let total = shard.map_or(job.len(), |s| s.len);
        let mut watch = Watch::new(py, progress, total, 0, "drmap map", "cells")?;
        let mut notes = Vec::new();
        let result = py.detach(|| -> drmap::Result<MapValues> {
            let mut backend = spec.open(&job, &mut |m| notes.push(m))?;
            let values = compute_map(backend.as_mut(), &job, shard, &mut |done, total| {
                watch.tick(done, total)
            })?;
            notes.extend(backend.fell_back());
            Ok(values)
        });
        let values = watch.finish(py, result)?;
        Map::new(py, &job, values, notes)
    }

    /// Integrates the arm's dynamics from `q0` (degrees or metres; `qd0` their rates, default
    /// at rest) for `duration` s in RK4 steps of `dt` s, as `drmap simulate` does, under
    /// `policy`: "free" (τ = 0), "hold" (τ = g(q)) or "drm-push" (the paper's §3.2: the hand's
    /// task accelerates at `hand_acc`, default 0, while the point of `link`, default 2, is pushed
    /// hardest along `dir`, default +z). Returns a dict of arrays: `t` (S,), `q` and `qd` (S, n)
    /// in degrees (metres), and `points` (S, n, 3), every link's point (the hand last) in metres
    /// (x = 0 for a planar arm, which moves in the y–z plane). `progress` as for `map` (by
    /// default a bar only for 10 000 samples or more).
    #[pyo3(signature = (q0, *, duration, dt, policy="free", qd0=None, link=None, dir=None, hand_acc=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        duration: f64,
        dt: f64,
        policy: &str,
        qd0: Option<&Bound<'py, PyAny>>,
        link: Option<usize>,
        dir: Option<&Bound<'py, PyAny>>,
        hand_acc: Option<&Bound<'py, PyAny>>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = &self.model;
        let n = model.n();
        let q0 = from_user(model, "--q0", &numbers(q0, "--q0")?).map_err(py_err)?;
        let qd0 = match qd0 {
            Some(v) => from_user(model, "--qd0", &numbers(v, "--qd0")?).map_err(py_err)?,
            None => vec![0.0; n],
        };
        let dir = dir.map(|d| numbers(d, "--dir")).transpose()?;
        let hand_acc = hand_acc.map(|a| numbers(a, "--hand-acc")).transpose()?;
        let policy = Policy::named(policy, link, dir.as_deref(), hand_acc.as_deref(), model)
            .map_err(py_err)?;
        let sim = Simulation::new(model, &q0, &qd0, policy, duration, dt).map_err(py_err)?;
        let samples = sim.steps() as u64 + 1;
        let mut watch = Watch::new(
            py,
            progress,
            samples,
            SIMULATE_BAR_FROM,
            "drmap simulate",
            "samples",
        )?;
        let result = py.detach(|| -> drmap::Result<[Vec<f64>; 4]> {
            let [mut t, mut q, mut qd, mut points] = [(); 4].map(|()| Vec::new());
            for (k, sample) in sim.enumerate() {
                let sample = sample?;
                t.push(sample.t);
                for (joint, (x, v)) in model
                    .joints
                    .iter()
                    .zip(sample.state.q.iter().zip(&sample.state.qd))
                {
                    q.push(joint.to_user(*x));
                    qd.push(joint.to_user(*v));
                }
                let frames = drmap::algorithm::Frames::new(model, &sample.state.q);
                for p in frames.points(model) {
                    points.extend([if model.is_planar() { 0.0 } else { p.x }, p.y, p.z]);
                }
                watch.tick(k as u64 + 1, samples)?;
            }
            Ok([t, q, qd, points])
        });
        let [t, q, qd, points] = watch.finish(py, result)?;
        let s = t.len();
        let out = PyDict::new(py);
        out.set_item("t", array(py, &[s], t)?)?;
        out.set_item("q", array(py, &[s, n], q)?)?;
        out.set_item("qd", array(py, &[s, n], qd)?)?;
        out.set_item("points", array(py, &[s, n, 3], points)?)?;
        Ok(out)
    }
}

impl Arm {
    /// The job of `map`'s arguments, checked by the crate.
    #[allow(clippy::too_many_arguments)]
    fn job(
        &self,
        axes: Option<&Bound<'_, PyAny>>,
        set: Option<&Bound<'_, PyAny>>,
        slice: Option<&Bound<'_, PyAny>>,
        index: Option<&Bound<'_, PyAny>>,
        links: Option<&Bound<'_, PyAny>>,
        scale: f64,
        weights: Option<&Bound<'_, PyAny>>,
        rank: &str,
        reach_dir: Option<&Bound<'_, PyAny>>,
        ignore_limits: bool,
    ) -> PyResult<Job> {
        let mut spec = JobSpec {
            slice: slice.map(text).transpose()?,
            scale,
            rank: rank_rule(rank, 1e-9)?,
            ignore_limits,
            ..JobSpec::default()
        };
        if let Some(axes) = axes {
            let d = axes.cast::<PyDict>().map_err(|_| {
                value_error("axes: expected a dict {joint: (from, to, steps)}, e.g. {\"q2\": (1, 179, 179)}")
            })?;
            for (k, v) in d.iter() {
                spec.axes.push(format!("{}={}", text(&k)?, axis_range(&v)?));
            }
        }
        if let Some(set) = set {
            spec.set = assignments(set, "set", "{joint: expression}")?
                .into_iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect();
        }
        if let Some(index) = index {
            spec.index = names(index, "index")?;
        }
        if let Some(links) = links {
            spec.links = match links.extract::<usize>() {
                Ok(j) => vec![j],
                Err(_) => links.extract::<Vec<usize>>().map_err(|_| {
                    value_error("links: expected a link number (1-based) or a list of them")
                })?,
            };
        }
        spec.weights = weights.map(|w| numbers(w, "--weights")).transpose()?;
        if let Some(d) = reach_dir {
            spec.reach_dir = Some(
                numbers(d, "--reach-dir")?
                    .iter()
                    .map(f64::to_string)
                    .collect::<Vec<_>>()
                    .join(","),
            );
        }
        spec.job(self.model.clone()).map_err(py_err)
    }
}

/// `(3, 5)`, as Python writes a shape.
fn shape_text(shape: &[usize]) -> String {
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

/// The maps of one `Arm.map` call: a read-only mapping from each map's name (`drmm_2`, …) to
/// its numpy array (the grid's shape, axes in the order given; float32 or float64; NaN where the
/// index is undefined), with `axes` (each axis' sample values, degrees), `meta` (what map.json
/// holds: the arm, slice, backend, statistics and peaks, timings) and `notes` (what the command
/// line would have printed, such as which backend `auto` chose).
#[pyclass(frozen, mapping, module = "drmap")]
struct Map {
    names: Vec<String>,
    arrays: Py<PyDict>,
    axes: Py<PyDict>,
    meta: Py<PyAny>,
    notes: Vec<String>,
    shape: Vec<usize>,
}

impl Map {
    /// The arrays take over the computed vectors: nothing is copied.
    fn new(py: Python<'_>, job: &Job, values: MapValues, notes: Vec<String>) -> PyResult<Map> {
        let MapValues { meta, maps } = values;
        let shape: Vec<usize> = match meta.shard {
            Some(s) => vec![s.len as usize],
            None => job.slice.dims(),
        };
        let names: Vec<String> = job.quantities.iter().map(|q| q.name()).collect();
        let arrays = PyDict::new(py);
        for (name, values) in names.iter().zip(maps) {
            match values {
                OwnedBlock::F32(v) => arrays.set_item(name, array(py, &shape, v)?)?,
                OwnedBlock::F64(v) => arrays.set_item(name, array(py, &shape, v)?)?,
            }
        }
        let axes = PyDict::new(py);
        for a in &job.slice.axes {
            let samples: Vec<f64> = (0..a.steps).map(|k| a.value(k)).collect();
            axes.set_item(a.name(), array(py, &[a.steps], samples)?)?;
        }
        let json = serde_json::to_string(&meta)
            .map_err(|e| PyRuntimeError::new_err(format!("internal: map.json: {e}")))?;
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

/// Dynamic Reconfiguration Manipulability maps and indices of redundant robot arms (planar, and
/// spatial from URDF), numpy in and out: the compiled half of the package `drmap`.
#[pymodule]
mod _drmap {
    #[pymodule_export]
    use super::{Arm, Map};

    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        // The built-in arms `Arm.preset` knows.
        m.add("PRESETS", drmap::load::preset_names())
    }
}
