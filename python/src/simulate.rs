//! `Arm.simulate`: the arm's dynamics integrated under a policy, as `drmap simulate` does
//! ([`drmap::analysis::simulate`]), the trajectory back as numpy arrays.

use drmap::analysis::simulate::{Policy, Simulation};
use drmap::model::Model;
use drmap::run::arm::link_points;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, numbers};
use crate::errors::py_err;
use crate::progress::Watch;

/// Samples from which a simulation draws a tqdm bar by default.
const SIMULATE_BAR_FROM: u64 = 10_000;

/// The keyword arguments of `Arm.simulate`.
pub struct SimulateArgs<'a, 'py> {
    pub duration: f64,
    pub dt: f64,
    pub policy: &'a str,
    pub qd0: Option<&'a Bound<'py, PyAny>>,
    pub link: Option<usize>,
    pub dir: Option<&'a Bound<'py, PyAny>>,
    pub hand_acc: Option<&'a Bound<'py, PyAny>>,
    pub progress: Option<&'a Bound<'py, PyAny>>,
}

/// A trajectory in the user's units: times (s), positions and rates (degrees or metres, per
/// second), every link's point (metres), sample after sample.
#[derive(Default)]
struct Trajectory {
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    points: Vec<f64>,
}

/// `Arm.simulate` of `model` from `q0`: the policy and the simulation checked by the crate,
/// the samples computed without the interpreter, a dict of arrays back.
pub fn simulate<'py>(
    py: Python<'py>,
    model: &Model,
    q0: &Bound<'py, PyAny>,
    args: SimulateArgs<'_, 'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = model.n();
    let q0 = model
        .checked_from_user("--q0", &numbers(q0, "--q0")?)
        .map_err(py_err)?;
    let qd0 = match args.qd0 {
        Some(v) => model
            .checked_from_user("--qd0", &numbers(v, "--qd0")?)
            .map_err(py_err)?,
        None => vec![0.0; n],
    };
    let dir = args.dir.map(|d| numbers(d, "--dir")).transpose()?;
    let hand_acc = args
        .hand_acc
        .map(|a| numbers(a, "--hand-acc"))
        .transpose()?;
    let policy = Policy::named(
        args.policy,
        args.link,
        dir.as_deref(),
        hand_acc.as_deref(),
        model,
    )
    .map_err(py_err)?;
    let sim = Simulation::new(model, &q0, &qd0, policy, args.duration, args.dt).map_err(py_err)?;
    let samples = sim.steps() as u64 + 1;
    let mut watch = Watch::new(
        py,
        args.progress,
        samples,
        SIMULATE_BAR_FROM,
        "drmap simulate",
        "samples",
    )?;
    let result = py.detach(|| -> drmap::Result<Trajectory> {
        let mut out = Trajectory::default();
        for (k, sample) in sim.enumerate() {
            let sample = sample?;
            out.t.push(sample.t);
            for (joint, (x, v)) in model
                .joints
                .iter()
                .zip(sample.state.q.iter().zip(&sample.state.qd))
            {
                out.q.push(joint.to_user(*x));
                out.qd.push(joint.to_user(*v));
            }
            out.points
                .extend(link_points(model, &sample.state.q).into_iter().flatten());
            watch.tick(k as u64 + 1, samples)?;
        }
        Ok(out)
    });
    let Trajectory { t, q, qd, points } = watch.finish(py, result)?;
    let s = t.len();
    let out = PyDict::new(py);
    out.set_item("t", array(py, &[s], t)?)?;
    out.set_item("q", array(py, &[s, n], q)?)?;
    out.set_item("qd", array(py, &[s, n], qd)?)?;
    out.set_item("points", array(py, &[s, n, 3], points)?)?;
    Ok(out)
}
