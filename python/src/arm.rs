//! The `Arm` class: loading an arm (presets, TOML, URDF), its properties, and its three
//! computations, whose bodies live beside it: `eval` ([`crate::eval`]), `map` ([`crate::map`])
//! and `simulate` ([`crate::simulate`]). Every Python-visible method is declared here, with its
//! signature and docstring, in one `#[pymethods]` block (pyo3 allows one per class without its
//! `multiple-pymethods` feature, which would add a dependency).

use drmap::model::Model;
use drmap::run::eval::Columns;
use drmap::run::select::{ArmSource, ArmSpec};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

use crate::convert::assignments;
use crate::errors::py_err;
use crate::eval::EvalArgs;
use crate::map::{Map, MapArgs};
use crate::simulate::SimulateArgs;

/// A robot arm: a serial chain of revolute and prismatic joints, planar (TOML, presets `paper`,
/// `paper-rod`) or spatial (URDF or MJCF, presets `pa10`, `panda`, `panda-mjcf`). Positions are in degrees (revolute)
/// or metres (prismatic), q1 first.
#[pyclass(frozen, module = "drmap")]
pub struct Arm {
    pub model: Model,
}

/// Loads an arm with the keyword arguments of a URDF chain.
fn load(
    source: ArmSource,
    tip: Option<String>,
    task: Option<String>,
    lock: Option<&Bound<'_, PyAny>>,
    base: Option<String>,
    gravity: Option<f64>,
    xacro_args: Option<&Bound<'_, PyAny>>,
) -> PyResult<Arm> {
    let xacro_args = match xacro_args {
        None => Vec::new(),
        Some(a) => assignments(a, "xacro_args", "{name: value}")?,
    };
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
        xacro_args,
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
        load(
            ArmSource::Preset(name),
            tip,
            task,
            lock,
            base,
            gravity,
            None,
        )
    }

    /// A planar arm from its TOML description (docs/conventions.md#planar-toml-format).
    #[staticmethod]
    #[pyo3(signature = (path, *, gravity=None))]
    fn from_toml(path: PathBuf, gravity: Option<f64>) -> PyResult<Arm> {
        load(ArmSource::Toml(path), None, None, None, None, gravity, None)
    }

    /// A spatial serial arm from a URDF file: `tip` the hand's link (needed where the tree
    /// branches), `task` "position" (3 rows, the default) or "pose" (6), `lock` the positions of
    /// joints off the chain ({name: degrees or metres}, default 0), `base` the chain's base link
    /// (default the root), `gravity` its magnitude along −z (m/s², default 9.81). A xacro file is
    /// expanded by the `xacro` program first, with `xacro_args` ({name: value}).
    #[staticmethod]
    #[pyo3(signature = (path, *, tip=None, task=None, lock=None, base=None, gravity=None, xacro_args=None))]
    fn from_urdf(
        path: PathBuf,
        tip: Option<String>,
        task: Option<String>,
        lock: Option<&Bound<'_, PyAny>>,
        base: Option<String>,
        gravity: Option<f64>,
        xacro_args: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Arm> {
        let source = ArmSource::Urdf(path);
        load(source, tip, task, lock, base, gravity, xacro_args)
    }

    /// A spatial serial arm from an MJCF file (MuJoCo's XML): `tip` the hand's body or site,
    /// `base` the chain's base body (default the world body); `task`, `lock`, `gravity` as for
    /// `from_urdf`.
    #[staticmethod]
    #[pyo3(signature = (path, *, tip=None, task=None, lock=None, base=None, gravity=None))]
    fn from_mjcf(
        path: PathBuf,
        tip: Option<String>,
        task: Option<String>,
        lock: Option<&Bound<'_, PyAny>>,
        base: Option<String>,
        gravity: Option<f64>,
    ) -> PyResult<Arm> {
        load(ArmSource::Mjcf(path), tip, task, lock, base, gravity, None)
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
    /// arm), `hand_axes` which rows of a pose task the hand's own indices take ("all", "trans",
    /// "rot": `drmap eval --axes`). `progress` as for `map` (by default a bar only for more than
    /// 4096 rows).
    #[pyo3(signature = (q, *, scale=1.0, weights=None, rank="generic", rank_tol=1e-9, reach_dir=None, hand_axes="all", progress=None))]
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
        hand_axes: &str,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let args = EvalArgs {
            scale,
            weights,
            rank,
            rank_tol,
            hand_axes,
            reach_dir,
            progress,
        };
        crate::eval::eval(py, &self.model, q, args)
    }

    /// Maps indices over a slice of configuration space, as `drmap map` does, in memory.
    ///
    /// `axes` {joint: (from, to, steps)} (or "from:to:steps") sweeps 1 to 3 joints, named `qK`
    /// or by their own (URDF) names, in degrees or metres (numpy.linspace sampling); `set` {joint: expression} fixes the others or sets
    /// them to linear expressions of the axes ("-q2/2", 30); joints neither swept nor set are 0.
    /// `slice` names a built-in slice ("paper") or a slice file (TOML) instead, whose axes
    /// `axes` may replace. `index` the indices (drmm, rmm, drmsi, manip, dynmanip, reach, and
    /// each product's `_minsv` and `_invcond`), `links` their links (default every link each
    /// exists for); `hand_axes` which rows of a pose task the hand's own indices take ("all",
    /// "trans", "rot": `drmap map --axes`). `backend` "auto", "gpu",
    /// "cpu" or "reference"; `precision` "f32" or "f64" (the reference computes in f64).
    /// `shard` "K/N" or (K, N) computes part K of N of the grid (a 1-D array of its cells).
    /// `progress`: None (the default) or True draws a tqdm bar where tqdm is installed, once the
    /// map lasts more than a second; False none; or a callable taking (done, total). Ctrl-C
    /// stops the map with KeyboardInterrupt.
    ///
    /// Returns a `Map`: a mapping from names (`drmm_2`, …) to arrays of the grid's shape
    /// (float32 or float64, NaN where undefined), with `.axes` (each axis' sample values) and
    /// `.meta` (what map.json holds).
    #[pyo3(signature = (axes=None, *, set=None, slice=None, index=None, links=None, backend="auto", precision="f32", shard=None, scale=1.0, weights=None, rank="generic", reach_dir=None, hand_axes="all", ignore_limits=false, adapter=None, progress=None))]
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
        hand_axes: &str,
        ignore_limits: bool,
        adapter: Option<String>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Map> {
        let args = MapArgs {
            axes,
            set,
            slice,
            index,
            links,
            backend,
            precision,
            shard,
            scale,
            weights,
            rank,
            reach_dir,
            hand_axes,
            ignore_limits,
            adapter,
            progress,
        };
        crate::map::map(py, &self.model, args)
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
        let args = SimulateArgs {
            duration,
            dt,
            policy,
            qd0,
            link,
            dir,
            hand_acc,
            progress,
        };
        crate::simulate::simulate(py, &self.model, q0, args)
    }

    /// The kinematics at `q` (degrees or metres, q1 first), in SI units (rad, m): `skeleton`
    /// (n+1, 3), joint 1's origin then every link's point, the hand last; `link_jacobians`
    /// (n, 3, n), the Jacobian Jⱼ of each link's point; `task_jacobian` (3 or 6, n), the hand's
    /// task ([linear; angular] for a pose task). The numbers drmap's indices are made of, for
    /// comparison with other libraries (the tests compare them with Pinocchio's).
    fn kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        crate::inspect::kinematics(py, &self.model, q)
    }

    /// The dynamics at `q` (degrees or metres) moving at `qd` (per second, default at rest),
    /// in SI units: `M` (n, n), `h` (Coriolis and centrifugal torques), `g` (gravity torques),
    /// `damping` (D q̇) and `qdd`, the acceleration (rad/s² or m/s²) under the joint torques
    /// `tau` (N m or N, default 0): M q̈ + h + g + D q̇ = τ.
    #[pyo3(signature = (q, *, qd=None, tau=None))]
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: Option<&Bound<'py, PyAny>>,
        tau: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        crate::inspect::dynamics(py, &self.model, q, qd, tau)
    }
}
