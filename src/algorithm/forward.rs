//! Forward dynamics (paper Eq. 1 solved for q̈), the arm's energy and the RK4 step.

use super::kinematics::Frames;
use super::{crba, damping, rnea};
use crate::model::Model;
use nalgebra::DVector;

/// q̈ = M⁻¹ (τ − h − g − D q̇), solved with a Cholesky factor of M; `None` where M is not
/// positive definite.
pub fn forward_dynamics(model: &Model, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<DVector<f64>> {
    let frames = Frames::new(model, q);
    let bias = rnea(model, &frames, qd, &vec![0.0; model.n()], 1.0) + damping(model, qd);
    let rhs = DVector::from_column_slice(tau) - bias;
    Some(crba(model, &frames).cholesky()?.solve(&rhs))
}

/// Kinetic energy ½ q̇ᵀ M q̇ plus potential energy −Σ mᵢ g·cᵢ.
pub fn energy(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let frames = Frames::new(model, q);
    let v = DVector::from_column_slice(qd);
    let kinetic = 0.5 * v.dot(&(crba(model, &frames) * &v));
    let potential: f64 = (0..model.n())
        .map(|i| {
            let body = frames.inertia(model, i);
            -body.mass * model.gravity.dot(&body.com)
        })
        .sum();
    kinetic + potential
}

/// The state (q, q̇) of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Joint positions, rad or m.
    pub q: Vec<f64>,
    /// Joint rates, rad/s or m/s.
    pub qd: Vec<f64>,
}

/// One classic fourth-order Runge–Kutta step of q̈ = `accel`(q, q̇). The acceleration (not the
/// torque) is the input so that controllers that act on the state can be integrated too.
pub fn rk4_step(
    state: &State,
    dt: f64,
    mut accel: impl FnMut(&[f64], &[f64]) -> DVector<f64>,
) -> State {
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    let k1a = accel(&state.q, &state.qd);
    let (q2, v2) = (
        add(&state.q, &state.qd, dt / 2.0),
        add(&state.qd, k1a.as_slice(), dt / 2.0),
    );
    let k2a = accel(&q2, &v2);
    let (q3, v3) = (
        add(&state.q, &v2, dt / 2.0),
        add(&state.qd, k2a.as_slice(), dt / 2.0),
    );
    let k3a = accel(&q3, &v3);
    let (q4, v4) = (add(&state.q, &v3, dt), add(&state.qd, k3a.as_slice(), dt));
    let k4a = accel(&q4, &v4);
    let n = state.q.len();
    let q = (0..n)
        .map(|i| state.q[i] + dt / 6.0 * (state.qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]))
        .collect();
    let qd = (0..n)
        .map(|i| state.qd[i] + dt / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]))
        .collect();
    State { q, qd }
}
