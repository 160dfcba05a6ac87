//! The reference indices (SPEC §3), in f64 with nalgebra, written literally from the paper:
//! full matrices, SVD and pseudo-inverse, no closed forms. Everything else is checked against this.

use crate::dynamics::mass_matrix;
use crate::kinematics::Pose;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Vector2};

/// How many singular values enter the products `drmm_j` and `rmm_j`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum RankRule {
    /// rⱼ = min(2, j, n − j): the generic rank; the measures fall continuously to 0 at singularities.
    Generic,
    /// The paper-literal count of singular values above `tol` · σ₁ of the unprojected matrix
    /// (Jⱼ M⁻¹ for the DRMM, Jⱼ for the RMM), so that Λⱼ ≈ 0 counts as rank 0.
    Numerical {
        /// Relative tolerance.
        tol: f64,
    },
}

/// Options of the indices: the rank rule and the DRMSI weights and scale.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct IndexOptions {
    /// Which singular values the products take.
    pub rank: RankRule,
    /// Singular-value scale s of the DRMSI (the paper uses 100).
    pub scale: f64,
    /// Weights aⱼ of the DRMSI, one per intermediate link; `None` is all ones.
    pub weights: Option<Vec<f64>>,
}

impl Default for IndexOptions {
    fn default() -> Self {
        IndexOptions {
            rank: RankRule::Generic,
            scale: 1.0,
            weights: None,
        }
    }
}

impl IndexOptions {
    /// Weight aⱼ of link j (1-based).
    pub fn weight(&self, j: usize) -> f64 {
        self.weights.as_ref().map_or(1.0, |w| w[j - 1])
    }
}

/// Relative threshold on σ₂/σ₁ of Jₙ M⁻¹ under which the hand counts as singular and the
/// reconfiguration indices as undefined (NaN) in f64.
pub const HAND_SINGULAR_F64: f64 = 64.0 * f64::EPSILON;

/// Generic rank of Λⱼ: min(2, j, n − j), and never more than the n − 2 dimensions of the
/// null space of Jₙ M⁻¹ (which only binds for n = 2: an arm without redundancy has Λⱼ = 0).
pub fn generic_rank(n: usize, j: usize) -> usize {
    2.min(j).min(n - j).min(n - 2)
}

/// Every index of SPEC §3 at one configuration (vectors indexed by link − 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Indices {
    /// DRMM of links 1…n−1 (paper Eq. 23).
    pub drmm: Vec<f64>,
    /// Kinematic reconfiguration manipulability of links 1…n−1.
    pub rmm: Vec<f64>,
    /// Σⱼ aⱼ Vⱼ (paper Eq. 24).
    pub drmsi: f64,
    /// Yoshikawa's manipulability of links 1…n.
    pub manip: Vec<f64>,
    /// Yoshikawa's dynamic manipulability of links 1…n (paper Eq. 8).
    pub dynmanip: Vec<f64>,
}

/// The pseudo-inverse by SVD, cutting singular values below 1e-12 of the largest.
pub fn pinv(a: &DMatrix<f64>) -> DMatrix<f64> {
    let svd = a.clone().svd(true, true);
    let cut = 1e-12 * svd.singular_values.max();
    svd.pseudo_inverse(cut).expect("SVD computed with U and V")
}

