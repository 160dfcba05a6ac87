//! The algorithms checked against each other and against finite differences, on random chains
//! (random axes, placements, inertias, 2…12 joints, some prismatic) and on the presets.

use super::*;
use crate::model::{Model, Task};
use crate::testing::{random_chain, random_q};
use nalgebra::{DMatrix, DVector, Rotation3, Vector3};
use rand::{Rng, SeedableRng};

/// Random chains of every size, both tasks, and the shipped spatial presets.
fn models() -> Vec<Model> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let mut out: Vec<Model> = (2..=12)
        .map(|n| {
            let task = if n % 2 == 0 {
                Task::Position
            } else {
                Task::Pose
            };
            random_chain(&mut rng, n, task)
        })
        .collect();
    let opts = crate::load::urdf::ChainOptions::default();
    out.push(Model::preset("panda", &opts).unwrap());
    out.push(Model::preset("pa10", &opts).unwrap());
    out.push(Model::preset("paper", &opts).unwrap());
    out
}

fn random_qd(rng: &mut impl Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-1.5..1.5)).collect()
}

/// q + h eₖ.
fn shifted(q: &[f64], k: usize, h: f64) -> Vec<f64> {
    let mut q = q.to_vec();
    q[k] += h;
    q
}

/// ∂f/∂qₖ at q by the central difference of step h.
fn central<T>(f: impl Fn(&[f64]) -> T, q: &[f64], k: usize, h: f64) -> T
where
    T: std::ops::Sub<Output = T> + std::ops::Div<f64, Output = T>,
{
    (f(&shifted(q, k, h)) - f(&shifted(q, k, -h))) / (2.0 * h)
}

/// Asserts that column `c` of the 3-row Jacobian `jac` is `fd`, its finite difference, within
/// `tol`; `what` names the Jacobian in the message.
fn assert_column(jac: &DMatrix<f64>, c: usize, fd: &Vector3<f64>, tol: f64, what: &str) {
    let col = Vector3::new(jac[(0, c)], jac[(1, c)], jac[(2, c)]);
    assert!((fd - col).norm() < tol, "{what} column {c}: {fd} {col}");
}

/// J̇q̇ = d/dt (J(q(t)) q̇) along q(t) = q + t q̇ at t = 0, by central differences of step `h`,
/// of the Jacobian `jacobian` at a configuration.
fn rate_along(
    q: &[f64],
    qd: &[f64],
    h: f64,
    jacobian: impl Fn(&[f64]) -> DMatrix<f64>,
) -> DVector<f64> {
    let along = |t: f64| {
        let qt: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + t * b).collect();
        jacobian(&qt) * DVector::from_column_slice(qd)
    };
    (along(h) - along(-h)) / (2.0 * h)
}

#[test]
fn mass_matrix_is_spd_and_equals_inverse_dynamics_of_unit_accelerations() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(12);
    for model in models() {
        let n = model.n();
        for _ in 0..4 {
            let q = random_q(&mut rng, &model);
            let frames = Frames::new(&model, &q);
            let m = crba(&model, &frames);
            let scale = m.amax();
            assert!((&m - m.transpose()).amax() <= 1e-14 * scale);
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "{}: {eig}", model.name);
            let zero = vec![0.0; n];
            for c in 0..n {
                let mut unit = zero.clone();
                unit[c] = 1.0;
                let col = rnea(&model, &frames, &zero, &unit, 0.0);
                assert!(
                    (col - m.column(c)).amax() <= 1e-12 * scale,
                    "{} column {c}",
                    model.name
                );
            }
            // M is also Σ mᵢ Jcᵢᵀ Jcᵢ + Jωᵢᵀ Iᵢ Jωᵢ, from the centre-of-mass and angular Jacobians.
            let mut m2 = DMatrix::zeros(n, n);
            for i in 0..n {
                let body = frames.inertia(&model, i);
                let jc = point_jacobian(&model, &frames, i, &body.com);
                let jw = angular_jacobian(&model, &frames, i);
                let rot = DMatrix::from_iterator(3, 3, body.rot.iter().copied());
                m2 += body.mass * jc.transpose() * &jc + jw.transpose() * rot * &jw;
            }
            assert!((m2 - &m).amax() <= 1e-12 * scale, "{}", model.name);
        }
    }
}

#[test]
fn jacobians_and_their_rates_match_finite_differences() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(13);
    let h = 1e-6;
    for model in models() {
        let n = model.n();
        let q = random_q(&mut rng, &model);
        let qd = random_qd(&mut rng, n);
        let frames = Frames::new(&model, &q);
        for j in 1..=n {
            let jac = link_jacobian(&model, &frames, j);
            for c in 0..n {
                let d = central(|q| Frames::new(&model, q).point(&model, j), &q, c, h);
                assert_column(&jac, c, &d, 1e-8, &format!("{} J{j}", model.name));
            }
            let fd = rate_along(&q, &qd, h, |qt| {
                link_jacobian(&model, &Frames::new(&model, qt), j)
            });
            let bias = point_bias(&model, &frames, &qd, j - 1, &frames.point(&model, j));
            let fd = Vector3::new(fd[0], fd[1], fd[2]);
            assert!(
                (fd - bias).norm() < 1e-6 * (1.0 + bias.norm()),
                "{fd} {bias}"
            );
        }
        // The angular Jacobian: R(q + h eₖ) R(q − h eₖ)ᵀ ≈ exp(2h [ωₖ]ₓ).
        let jw = angular_jacobian(&model, &frames, n - 1);
        for c in 0..n {
            let r = |s: f64| Frames::new(&model, &shifted(&q, c, s)).body[n - 1].rotation;
            let w: Vector3<f64> = (r(h) * r(-h).inverse()).scaled_axis() / (2.0 * h);
            assert_column(&jw, c, &w, 1e-7, &format!("{} Jω", model.name));
        }
        // The task's rate, both rows of a pose task.
        let fd = rate_along(&q, &qd, h, |qt| {
            task_jacobian(&model, &Frames::new(&model, qt))
        });
        let bias = task_bias(&model, &frames, &qd);
        assert!(
            (&fd - &bias).norm() < 1e-6 * (1.0 + bias.norm()),
            "{fd} {bias}"
        );
    }
}

