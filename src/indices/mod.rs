//! The reference indices, in f64 with nalgebra, written literally from the paper on the one
//! chain model: full matrices, SVD and pseudo-inverse, no closed forms. Everything else is
//! checked against this. [`catalogue`] names the indices and gives each its generic rank.

pub mod catalogue;

pub use catalogue::{IndexOptions, Kind, Quantity, RankRule, Ranks};

use crate::algorithm::{self, Frames};
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Vector2, Vector3};
use std::cell::OnceCell;

/// Relative threshold on σ_r/σ₁ of Jₙ M⁻¹ (r: the task's generic rank) under which the hand
/// counts as singular and the reconfiguration indices as undefined (NaN) in f64.
pub const HAND_SINGULAR_F64: f64 = 64.0 * f64::EPSILON;

/// Every index at one configuration (vectors indexed by link − 1). An index whose generic rank
/// is 0 has no value: NaN here, and no column or map downstream.
#[derive(Debug, Clone, PartialEq)]
pub struct Indices {
    /// DRMM of links 1…n−1 (paper Eq. 23).
    pub drmm: Vec<f64>,
    /// Kinematic reconfiguration manipulability of links 1…n−1.
    pub rmm: Vec<f64>,
    /// Σⱼ aⱼ Vⱼ (paper Eq. 24).
    pub drmsi: f64,
    /// Yoshikawa's manipulability of links 1…n (n: the hand's task).
    pub manip: Vec<f64>,
    /// Yoshikawa's dynamic manipulability of links 1…n (paper Eq. 8).
    pub dynmanip: Vec<f64>,
}