/// Singular values, largest first.
pub fn singular_values(a: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = a
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// Product of the first `r` singular values; 0 for rank 0 (nothing can move).
fn product(s: &[f64], r: usize) -> f64 {
    if r == 0 {
        0.0
    } else {
        s.iter().take(r).product()
    }
}

/// The quantities of one configuration that every index shares.
pub struct Model {
    /// Number of links.
    pub n: usize,
    /// The pose.
    pub pose: Pose,
    /// M(q).
    pub m: DMatrix<f64>,
    /// M⁻¹, literally.
    pub m_inv: DMatrix<f64>,
}

impl Model {
    /// Kinematics and the inertia matrix at q (rad).
    pub fn new(robot: &Robot, q: &[f64]) -> Model {
        let pose = Pose::new(robot, q);
        let m = mass_matrix(robot, &pose);
        let m_inv = m.clone().try_inverse().expect("M is positive definite");
        Model {
            n: robot.n(),
            pose,
            m,
            m_inv,
        }
    }

    /// Jⱼ (2×n).
    pub fn jacobian(&self, j: usize) -> DMatrix<f64> {
        self.pose.tip_jacobian(j)
    }

    /// I − (Jₙ M⁻¹)⁺ (Jₙ M⁻¹): the projector onto the torques that leave the hand's acceleration alone.
    pub fn null_projector(&self) -> DMatrix<f64> {
        let a = self.jacobian(self.n) * &self.m_inv;
        DMatrix::identity(self.n, self.n) - pinv(&a) * a
    }

    /// Λⱼ = Jⱼ M⁻¹ [I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹]  (paper Eq. 15).
    pub fn lambda(&self, j: usize) -> DMatrix<f64> {
        self.jacobian(j) * &self.m_inv * self.null_projector()
    }

    /// Λᵏⱼ = Jⱼ [I − Jₙ⁺ Jₙ]: the kinematic reconfiguration matrix (M = I).
    pub fn lambda_kinematic(&self, j: usize) -> DMatrix<f64> {
        let jn = self.jacobian(self.n);
        self.jacobian(j) * (DMatrix::identity(self.n, self.n) - pinv(&jn) * jn)
    }

    /// Whether Jₙ M⁻¹ has lost rank (the stretched arm): the reconfiguration indices are NaN there.
    pub fn hand_singular(&self) -> bool {
        let s = singular_values(&(self.jacobian(self.n) * &self.m_inv));
        s[1] <= HAND_SINGULAR_F64 * s[0]
    }
}

/// Number of singular values a reconfiguration product takes.
fn rank_of(rule: RankRule, s: &[f64], n: usize, j: usize, scale: f64) -> usize {
    match rule {
        RankRule::Generic => generic_rank(n, j),
        RankRule::Numerical { tol } => s.iter().filter(|&&x| x > tol * scale).count(),
    }
}

/// Every index of SPEC §3 at joint angles `q` (rad).
pub fn reference(robot: &Robot, q: &[f64], opts: &IndexOptions) -> Indices {
    let model = Model::new(robot, q);
    let n = model.n;
    let undefined = model.hand_singular();
    let mut drmm = Vec::with_capacity(n - 1);
    let mut rmm = Vec::with_capacity(n - 1);
    let mut drmsi = 0.0;
    for j in 1..n {
        let jac = model.jacobian(j);
        let s = singular_values(&model.lambda(j));
        let r = rank_of(
            opts.rank,
            &s,
            n,
            j,
            singular_values(&(&jac * &model.m_inv))[0],
        );
        let w = product(&s, r);
        drmm.push(if undefined { f64::NAN } else { w });
        let sk = singular_values(&model.lambda_kinematic(j));
        let rk = rank_of(opts.rank, &sk, n, j, singular_values(&jac)[0]);
        rmm.push(if undefined {
            f64::NAN
        } else {
            product(&sk, rk)
        });
        let volume = match r {
            2 => std::f64::consts::PI * opts.scale * opts.scale * s[0] * s[1],
            1 => 2.0 * opts.scale * s[0],
            _ => 0.0,
        };
        drmsi += opts.weight(j) * volume;
    }
    if undefined {
        drmsi = f64::NAN;
    }
    let manip = (1..=n)
        .map(|j| product(&singular_values(&model.jacobian(j)), 2.min(j)))
        .collect();
    let dynmanip = (1..=n)
        .map(|j| {
            product(
                &singular_values(&(model.jacobian(j) * &model.m_inv)),
                2.min(j),
            )
        })
        .collect();
    Indices {
        drmm,
        rmm,
        drmsi,
        manip,
        dynmanip,
    }
}

/// reach_j(u) = √(uᵀ Λⱼ Λⱼᵀ u): the largest reconfiguration acceleration of link j's tip along
/// the unit direction `u` (y, z) from unit null-space torque. The paper's (DRME)z is `reach(…, 2, z)`.
pub fn reach(robot: &Robot, q: &[f64], j: usize, u: Vector2<f64>) -> f64 {
    let model = Model::new(robot, q);
    if model.hand_singular() {
        return f64::NAN;
    }
    let lam = model.lambda(j);
    let u = DVector::from_column_slice(&[u.x, u.y]);
    (lam.transpose() * u).norm()
}

/// An ellipse in the y–z plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipse {
    /// Centre (y, z).
    pub centre: Vector2<f64>,
    /// Semi-axes, largest first.
    pub semi_axes: [f64; 2],
    /// Unit directions of the semi-axes.
    pub axes: [Vector2<f64>; 2],
}

