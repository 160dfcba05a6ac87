//! Rigid-body dynamics of the planar arm (paper Eq. 1): M(q) q̈ + h(q, q̇) + g(q) + D q̇ = τ.
//! Reference code in f64: the inertia matrix from SPEC §1, recursive Newton–Euler for inverse
//! dynamics, Cholesky-based forward dynamics and a classic RK4 step.

use crate::kinematics::Pose;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Vector2};

/// x̂ × v in the y–z plane: the velocity of a point at offset v on a body turning at unit rate.
fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// (a × b)·x̂ for vectors in the y–z plane.
fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// M_kl = Σ_{i ≥ max(k,l)} [ mᵢ (cᵢ − o_k)·(cᵢ − o_l) + Iᵢ ]  (SPEC §1).
pub fn mass_matrix(robot: &Robot, pose: &Pose) -> DMatrix<f64> {
    let n = robot.n();
    DMatrix::from_fn(n, n, |k, l| {
        (k.max(l)..n)
            .map(|i| {
                let link = &robot.links[i];
                link.mass * (pose.com[i] - pose.origin[k]).dot(&(pose.com[i] - pose.origin[l]))
                    + link.inertia
            })
            .sum()
    })
}

/// Inverse dynamics by recursive Newton–Euler: the torques that give accelerations `qdd` at
/// (q, q̇) with gravity scaled by `gravity_scale` (0 or 1), friction not included.
pub fn rnea(
    robot: &Robot,
    pose: &Pose,
    qd: &[f64],
    qdd: &[f64],
    gravity_scale: f64,
) -> DVector<f64> {
    let n = robot.n();
    // Forward: absolute angular rates and accelerations, and each centre of mass's acceleration.
    // Gravity enters as an upward acceleration of the base.
    let mut w = 0.0;
    let mut a = 0.0;
    let mut acc_joint = Vector2::new(0.0, gravity_scale * robot.gravity);
    let mut acc_com = Vec::with_capacity(n);
    let mut rates = Vec::with_capacity(n);
    for i in 0..n {
        w += qd[i];
        a += qdd[i];
        rates.push(a);
        let rel = |d: Vector2<f64>| a * perp(d) - w * w * d;
        let r_com = pose.com[i] - pose.origin[i];
        let r_tip = pose.origin[i + 1] - pose.origin[i];
        acc_com.push(acc_joint + rel(r_com));
        acc_joint += rel(r_tip);
    }
    // Backward: force and moment each joint transmits to the link beyond it.
    let mut tau = DVector::zeros(n);
    let mut force = Vector2::zeros();
    let mut moment = 0.0;
    for i in (0..n).rev() {
        let link = &robot.links[i];
        let f_com = link.mass * acc_com[i];
        let r_com = pose.com[i] - pose.origin[i];
        let r_tip = pose.origin[i + 1] - pose.origin[i];
        moment = link.inertia * rates[i] + moment + cross(r_com, f_com) + cross(r_tip, force);
        force += f_com;
        tau[i] = moment;
    }
    tau
}

/// h(q, q̇): Coriolis and centrifugal torques.
pub fn coriolis(robot: &Robot, pose: &Pose, qd: &[f64]) -> DVector<f64> {
    rnea(robot, pose, qd, &vec![0.0; robot.n()], 0.0)
}

/// g(q): gravity torques.
pub fn gravity(robot: &Robot, pose: &Pose) -> DVector<f64> {
    let zero = vec![0.0; robot.n()];
    rnea(robot, pose, &zero, &zero, 1.0)
}

/// D q̇: viscous friction torques.
pub fn friction(robot: &Robot, qd: &[f64]) -> DVector<f64> {
    DVector::from_iterator(
        robot.n(),
        robot.links.iter().zip(qd).map(|(l, v)| l.friction * v),
    )
}

/// τ = M q̈ + h + g + D q̇.
pub fn inverse_dynamics(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
    let pose = Pose::new(robot, q);
    rnea(robot, &pose, qd, qdd, 1.0) + friction(robot, qd)
}

/// q̈ = M⁻¹ (τ − h − g − D q̇), solved with a Cholesky factor of M.
pub fn forward_dynamics(robot: &Robot, q: &[f64], qd: &[f64], tau: &[f64]) -> DVector<f64> {
    let pose = Pose::new(robot, q);
    let bias = rnea(robot, &pose, qd, &vec![0.0; robot.n()], 1.0) + friction(robot, qd);
    let rhs = DVector::from_column_slice(tau) - bias;
    mass_matrix(robot, &pose)
        .cholesky()
        .expect("the inertia matrix of a valid robot is positive definite")
        .solve(&rhs)
}

/// Kinetic energy ½ q̇ᵀ M q̇ plus potential energy Σ mᵢ g cᵢ,z.
pub fn energy(robot: &Robot, q: &[f64], qd: &[f64]) -> f64 {
    let pose = Pose::new(robot, q);
    let v = DVector::from_column_slice(qd);
    let kinetic = 0.5 * (v.transpose() * mass_matrix(robot, &pose) * &v)[0];
    let potential: f64 = robot
        .links
        .iter()
        .zip(&pose.com)
        .map(|(l, c)| l.mass * robot.gravity * c.y)
        .sum();
    kinetic + potential
}

/// The state (q, q̇) of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Joint angles, rad.
    pub q: Vec<f64>,
    /// Joint rates, rad/s.
    pub qd: Vec<f64>,
}