/// The thin SVD of `a` by one-sided Jacobi rotations (Hestenes): the columns of a (or of aᵀ,
/// whichever is taller) are rotated in pairs until every pair is orthogonal to ε; their norms
/// are the singular values, the rotations V. It is accurate to rounding, which nalgebra's
/// `svd` (0.34) is not on the matrices of a pose task: on 3 of the 64 rank samples of
/// `examples/my_arm.urdf`, its factors of Jₙ M⁻¹ (6×7, singular values 2·10³ … 0.2) rebuilt
/// the matrix only to 6·10⁻⁴ of its norm, I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹ gained a second direction of
/// 10⁻², and the sampled generic ranks came out 2 where the null space is a line; scaling
/// the matrix or tightening its threshold moved the failures elsewhere (`tests/spatial.rs`).
/// The singular values are not sorted; `u` and `v_t` are always computed.
fn svd(a: &DMatrix<f64>) -> nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn> {
    let tall = a.nrows() >= a.ncols();
    let mut g = if tall { a.clone() } else { a.transpose() };
    let q = g.ncols();
    let mut v = DMatrix::<f64>::identity(q, q);
    for _sweep in 0..80 {
        let mut rotated = false;
        for i in 0..q {
            for j in i + 1..q {
                let alpha = g.column(i).norm_squared();
                let beta = g.column(j).norm_squared();
                let gamma = g.column(i).dot(&g.column(j));
                if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for m in [&mut g, &mut v] {
                    for r in 0..m.nrows() {
                        let (x, y) = (m[(r, i)], m[(r, j)]);
                        m[(r, i)] = c * x - s * y;
                        m[(r, j)] = s * x + c * y;
                    }
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let sigma = nalgebra::DVector::from_iterator(q, (0..q).map(|k| g.column(k).norm()));
    for k in 0..q {
        if sigma[k] > 0.0 {
            let inv = 1.0 / sigma[k];
            g.column_mut(k).scale_mut(inv);
        }
    }
    let (u, v_t) = if tall {
        (g, v.transpose())
    } else {
        (v, g.transpose())
    };
    nalgebra::SVD {
        u: Some(u),
        v_t: Some(v_t),
        singular_values: sigma,
    }
}

/// The pseudo-inverse by SVD, keeping the `rank` largest singular values (those above 1e−300,
/// so that a zero matrix has a zero pseudo-inverse).
pub fn pinv_of_rank(a: &DMatrix<f64>, rank: usize) -> DMatrix<f64> {
    let svd = svd(a);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
    let (u, v_t) = (svd.u.expect("asked for U"), svd.v_t.expect("asked for V"));
    let mut out = DMatrix::zeros(a.ncols(), a.nrows());
    for &k in order.iter().take(rank) {
        let s = svd.singular_values[k];
        if s > 1e-300 {
            out += v_t.row(k).transpose() * u.column(k).transpose() / s;
        }
    }
    out
}

/// Singular values, largest first.
pub fn singular_values(a: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = svd(a).singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// Product of the first `r` singular values; NaN for rank 0 (there is no such index, and an
/// empty product is never reported as 1).
fn product(s: &[f64], r: usize) -> f64 {
    if r == 0 {
        f64::NAN
    } else {
        s.iter().take(r).product()
    }
}

/// The quantities of one configuration that every index shares: the workspace of the reference.
pub struct Workspace<'a> {
    /// The arm.
    pub model: &'a Model,
    /// The frames at q.
    pub frames: Frames,
    /// M(q).
    pub m: DMatrix<f64>,
    /// M⁻¹, literally.
    pub m_inv: DMatrix<f64>,
    task: DMatrix<f64>,
    /// The task's generic rank: how many singular values its pseudo-inverses keep.
    task_rank: usize,
    /// The two null-space projectors, made on first use and shared by every link.
    null_dynamic: OnceCell<DMatrix<f64>>,
    null_kinematic: OnceCell<DMatrix<f64>>,
}

impl<'a> Workspace<'a> {
    /// Kinematics and the inertia matrix at q (rad or m); an error where M is singular.
    pub fn new(model: &'a Model, q: &[f64]) -> Result<Workspace<'a>> {
        Workspace::with_task_rank(model, q, model.ranks().task)
    }

    /// [`Workspace::new`] with the task's rank given (what the rank rule itself needs, before
    /// the model's ranks exist).
    pub fn with_task_rank(model: &'a Model, q: &[f64], task_rank: usize) -> Result<Workspace<'a>> {
        let frames = Frames::new(model, q);
        let m = algorithm::crba(model, &frames);
        let m_inv = m.clone().cholesky().map(|c| c.inverse()).ok_or_else(|| {
            Error::Model(format!(
                "{}: the inertia matrix is singular at this configuration",
                model.name
            ))
        })?;
        let task = algorithm::task_jacobian(model, &frames);
        Ok(Workspace {
            model,
            frames,
            m,
            m_inv,
            task,
            task_rank,
            null_dynamic: OnceCell::new(),
            null_kinematic: OnceCell::new(),
        })
    }

    /// Jⱼ (3×n): the Jacobian of link j's point; j = n is the hand's position.
    pub fn jacobian(&self, j: usize) -> DMatrix<f64> {
        algorithm::link_jacobian(self.model, &self.frames, j)
    }

    /// Jₙ, the hand's task Jacobian (3 or 6 rows).
    pub fn task(&self) -> &DMatrix<f64> {
        &self.task
    }

    /// (Jₙ M⁻¹)⁺ with the task's generic rank.
    fn dynamic_task_pinv(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let a = &self.task * &self.m_inv;
        let p = pinv_of_rank(&a, self.task_rank);
        (a, p)
    }

    /// I − (Jₙ M⁻¹)⁺ (Jₙ M⁻¹): the projector onto the torques that leave the hand's task
    /// acceleration alone.
    pub fn null_projector(&self) -> &DMatrix<f64> {
        self.null_dynamic.get_or_init(|| {
            let (a, p) = self.dynamic_task_pinv();
            let n = self.model.n();
            DMatrix::identity(n, n) - p * a
        })
    }

    /// Λⱼ = Jⱼ M⁻¹ [I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹]  (paper Eq. 15).
    pub fn lambda(&self, j: usize) -> DMatrix<f64> {
        self.jacobian(j) * &self.m_inv * self.null_projector()
    }

    /// Λᵏⱼ = Jⱼ [I − Jₙ⁺ Jₙ]: the kinematic reconfiguration matrix (M = I).
    pub fn lambda_kinematic(&self, j: usize) -> DMatrix<f64> {
        let projector = self.null_kinematic.get_or_init(|| {
            let n = self.model.n();
            let p = pinv_of_rank(&self.task, self.task_rank);
            DMatrix::identity(n, n) - p * &self.task
        });
        self.jacobian(j) * projector
    }

    /// Whether Jₙ M⁻¹ has lost rank (the stretched arm): the reconfiguration indices are NaN there.
    pub fn hand_singular(&self) -> bool {
        let r = self.task_rank;
        let s = singular_values(&(&self.task * &self.m_inv));
        r == 0 || s.get(r - 1).is_none_or(|&x| x <= HAND_SINGULAR_F64 * s[0])
    }
}

/// Number of singular values a reconfiguration product takes.
fn rank_of(rule: RankRule, generic: usize, s: &[f64], scale: f64) -> usize {
    match rule {
        RankRule::Generic => generic,
        RankRule::Numerical { tol } if generic > 0 => {
            s.iter().filter(|&&x| x > tol * scale).count()
        }
        RankRule::Numerical { .. } => 0,
    }
}

/// Vⱼ of the DRMSI for the r largest singular values `s` of Λⱼ and the scale.
fn volume(s: &[f64], r: usize, scale: f64) -> f64 {
    use std::f64::consts::PI;
    match r {
        3 => 4.0 / 3.0 * PI * scale.powi(3) * s[0] * s[1] * s[2],
        2 => PI * scale * scale * s[0] * s[1],
        1 => 2.0 * scale * s[0],
        _ => 0.0,
    }
}

/// Every index at q (rad or m).
pub fn reference(model: &Model, q: &[f64], opts: &IndexOptions) -> Result<Indices> {
    Ok(Workspace::new(model, q)?.indices(opts))
}

impl Workspace<'_> {
    /// reach_j(u) at this configuration; NaN where the hand is singular or link j has no DRMM.
    pub fn reach(&self, j: usize, u: &Vector3<f64>) -> f64 {
        if self.hand_singular() || !self.model.ranks().has(Kind::Reach, j) {
            return f64::NAN;
        }
        (self.lambda(j).transpose() * DVector::from_column_slice(u.as_slice())).norm()
    }

    /// Every index at this configuration.
    pub fn indices(&self, opts: &IndexOptions) -> Indices {
        indices_of(self, opts)
    }

    /// The value of one quantity at this configuration, from its `indices` (reach along `u`).
    pub fn value(&self, indices: &Indices, qty: Quantity, u: &Vector3<f64>) -> f64 {
        let j = qty.link;
        match qty.kind {
            Kind::Drmm => indices.drmm[j - 1],
            Kind::Rmm => indices.rmm[j - 1],
            Kind::Drmsi => indices.drmsi,
            Kind::Manip => indices.manip[j - 1],
            Kind::Dynmanip => indices.dynmanip[j - 1],
            Kind::Reach => self.reach(j, u),
        }
    }
}

fn indices_of(ws: &Workspace, opts: &IndexOptions) -> Indices {
    let model = ws.model;
    let ranks = model.ranks();
    let n = model.n();
    let undefined = ws.hand_singular();
    let mut drmm = Vec::with_capacity(n - 1);
    let mut rmm = Vec::with_capacity(n - 1);
    let mut drmsi = 0.0;
    for j in 1..n {
        let jac = ws.jacobian(j);
        let s = singular_values(&ws.lambda(j));
        let scale = singular_values(&(&jac * &ws.m_inv))[0];
        let r = rank_of(opts.rank, ranks.drmm[j - 1], &s, scale);
        drmm.push(if undefined || ranks.drmm[j - 1] == 0 {
            f64::NAN
        } else if r == 0 {
            0.0
        } else {
            product(&s, r)
        });
        let sk = singular_values(&ws.lambda_kinematic(j));
        let rk = rank_of(opts.rank, ranks.rmm[j - 1], &sk, singular_values(&jac)[0]);
        rmm.push(if undefined || ranks.rmm[j - 1] == 0 {
            f64::NAN
        } else if rk == 0 {
            0.0
        } else {
            product(&sk, rk)
        });
        drmsi += opts.weight(j) * volume(&s, r, opts.scale);
    }
    if undefined {
        drmsi = f64::NAN;
    }
    let unprojected = |j: usize| {
        if j == n {
            ws.task().clone()
        } else {
            ws.jacobian(j)
        }
    };
    let manip = (1..=n)
        .map(|j| product(&singular_values(&unprojected(j)), ranks.manip[j - 1]))
        .collect();
    let dynmanip = (1..=n)
        .map(|j| {
            product(
                &singular_values(&(unprojected(j) * &ws.m_inv)),
                ranks.dynmanip[j - 1],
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

/// reach_j(u) = √(uᵀ Λⱼ Λⱼᵀ u): the largest reconfiguration acceleration of link j's point along
/// the unit direction `u` (x, y, z) from unit null-space torque. The paper's (DRME)z is
/// `reach(…, 2, z)`.
pub fn reach(model: &Model, q: &[f64], j: usize, u: Vector3<f64>) -> Result<f64> {
    Ok(Workspace::new(model, q)?.reach(j, &u))
}

/// An ellipsoid in space: the image of the unit ball under a 3×n matrix A, moved to `centre`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid {
    /// Centre, m/s² (or m/s).
    pub centre: Vector3<f64>,
    /// Semi-axes, largest first.
    pub semi_axes: [f64; 3],
    /// Unit directions of the semi-axes.
    pub axes: [Vector3<f64>; 3],
    /// A Aᵀ: the shape, whose projections are the ellipse's shadows.
    pub shape: Matrix3<f64>,
}

/// An ellipse in a plane: a drawing of an ellipsoid's shadow.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipse {
    /// Centre, in the plane's two coordinates.
    pub centre: Vector2<f64>,
    /// Semi-axes, largest first.
    pub semi_axes: [f64; 2],
    /// Unit directions of the semi-axes.
    pub axes: [Vector2<f64>; 2],
}

/// A plane of world axes, for projections: its two axes (0 = x, 1 = y, 2 = z).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plane(pub usize, pub usize);

impl Plane {
    /// The y–z plane of planar arms (the side view).
    pub const YZ: Plane = Plane(1, 2);
    /// The x–z plane (the front view).
    pub const XZ: Plane = Plane(0, 2);
    /// The x–y plane (the top view).
    pub const XY: Plane = Plane(0, 1);

    /// The two coordinates of `p` in this plane.
    pub fn of(self, p: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(p[self.0], p[self.1])
    }
}

impl Ellipsoid {
    /// The image of the unit ball under the 3×n matrix `a`, centred at `centre`.
    pub fn of(a: &DMatrix<f64>, centre: Vector3<f64>) -> Ellipsoid {
        let shape: Matrix3<f64> = Matrix3::from_iterator((a * a.transpose()).iter().copied());
        let eig = shape.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&x, &y| eig.eigenvalues[y].total_cmp(&eig.eigenvalues[x]));
        Ellipsoid {
            centre,
            semi_axes: order.map(|i| eig.eigenvalues[i].max(0.0).sqrt()),
            axes: order.map(|i| eig.eigenvectors.column(i).into_owned()),
            shape,
        }
    }

    /// Its shadow on `plane` (the projection of every point of the ellipsoid).
    pub fn project(&self, plane: Plane) -> Ellipse {
        let (a, b) = (plane.0, plane.1);
        let s = Matrix2::new(
            self.shape[(a, a)],
            self.shape[(a, b)],
            self.shape[(b, a)],
            self.shape[(b, b)],
        );
        let eig = s.symmetric_eigen();
        let order = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
            [0, 1]
        } else {
            [1, 0]
        };
        Ellipse {
            centre: plane.of(&self.centre),
            semi_axes: order.map(|i| eig.eigenvalues[i].max(0.0).sqrt()),
            axes: order.map(|i| eig.eigenvectors.column(i).into_owned()),
        }
    }
}

/// The task acceleration `hand_acc` relative to the velocity-product term: r̈_nd − J̇ₙq̇.
fn relative_task_acc(ws: &Workspace, qd: &[f64], hand_acc: &DVector<f64>) -> DVector<f64> {
    hand_acc - algorithm::task_bias(ws.model, &ws.frames, qd)
}

/// Checks that a commanded task acceleration has the task's rows.
fn check_task_acc(model: &Model, hand_acc: &DVector<f64>) -> Result<()> {
    if hand_acc.len() != model.task.rows() {
        return Err(Error::Argument(format!(
            "the hand acceleration has {} values; the {:?} task has {}",
            hand_acc.len(),
            model.task,
            model.task.rows()
        )));
    }
    Ok(())
}

/// The DRME of link j at the state (q, q̇) with commanded task acceleration `hand_acc` (3 or 6
/// values): semi-axes σᵢ of Λⱼ along its left singular vectors, centred at the paper's Eq. 13
/// offset J̇ⱼq̇ + Jⱼ M⁻¹ (Jₙ M⁻¹)⁺ (r̈_nd − J̇ₙ q̇).
pub fn drme(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    hand_acc: &DVector<f64>,
    j: usize,
) -> Result<Ellipsoid> {
    check_task_acc(model, hand_acc)?;
    let ws = Workspace::new(model, q)?;
    let (_, p) = ws.dynamic_task_pinv();
    let shift = ws.jacobian(j) * &ws.m_inv * p * relative_task_acc(&ws, qd, hand_acc);
    let point = ws.frames.point(model, j);
    let centre = algorithm::point_bias(model, &ws.frames, qd, j - 1, &point)
        + Vector3::from_column_slice(shift.as_slice());
    Ok(Ellipsoid::of(&ws.lambda(j), centre))
}

/// The dynamic manipulability ellipsoid (DME, paper Eq. 8) of link j at rest, centred at 0:
/// the image of the unit torque ball under Jⱼ M⁻¹.
pub fn dme(model: &Model, q: &[f64], j: usize) -> Result<Ellipsoid> {
    let ws = Workspace::new(model, q)?;
    Ok(Ellipsoid::of(
        &(ws.jacobian(j) * &ws.m_inv),
        Vector3::zeros(),
    ))
}

/// The paper's control law (Eq. 10): the torque τ̃ = τ − h − g − Dq̇ that gives the hand's task
/// the acceleration `hand_acc` and passes the null-space torque `l` through the projector.
pub fn null_space_torque(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    hand_acc: &DVector<f64>,
    l: &DVector<f64>,
) -> Result<DVector<f64>> {
    check_task_acc(model, hand_acc)?;
    let ws = Workspace::new(model, q)?;
    let (_, p) = ws.dynamic_task_pinv();
    Ok(p * relative_task_acc(&ws, qd, hand_acc) + ws.null_projector() * l)
}

/// The unit null-space torque l that pushes link j's point hardest along `dir`:
/// l = Λⱼᵀ d / ‖Λⱼᵀ d‖ maximises dᵀ Λⱼ l over ‖l‖ ≤ 1 (zero where Λⱼᵀd vanishes).
pub fn hardest_push(model: &Model, q: &[f64], j: usize, dir: Vector3<f64>) -> Result<DVector<f64>> {
    let ws = Workspace::new(model, q)?;
    let g = ws.lambda(j).transpose() * DVector::from_column_slice(dir.as_slice());
    let norm = g.norm();
    Ok(if norm > 0.0 { g / norm } else { g })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::{coriolis, damping, forward_dynamics, gravity};
    use crate::testing::{random_config, random_robot};
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_jacobi_svd_rebuilds_every_shape_to_rounding() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        for (rows, cols) in [(3, 7), (6, 7), (7, 6), (2, 4), (3, 3), (1, 5), (6, 12)] {
            for _ in 0..20 {
                // rows of very different scales, like a pose task's linear and angular rows
                // through M⁻¹, and a rank-deficient row now and then
                let mut a = DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0));
                for r in 0..rows {
                    let scale = 10f64.powf(rng.random_range(-4.0..4.0));
                    a.row_mut(r).scale_mut(scale);
                }
                if rows > 1 && rng.random_bool(0.3) {
                    let first = a.row(0).into_owned();
                    a.set_row(rows - 1, &(first * 0.5));
                }
                let d = svd(&a);
                let (u, v_t) = (d.u.clone().unwrap(), d.v_t.clone().unwrap());
                let k = rows.min(cols);
                assert_eq!((u.shape(), v_t.shape()), ((rows, k), (k, cols)));
                let rebuilt = &u * DMatrix::from_diagonal(&d.singular_values) * &v_t;
                assert!((&rebuilt - &a).norm() <= 1e-14 * a.norm(), "{rows}x{cols}");
                // the singular vectors of the non-zero singular values are orthonormal (those of
                // a zero one, rank deficiency's rounding, are whatever direction it left)
                let top = d.singular_values.max();
                let kept: Vec<usize> = (0..k)
                    .filter(|&c| d.singular_values[c] > 1e-10 * top)
                    .collect();
                assert!(kept.len() + 1 >= k, "{rows}x{cols}: {}", d.singular_values);
                for &x in &kept {
                    for &y in &kept {
                        let want = if x == y { 1.0 } else { 0.0 };
                        assert!((u.column(x).dot(&u.column(y)) - want).abs() < 1e-12);
                        assert!((v_t.row(x).dot(&v_t.row(y)) - want).abs() < 1e-12);
                    }
                }
                assert!(d.singular_values.iter().all(|&x| x >= 0.0));
            }
        }
    }

    #[test]
    fn sampled_ranks_reproduce_the_planar_rule() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for n in 2..=8 {
            for _ in 0..3 {
                let model = Model::planar(&random_robot(&mut rng, n)).unwrap();
                assert_eq!(Ranks::sample(&model), Ranks::planar(n), "n = {n}");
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
            let model = Model::planar(&random_robot(&mut rng, n)).unwrap();
            let mut q = random_config(&mut rng, n);
            let a = reference(&model, &q, &opts).unwrap();
            q[0] += 1.234;
            let b = reference(&model, &q, &opts).unwrap();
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
            let model = Model::planar(&random_robot(&mut rng, n)).unwrap();
            for _ in 0..5 {
                let q = random_config(&mut rng, n);
                let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                let hand_acc = DVector::from_vec(vec![
                    0.0,
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ]);
                check_push_and_drme(&model, &q, &qd, &hand_acc, &mut rng);
            }
        }
    }

    #[test]
    fn control_law_keeps_the_task_and_stays_inside_the_drme_in_3d() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(8);
        let mut models = vec![];
        for task in [crate::model::Task::Position, crate::model::Task::Pose] {
            let opts = crate::model::urdf::ChainOptions {
                task,
                ..Default::default()
            };
            models.push(Model::preset("panda", &opts).unwrap());
            models.push(Model::preset("pa10", &opts).unwrap());
            // (a commanded pose acceleration is reachable only with more than 6 joints)
            for n in [4, 7, 9].into_iter().filter(|&n| n > task.rows()) {
                models.push(crate::testing::random_chain(&mut rng, n, task));
            }
        }
        for model in &models {
            let n = model.n();
            for _ in 0..3 {
                let q = crate::testing::random_q(&mut rng, model);
                let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                let hand_acc =
                    DVector::from_fn(model.task.rows(), |_, _| rng.random_range(-1.0..1.0));
                check_push_and_drme(model, &q, &qd, &hand_acc, &mut rng);
            }
        }
    }

    /// The law of Eq. 10 gives the task its acceleration, and every link's point accelerates
    /// inside its DRME (the ellipsoid's coordinates scaled by its semi-axes lie in the unit
    /// ball, and nothing leaves the span of its rank).
    pub(crate) fn check_push_and_drme(
        model: &Model,
        q: &[f64],
        qd: &[f64],
        hand_acc: &DVector<f64>,
        rng: &mut impl Rng,
    ) {
        let n = model.n();
        let mut l = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        l *= rng.random_range(0.0..1.0) / l.norm();
        let tau_tilde = null_space_torque(model, q, qd, hand_acc, &l).unwrap();
        let frames = Frames::new(model, q);
        let tau = &tau_tilde
            + coriolis(model, &frames, qd)
            + gravity(model, &frames)
            + damping(model, qd);
        let qdd = forward_dynamics(model, q, qd, tau.as_slice()).unwrap();
        let task = algorithm::task_jacobian(model, &frames) * &qdd
            + algorithm::task_bias(model, &frames, qd);
        assert!(
            (&task - hand_acc).norm() < 1e-9 * (1.0 + hand_acc.norm()),
            "{task} {hand_acc}"
        );
        let ranks = model.ranks();
        for j in 1..n {
            let p = frames.point(model, j);
            let acc = algorithm::link_jacobian(model, &frames, j) * &qdd;
            let acc = Vector3::from_column_slice(acc.as_slice())
                + algorithm::point_bias(model, &frames, qd, j - 1, &p);
            let e = drme(model, q, qd, hand_acc, j).unwrap();
            let d = acc - e.centre;
            let r = ranks.drmm[j - 1];
            let mut inside = 0.0;
            for k in 0..r {
                inside += (d.dot(&e.axes[k]) / e.semi_axes[k]).powi(2);
            }
            assert!(inside <= 1.0 + 1e-9, "n={n} j={j} {inside}");
            for k in r..3 {
                assert!(
                    d.dot(&e.axes[k]).abs() < 1e-9 * (1.0 + e.semi_axes[0]),
                    "j={j}: {} across a rank-{r} DRME",
                    d.dot(&e.axes[k])
                );
            }
        }
    }

    #[test]
    fn hardest_push_reaches_the_reach() {
        let model = Model::planar(&crate::robot::Robot::preset("paper").unwrap()).unwrap();
        let q = [-1.0, 2.0, -2.1, 2.2];
        let z = Vector3::z();
        let l = hardest_push(&model, &q, 2, z).unwrap();
        let ws = Workspace::new(&model, &q).unwrap();
        let along = (ws.lambda(2) * &l)[2];
        assert!((along - reach(&model, &q, 2, z).unwrap()).abs() < 1e-12);
        assert!((l.norm() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn stretched_arm_is_undefined() {
        let model = Model::planar(&crate::robot::Robot::preset("paper").unwrap()).unwrap();
        let i = reference(&model, &[0.2, 0.0, 0.0, 0.0], &IndexOptions::default()).unwrap();
        assert!(i.drmm.iter().all(|x| x.is_nan()) && i.drmsi.is_nan());
        assert!(i.manip[0] > 0.0 && i.manip[3].abs() < 1e-12);
    }

    #[test]
    fn a_shadow_is_the_projection_of_the_ellipsoid() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let a = DMatrix::from_fn(3, 5, |_, _| rng.random_range(-1.0..1.0));
        let e = Ellipsoid::of(&a, Vector3::new(0.1, 0.2, 0.3));
        for plane in [Plane::YZ, Plane::XZ, Plane::XY] {
            let s = e.project(plane);
            // The support function of the shadow along u equals the ellipsoid's along (u, 0).
            for _ in 0..10 {
                let t: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let u2 = Vector2::new(t.cos(), t.sin());
                let mut u3 = Vector3::zeros();
                u3[plane.0] = u2.x;
                u3[plane.1] = u2.y;
                let support3 = (a.transpose() * DVector::from_column_slice(u3.as_slice())).norm();
                let support2 = ((s.semi_axes[0] * u2.dot(&s.axes[0])).powi(2)
                    + (s.semi_axes[1] * u2.dot(&s.axes[1])).powi(2))
                .sqrt();
                assert!((support3 - support2).abs() < 1e-12, "{support3} {support2}");
            }
        }
    }
}
