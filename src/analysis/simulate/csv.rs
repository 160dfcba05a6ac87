//! The trajectory of `drmap simulate` as CSV (docs/outputs.md#simulate-csv): t, q1…qn and
//! qd1…qdn in degrees (metres), every link's point in metres, and the torques where asked for,
//! every number with `{}` (it round-trips).

use super::Sample;
use crate::model::Model;
use nalgebra::DVector;
use std::io::Write;

/// The trajectory's columns (`tau1…taun` last where the torques are written).
pub fn header(model: &Model, torques: bool) -> Vec<String> {
    let n = model.n();
    let mut h = vec!["t".to_string()];
    h.extend((1..=n).map(|i| format!("q{i}")));
    h.extend((1..=n).map(|i| format!("qd{i}")));
    for j in 1..=n {
        if model.is_planar() {
            h.extend([format!("tip_y_{j}"), format!("tip_z_{j}")]);
        } else {
            h.extend([format!("px_{j}"), format!("py_{j}"), format!("pz_{j}")]);
        }
    }
    if torques {
        h.extend((1..=n).map(|i| format!("tau{i}")));
    }
    h
}

/// One row: positions and rates in degrees (metres), points in metres (y, z of a planar arm),
/// then the torques `tau` where given.
pub fn write_sample(
    w: &mut impl Write,
    model: &Model,
    sample: &Sample,
    tau: Option<&DVector<f64>>,
) -> std::io::Result<()> {
    let state = &sample.state;
    write!(w, "{}", sample.t)?;
    for (joint, x) in model
        .joints
        .iter()
        .cycle()
        .zip(state.q.iter().chain(&state.qd))
    {
        write!(w, ",{}", joint.to_user(*x))?;
    }
    for p in sample.points(model) {
        if model.is_planar() {
            write!(w, ",{},{}", p.y, p.z)?;
        } else {
            write!(w, ",{},{},{}", p.x, p.y, p.z)?;
        }
    }
    for t in tau.into_iter().flatten() {
        write!(w, ",{t}")?;
    }
    w.write_all(b"\n")
}
