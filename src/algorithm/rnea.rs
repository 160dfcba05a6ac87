//! Inverse dynamics by recursive Newton–Euler: the joint torques of a motion, and from them the
//! Coriolis and centrifugal torques h(q, q̇) and the gravity torques g(q).

use super::kinematics::{Frames, Motion};
use crate::model::{JointKind, Model};
use nalgebra::{DVector, Vector3};

/// The torques that give accelerations `qdd` at (q, q̇) (`frames` at q), with gravity scaled by
/// `gravity_scale` (0 or 1), damping not included, each joint's armature accelerated with it (as
/// in [`super::crba`](fn@super::crba)). Forward pass: [`Motion`], gravity as the
/// base's upward acceleration; backward pass: the force and moment (about oᵢ) each joint
/// transmits to the bodies beyond it.
pub fn rnea(
    model: &Model,
    frames: &Frames,
    qd: &[f64],
    qdd: &[f64],
    gravity_scale: f64,
) -> DVector<f64> {
    let n = model.n();
    let motion = Motion::new(model, frames, qd, qdd, -gravity_scale * model.gravity);
    let mut tau = DVector::zeros(n);
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    let mut next_origin = Vector3::zeros();
    for i in (0..n).rev() {
        let body = frames.inertia(model, i);
        let oi = frames.origin(i);
        let a_com = motion.point_acceleration(frames, i, &body.com);
        let w = motion.omega[i];
        let f_com = body.mass * a_com;
        let n_com = body.rot * motion.alpha[i] + w.cross(&(body.rot * w));
        // The moment of the bodies beyond, moved from oᵢ₊₁ to oᵢ.
        moment = n_com + (body.com - oi).cross(&f_com) + moment + (next_origin - oi).cross(&force);
        force += f_com;
        tau[i] = match model.joints[i].kind {
            JointKind::Revolute => frames.axis[i].dot(&moment),
            JointKind::Prismatic => frames.axis[i].dot(&force),
        } + model.joints[i].armature * qdd[i];
        next_origin = oi;
    }
    tau
}

/// h(q, q̇): Coriolis and centrifugal torques.
pub fn coriolis(model: &Model, frames: &Frames, qd: &[f64]) -> DVector<f64> {
    rnea(model, frames, qd, &vec![0.0; model.n()], 0.0)
}

/// g(q): gravity torques.
pub fn gravity(model: &Model, frames: &Frames) -> DVector<f64> {
    let zero = vec![0.0; model.n()];
    rnea(model, frames, &zero, &zero, 1.0)
}

/// D q̇: viscous damping torques.
pub fn damping(model: &Model, qd: &[f64]) -> DVector<f64> {
    DVector::from_iterator(
        model.n(),
        model.joints.iter().zip(qd).map(|(j, v)| j.damping * v),
    )
}
