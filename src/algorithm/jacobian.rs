//! Jacobians of the chain in world axes: of a point fixed to a body, of a body's rotation, of a
//! link's point pⱼ and of the hand's task; and their velocity-product terms J̇q̇.

use super::kinematics::{Frames, Motion};
use crate::model::{JointKind, Model, Task};
use nalgebra::{DMatrix, DVector, Vector3};

/// 3×n Jacobian of the point `p` fixed to body `i` (0-based): column k ≤ i is aₖ × (p − oₖ)
/// for a revolute joint, aₖ for a prismatic one; columns beyond i are zero.
pub fn point_jacobian(model: &Model, frames: &Frames, i: usize, p: &Vector3<f64>) -> DMatrix<f64> {
    let mut jac = DMatrix::zeros(3, model.n());
    for k in 0..=i {
        let col = match model.joints[k].kind {
            JointKind::Revolute => frames.axis[k].cross(&(p - frames.origin(k))),
            JointKind::Prismatic => frames.axis[k],
        };
        jac.fixed_view_mut::<3, 1>(0, k).copy_from(&col);
    }
    jac
}

/// 3×n angular Jacobian of body `i`: aₖ for revolute joints k ≤ i.
pub fn angular_jacobian(model: &Model, frames: &Frames, i: usize) -> DMatrix<f64> {
    let mut jac = DMatrix::zeros(3, model.n());
    for k in 0..=i {
        if model.joints[k].kind == JointKind::Revolute {
            jac.fixed_view_mut::<3, 1>(0, k).copy_from(&frames.axis[k]);
        }
    }
    jac
}

/// Jⱼ: the 3×n Jacobian of link j's point pⱼ (1-based; j = n is the hand's position).
pub fn link_jacobian(model: &Model, frames: &Frames, j: usize) -> DMatrix<f64> {
    point_jacobian(model, frames, j - 1, &frames.point(model, j))
}

/// The hand's task Jacobian: its 3×n linear Jacobian (`position`) or the 6×n [linear; angular]
/// one (`pose`).
pub fn task_jacobian(model: &Model, frames: &Frames) -> DMatrix<f64> {
    let n = model.n();
    let linear = link_jacobian(model, frames, n);
    match model.task {
        Task::Position => linear,
        Task::Pose => {
            let mut jac = DMatrix::zeros(6, n);
            jac.rows_mut(0, 3).copy_from(&linear);
            jac.rows_mut(3, 3)
                .copy_from(&angular_jacobian(model, frames, n - 1));
            jac
        }
    }
}

/// J̇q̇ of the point `p` fixed to body `i`: its acceleration when q̈ = 0 and nothing pulls.
pub fn point_bias(
    model: &Model,
    frames: &Frames,
    qd: &[f64],
    i: usize,
    p: &Vector3<f64>,
) -> Vector3<f64> {
    let motion = Motion::new(model, frames, qd, &vec![0.0; model.n()], Vector3::zeros());
    motion.point_acceleration(frames, i, p)
}

/// J̇ₙq̇ of the hand's task (3 or 6 rows, as [`task_jacobian`]).
pub fn task_bias(model: &Model, frames: &Frames, qd: &[f64]) -> DVector<f64> {
    let n = model.n();
    let motion = Motion::new(model, frames, qd, &vec![0.0; n], Vector3::zeros());
    let hand = frames.point(model, n);
    let linear = motion.point_acceleration(frames, n - 1, &hand);
    match model.task {
        Task::Position => DVector::from_column_slice(linear.as_slice()),
        Task::Pose => {
            let angular = motion.alpha[n - 1];
            DVector::from_iterator(6, linear.iter().chain(angular.iter()).copied())
        }
    }
}