/// The DRME of link j at the state (q, q̇) with commanded hand acceleration `hand_acc`:
/// semi-axes σ₁, σ₂ of Λⱼ along its left singular vectors, centred at the paper's Eq. 13 offset
/// J̇ⱼq̇ + Jⱼ M⁻¹ (Jₙ M⁻¹)⁺ (r̈_nd − J̇ₙ q̇).
pub fn drme(robot: &Robot, q: &[f64], qd: &[f64], hand_acc: Vector2<f64>, j: usize) -> Ellipse {
    let model = Model::new(robot, q);
    let n = model.n;
    let a = model.jacobian(n) * &model.m_inv;
    let rel = hand_acc - model.pose.tip_jdot_qdot(robot, qd, n);
    let shift =
        model.jacobian(j) * &model.m_inv * pinv(&a) * DVector::from_column_slice(&[rel.x, rel.y]);
    let centre = model.pose.tip_jdot_qdot(robot, qd, j) + Vector2::new(shift[0], shift[1]);
    ellipse_of(&model.lambda(j), centre)
}

/// The dynamic manipulability ellipse (DME, paper Eq. 8) of link j at rest, centred at 0:
/// the image of the unit torque ball under Jⱼ M⁻¹.
pub fn dme(robot: &Robot, q: &[f64], j: usize) -> Ellipse {
    let model = Model::new(robot, q);
    ellipse_of(&(model.jacobian(j) * &model.m_inv), Vector2::zeros())
}

/// The image of the unit ball under the 2×n matrix `a`, centred at `centre`.
fn ellipse_of(a: &DMatrix<f64>, centre: Vector2<f64>) -> Ellipse {
    let svd = a.clone().svd(true, false);
    let u = svd.u.expect("asked for U");
    let mut order = [0usize, 1];
    order.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
    Ellipse {
        centre,
        semi_axes: order.map(|i| svd.singular_values[i]),
        axes: order.map(|i| Vector2::new(u[(0, i)], u[(1, i)])),
    }
}

/// The paper's control law (Eq. 10): the torque τ̃ = τ − h − g − Dq̇ that gives the hand
/// acceleration `hand_acc` and passes the null-space torque `l` through the projector.
pub fn null_space_torque(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    hand_acc: Vector2<f64>,
    l: &DVector<f64>,
) -> DVector<f64> {
    let model = Model::new(robot, q);
    let a = model.jacobian(model.n) * &model.m_inv;
    let rel = hand_acc - model.pose.tip_jdot_qdot(robot, qd, model.n);
    pinv(&a) * DVector::from_column_slice(&[rel.x, rel.y]) + model.null_projector() * l
}

