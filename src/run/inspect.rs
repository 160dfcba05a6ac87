//! The kinematics and dynamics of an arm at one state, as numbers a face can hand on: the link
//! points and their Jacobians, the task Jacobian, M, h, g, D q̇ and the forward dynamics. What
//! an outside oracle (Pinocchio, MuJoCo) is compared with; the Python module exposes it as
//! `Arm.kinematics` and `Arm.dynamics`.

use crate::algorithm::{
    Frames, coriolis, crba, damping, forward_dynamics, gravity, link_jacobian, singular_inertia,
    task_jacobian,
};
use crate::error::{Error, Result};
use crate::model::Model;

/// The kinematics at q (model units: rad or m). Matrices are row-major `Vec<Vec<f64>>`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Kinematics {
    /// Joint 1's origin, then every link point p₁…pₙ (the hand last), m, in the base frame.
    pub skeleton: Vec<[f64; 3]>,
    /// Jⱼ (3×n) of each link point p₁…pₙ (the hand's position last).
    pub link_jacobians: Vec<Vec<Vec<f64>>>,
    /// The hand's task Jacobian (3×n for `position`, 6×n [linear; angular] for `pose`).
    pub task_jacobian: Vec<Vec<f64>>,
}

/// The dynamics at (q, q̇): M(q) q̈ + h(q, q̇) + g(q) + D q̇ = τ.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Dynamics {
    /// M(q), n×n.
    pub mass_matrix: Vec<Vec<f64>>,
    /// h(q, q̇): Coriolis and centrifugal torques.
    pub coriolis: Vec<f64>,
    /// g(q): gravity torques.
    pub gravity: Vec<f64>,
    /// D q̇: viscous damping torques.
    pub damping: Vec<f64>,
    /// q̈ under the torques τ given (zero where none were), damping included.
    pub acceleration: Vec<f64>,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn check_len(model: &Model, what: &str, v: &[f64]) -> Result<()> {
    if v.len() == model.n() {
        Ok(())
    } else {
        Err(Error::Argument(format!(
            "{what} has {} values; the arm has {} joints",
            v.len(),
            model.n()
        )))
    }
}

/// The link points and Jacobians at q (model units).
pub fn kinematics(model: &Model, q: &[f64]) -> Result<Kinematics> {
    check_len(model, "q", q)?;
    let frames = Frames::new(model, q);
    Ok(Kinematics {
        skeleton: frames
            .skeleton(model)
            .iter()
            .map(|p| [p.x, p.y, p.z])
            .collect(),
        link_jacobians: (1..=model.n())
            .map(|j| rows(&link_jacobian(model, &frames, j)))
            .collect(),
        task_jacobian: rows(&task_jacobian(model, &frames)),
    })
}

/// M, h, g and D q̇ at (q, q̇), and q̈ under `tau` (model units).
pub fn dynamics(model: &Model, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<Dynamics> {
    check_len(model, "q", q)?;
    check_len(model, "qd", qd)?;
    check_len(model, "tau", tau)?;
    let frames = Frames::new(model, q);
    let acceleration =
        forward_dynamics(model, q, qd, tau).ok_or_else(|| singular_inertia(model))?;
    Ok(Dynamics {
        mass_matrix: rows(&crba(model, &frames)),
        coriolis: coriolis(model, &frames, qd).iter().copied().collect(),
        gravity: gravity(model, &frames).iter().copied().collect(),
        damping: damping(model, qd).iter().copied().collect(),
        acceleration: acceleration.iter().copied().collect(),
    })
}