#[test]
fn coriolis_matches_christoffel_symbols_of_m() {
    // hₖ = Σᵢⱼ (∂M_ki/∂q_j − ½ ∂M_ij/∂q_k) q̇ᵢ q̇ⱼ, derivatives by central differences.
    let mut rng = rand::rngs::StdRng::seed_from_u64(14);
    for model in models() {
        let n = model.n();
        let q = random_q(&mut rng, &model);
        let qd = random_qd(&mut rng, n);
        let eps = 1e-6;
        let m_at = |q: &[f64]| crba(&model, &Frames::new(&model, q));
        let dm: Vec<DMatrix<f64>> = (0..n).map(|c| central(m_at, &q, c, eps)).collect();
        let h = coriolis(&model, &Frames::new(&model, &q), &qd);
        let scale = 1.0 + h.amax();
        for k in 0..n {
            let mut expected = 0.0;
            for i in 0..n {
                for j in 0..n {
                    expected += (dm[j][(k, i)] - 0.5 * dm[k][(i, j)]) * qd[i] * qd[j];
                }
            }
            assert!(
                (expected - h[k]).abs() < 1e-6 * scale,
                "{} h{k}: {expected} {}",
                model.name,
                h[k]
            );
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(15);
    for model in models() {
        let q = random_q(&mut rng, &model);
        let g = gravity(&model, &Frames::new(&model, &q));
        let at_rest = vec![0.0; model.n()];
        let potential = |q: &[f64]| energy(&model, q, &at_rest);
        for c in 0..model.n() {
            let d = central(potential, &q, c, 1e-6);
            assert!(
                (d - g[c]).abs() < 1e-6 * (1.0 + g.amax()),
                "{} g{c}: {d} {}",
                model.name,
                g[c]
            );
        }
    }
}

#[test]
fn energy_is_conserved_without_torque_or_damping() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(16);
    let opts = crate::load::urdf::ChainOptions::default();
    let chains = [
        Model::preset("panda", &opts).unwrap(),
        Model::preset("paper", &opts).unwrap(),
        random_chain(&mut rng, 5, Task::Position),
    ];
    for mut model in chains {
        for j in &mut model.joints {
            j.damping = 0.0;
        }
        let n = model.n();
        let mut state = State {
            q: random_q(&mut rng, &model),
            qd: random_qd(&mut rng, n),
        };
        let q0 = state.q.clone();
        let e0 = energy(&model, &state.q, &state.qd);
        let tau = vec![0.0; n];
        for _ in 0..10_000 {
            state = rk4_step(&state, 1e-4, |q, qd| {
                forward_dynamics(&model, q, qd, &tau).unwrap()
            });
        }
        let e1 = energy(&model, &state.q, &state.qd);
        // the arm moved a lot, yet the energy stayed
        assert!(q0.iter().zip(&state.q).any(|(a, b)| (a - b).abs() > 0.1));
        assert!(
            ((e1 - e0) / e0.abs()).abs() <= 1e-8,
            "{}: {e0} {e1}",
            model.name
        );
    }
}

#[test]
fn damping_dissipates_energy() {
    let model = crate::testing::preset("paper");
    let mut state = State {
        q: vec![0.3, -0.5, 0.8, 0.2],
        qd: vec![0.5, -1.0, 0.7, 1.5],
    };
    let mut e = energy(&model, &state.q, &state.qd);
    for _ in 0..20 {
        state = rk4_step(&state, 1e-3, |q, qd| {
            forward_dynamics(&model, q, qd, &[0.0; 4]).unwrap()
        });
        let e1 = energy(&model, &state.q, &state.qd);
        assert!(e1 < e);
        e = e1;
    }
}

#[test]
fn planar_kinematics_follow_the_conventions() {
    let model = crate::testing::preset("paper");
    let frames = Frames::new(&model, &[0.0; 4]);
    // at zero every link points up, and the hand is at 4 × 0.3 m
    assert!((frames.point(&model, 4) - Vector3::new(0.0, 0.0, 1.2)).norm() < 1e-15);
    // a positive angle turns the arm about +x, towards −y
    let frames = Frames::new(&model, &[0.1, 0.0, 0.0, 0.0]);
    assert!(frames.point(&model, 4).y < 0.0);
    let expected =
        Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1) * Vector3::new(0.0, 0.0, 1.2);
    assert!((frames.point(&model, 4) - expected).norm() < 1e-15);
}
