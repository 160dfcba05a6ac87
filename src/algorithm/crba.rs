//! The joint-space inertia matrix M(q) by the composite-rigid-body algorithm.

use super::kinematics::Frames;
use crate::model::{JointKind, Model};
use nalgebra::DMatrix;

/// M(q): for l from the hand down, the composite body Cₗ of bodies l…n−1 moved by a unit rate of
/// joint l has linear momentum p and angular momentum L about its centre of mass c; M_kl (k ≤ l)
/// is the generalised force of that momentum on joint k: aₖ·(L + (c − oₖ) × p) for a revolute
/// joint, aₖ·p for a prismatic one. Each joint's armature is added to Mₗₗ (as MuJoCo does).
pub fn crba(model: &Model, frames: &Frames) -> DMatrix<f64> {
    let n = model.n();
    let mut m = DMatrix::zeros(n, n);
    let mut composite = crate::model::Inertia::zero();
    for l in (0..n).rev() {
        composite = composite.merged(&frames.inertia(model, l));
        let (al, ol) = (frames.axis[l], frames.origin(l));
        let c = composite.com;
        let (p, ang) = match model.joints[l].kind {
            JointKind::Revolute => (composite.mass * al.cross(&(c - ol)), composite.rot * al),
            JointKind::Prismatic => (composite.mass * al, nalgebra::Vector3::zeros()),
        };
        for k in 0..=l {
            let ak = frames.axis[k];
            let f = match model.joints[k].kind {
                JointKind::Revolute => ak.dot(&(ang + (c - frames.origin(k)).cross(&p))),
                JointKind::Prismatic => ak.dot(&p),
            };
            m[(k, l)] = f;
            m[(l, k)] = f;
        }
        // The rotor's inertia reflected through the gearing, on the joint's own diagonal entry.
        m[(l, l)] += model.joints[l].armature;
    }
    m
}