/// The unit null-space torque l that pushes link j's tip hardest along `dir`:
/// l = Λⱼᵀ d / ‖Λⱼᵀ d‖ maximises dᵀ Λⱼ l over ‖l‖ ≤ 1 (zero where Λⱼᵀd vanishes).
pub fn hardest_push(robot: &Robot, q: &[f64], j: usize, dir: Vector2<f64>) -> DVector<f64> {
    let model = Model::new(robot, q);
    let g = model.lambda(j).transpose() * DVector::from_column_slice(&[dir.x, dir.y]);
    let norm = g.norm();
    if norm > 0.0 { g / norm } else { g }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::forward_dynamics;
    use crate::dynamics::{coriolis, friction, gravity};
    use crate::testing::{random_config, random_robot};
    use rand::{Rng, SeedableRng};

    #[test]
    fn rank_of_lambda_is_generic_for_every_arm_size() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for n in 2..=8 {
            for _ in 0..4 {
                let robot = random_robot(&mut rng, n);
                let q = random_config(&mut rng, n);
                let model = Model::new(&robot, &q);
                for j in 1..n {
                    let scale =
                        (model.jacobian(j) * &model.m_inv).norm() + model.jacobian(j).norm();
                    for lam in [model.lambda(j), model.lambda_kinematic(j)] {
                        let s = singular_values(&lam);
                        let numerical = s.iter().filter(|&&x| x > 1e-9 * scale).count();
                        assert_eq!(numerical, generic_rank(n, j), "n={n} j={j} {s:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn indices_do_not_depend_on_q1() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(6);
        let opts = IndexOptions {
            scale: 100.0,
            ..Default::default()
        };
        for n in [3, 4, 7] {
            let robot = random_robot(&mut rng, n);
            let mut q = random_config(&mut rng, n);
            let a = reference(&robot, &q, &opts);
            q[0] += 1.234;
            let b = reference(&robot, &q, &opts);
            let close = |x: &[f64], y: &[f64]| {
                x.iter()
                    .zip(y)
                    .all(|(u, v)| (u - v).abs() <= 1e-10 * u.abs().max(1e-12))
            };
            assert!(
                close(&a.drmm, &b.drmm) && close(&a.rmm, &b.rmm),
                "{a:?} {b:?}"
            );
            assert!(close(&a.manip, &b.manip) && close(&a.dynmanip, &b.dynmanip));
            assert!(close(&[a.drmsi], &[b.drmsi]));
            assert!(a.drmm.iter().all(|&x| x > 0.0));
        }
    }

    #[test]
    fn control_law_keeps_the_hand_and_stays_inside_the_drme() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for n in 3..=7 {
            let robot = random_robot(&mut rng, n);
            for _ in 0..5 {
                let q = random_config(&mut rng, n);
                let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                let hand_acc =
                    Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                let mut l = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
                l *= rng.random_range(0.0..1.0) / l.norm();
                let tau_tilde = null_space_torque(&robot, &q, &qd, hand_acc, &l);
                let pose = Pose::new(&robot, &q);
                let tau = &tau_tilde
                    + coriolis(&robot, &pose, &qd)
                    + gravity(&robot, &pose)
                    + friction(&robot, &qd);
                let qdd = forward_dynamics(&robot, &q, &qd, tau.as_slice());
                let acc = |j: usize| {
                    let a = pose.tip_jacobian(j) * &qdd;
                    Vector2::new(a[0], a[1]) + pose.tip_jdot_qdot(&robot, &qd, j)
                };
                assert!((acc(n) - hand_acc).norm() < 1e-9, "{} {}", acc(n), hand_acc);
                for j in 1..n {
                    let e = drme(&robot, &q, &qd, hand_acc, j);
                    let d = acc(j) - e.centre;
                    // Coordinates along the axes, scaled by the semi-axes: inside the unit disc.
                    let r = generic_rank(n, j);
                    let mut inside = 0.0;
                    for k in 0..r {
                        inside += (d.dot(&e.axes[k]) / e.semi_axes[k]).powi(2);
                    }
                    assert!(inside <= 1.0 + 1e-9, "n={n} j={j} {inside}");
                    if r == 1 {
                        // a rank-1 ellipse is a segment: no component across it
                        assert!(d.dot(&e.axes[1]).abs() < 1e-9 * (1.0 + e.semi_axes[0]));
                    }
                }
            }
        }
    }

    #[test]
    fn hardest_push_reaches_the_reach() {
        let robot = Robot::preset("paper").unwrap();
        let q = [-1.0, 2.0, -2.1, 2.2];
        let z = Vector2::new(0.0, 1.0);
        let l = hardest_push(&robot, &q, 2, z);
        let model = Model::new(&robot, &q);
        let along = (model.lambda(2) * &l)[1];
        assert!((along - reach(&robot, &q, 2, z)).abs() < 1e-12);
        assert!((l.norm() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn stretched_arm_is_undefined() {
        let robot = Robot::preset("paper").unwrap();
        let i = reference(&robot, &[0.2, 0.0, 0.0, 0.0], &IndexOptions::default());
        assert!(i.drmm.iter().all(|x| x.is_nan()) && i.drmsi.is_nan());
        assert!(i.manip[0] > 0.0 && i.manip[3].abs() < 1e-12);
    }
}