/// One classic fourth-order Runge–Kutta step of q̈ = `accel`(q, q̇). The acceleration (not the
/// torque) is the input so that controllers that act on the state can be integrated too.
pub fn rk4_step(
    state: &State,
    dt: f64,
    mut accel: impl FnMut(&[f64], &[f64]) -> DVector<f64>,
) -> State {
    let n = state.q.len();
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    let k1v = state.qd.clone();
    let k1a = accel(&state.q, &state.qd);
    let (q2, v2) = (
        add(&state.q, &k1v, dt / 2.0),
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
    let q = (0..n)
        .map(|i| state.q[i] + dt / 6.0 * (k1v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]))
        .collect();
    let qd = (0..n)
        .map(|i| state.qd[i] + dt / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]))
        .collect();
    State { q, qd }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{random_config, random_robot};
    use rand::{Rng, SeedableRng};

    #[test]
    fn mass_matrix_is_spd_and_equals_inverse_dynamics_of_unit_accelerations() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(2);
        for n in 2..=8 {
            for _ in 0..5 {
                let robot = random_robot(&mut rng, n);
                let q = random_config(&mut rng, n);
                let pose = Pose::new(&robot, &q);
                let m = mass_matrix(&robot, &pose);
                assert!((&m - m.transpose()).amax() < 1e-14);
                let eig = m.clone().symmetric_eigen();
                assert!(eig.eigenvalues.min() > 0.0, "{}", eig.eigenvalues);
                let zero = vec![0.0; n];
                for c in 0..n {
                    let mut unit = zero.clone();
                    unit[c] = 1.0;
                    let col = rnea(&robot, &pose, &zero, &unit, 0.0);
                    assert!((col - m.column(c)).amax() < 1e-12);
                }
                // M is also Σ mᵢ Jcᵢᵀ Jcᵢ + Iᵢ ωᵢᵀωᵢ, from the centre-of-mass Jacobians.
                let mut m2 = DMatrix::zeros(n, n);
                for i in 1..=n {
                    let jc = pose.com_jacobian(i);
                    let link = &robot.links[i - 1];
                    m2 += link.mass * jc.transpose() * &jc;
                    let w = DMatrix::from_fn(1, n, |_, c| if c < i { 1.0 } else { 0.0 });
                    m2 += link.inertia * w.transpose() * w;
                }
                assert!((m2 - &m).amax() < 1e-12);
            }
        }
    }

    #[test]
    fn coriolis_matches_christoffel_symbols_of_m() {
        // hₖ = Σᵢⱼ (∂M_ki/∂q_j − ½ ∂M_ij/∂q_k) q̇ᵢ q̇ⱼ, derivatives by central differences.
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for n in 2..=6 {
            let robot = random_robot(&mut rng, n);
            let q = random_config(&mut rng, n);
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let eps = 1e-6;
            let dm: Vec<DMatrix<f64>> = (0..n)
                .map(|c| {
                    let mut qp = q.clone();
                    let mut qm = q.clone();
                    qp[c] += eps;
                    qm[c] -= eps;
                    (mass_matrix(&robot, &Pose::new(&robot, &qp))
                        - mass_matrix(&robot, &Pose::new(&robot, &qm)))
                        / (2.0 * eps)
                })
                .collect();
            let h = coriolis(&robot, &Pose::new(&robot, &q), &qd);
            for k in 0..n {
                let mut expected = 0.0;
                for i in 0..n {
                    for j in 0..n {
                        expected += (dm[j][(k, i)] - 0.5 * dm[k][(i, j)]) * qd[i] * qd[j];
                    }
                }
                assert!((expected - h[k]).abs() < 1e-6, "{expected} {}", h[k]);
            }
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        let robot = random_robot(&mut rng, 5);
        let q = random_config(&mut rng, 5);
        let g = gravity(&robot, &Pose::new(&robot, &q));
        let zero = vec![0.0; 5];
        for c in 0..5 {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[c] += 1e-6;
            qm[c] -= 1e-6;
            let d = (energy(&robot, &qp, &zero) - energy(&robot, &qm, &zero)) / 2e-6;
            assert!((d - g[c]).abs() < 1e-6, "{d} {}", g[c]);
        }
    }

    #[test]
    fn energy_is_conserved_without_torque_or_friction() {
        let mut robot = Robot::preset("paper").unwrap();
        for l in &mut robot.links {
            l.friction = 0.0;
        }
        let mut state = State {
            q: vec![0.3, -0.5, 0.8, 0.2],
            qd: vec![0.5, -1.0, 0.7, 1.5],
        };
        let e0 = energy(&robot, &state.q, &state.qd);
        let tau = [0.0; 4];
        for _ in 0..10_000 {
            state = rk4_step(&state, 1e-4, |q, qd| forward_dynamics(&robot, q, qd, &tau));
        }
        let e1 = energy(&robot, &state.q, &state.qd);
        // the arm moved a lot, yet the energy stayed
        assert!((state.q[0] - 0.3).abs() > 0.1);
        assert!(((e1 - e0) / e0.abs()).abs() < 1e-8, "{e0} {e1}");
    }

    #[test]
    fn friction_dissipates_energy() {
        let robot = Robot::preset("paper").unwrap();
        let mut state = State {
            q: vec![0.3, -0.5, 0.8, 0.2],
            qd: vec![0.5, -1.0, 0.7, 1.5],
        };
        let mut e = energy(&robot, &state.q, &state.qd);
        for _ in 0..20 {
            state = rk4_step(&state, 1e-3, |q, qd| {
                forward_dynamics(&robot, q, qd, &[0.0; 4])
            });
            let e1 = energy(&robot, &state.q, &state.qd);
            assert!(e1 < e);
            e = e1;
        }
    }
}
