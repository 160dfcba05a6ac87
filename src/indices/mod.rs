//! The reference indices, in f64 with nalgebra, written literally from the paper on the one
//! chain model: full matrices, SVD and pseudo-inverse, no closed forms. Everything else is
//! checked against this. [`catalogue`] names the indices and gives each its generic rank.

pub mod catalogue;

pub use crate::algorithm::svd::{pinv_of_rank, singular_values};
pub use crate::algorithm::workspace::{HAND_SINGULAR_F64, Workspace};
pub use crate::geometry::{Ellipse, Ellipsoid, Plane};
pub use crate::ranks::Ranks;
pub use catalogue::{IndexOptions, Kind, Measure, Quantity, RankRule};

use crate::algorithm;
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{DVector, Vector3};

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
    /// The smallest of each product's singular values (`drmm_minsv_j`, …).
    pub minsv: Spread,
    /// The smallest over the largest (`drmm_invcond_j`, …).
    pub invcond: Spread,
}

/// One number per link for each product's singular values (by link − 1, like the products).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Spread {
    /// Of Λⱼ, links 1…n−1.
    pub drmm: Vec<f64>,
    /// Of Λᵏⱼ, links 1…n−1.
    pub rmm: Vec<f64>,
    /// Of Jⱼ, links 1…n.
    pub manip: Vec<f64>,
    /// Of Jⱼ M⁻¹, links 1…n.
    pub dynmanip: Vec<f64>,
}

impl Spread {
    /// The values of `family` (a product kind).
    fn of(&self, family: Kind) -> &[f64] {
        match family {
            Kind::Drmm => &self.drmm,
            Kind::Rmm => &self.rmm,
            Kind::Manip => &self.manip,
            _ => &self.dynmanip,
        }
    }

    /// The values of `family`, to fill.
    fn of_mut(&mut self, family: Kind) -> &mut Vec<f64> {
        match family {
            Kind::Drmm => &mut self.drmm,
            Kind::Rmm => &mut self.rmm,
            Kind::Manip => &mut self.manip,
            _ => &mut self.dynmanip,
        }
    }
}

/// Under this share of the unprojected matrix's Frobenius norm (‖JⱼM⁻¹‖_F for Λⱼ, ‖Jⱼ‖_F for
/// Λᵏⱼ), the projected matrix's largest singular value makes its `invcond` NaN, in every engine
/// alike: where Λⱼ vanishes (link j's motion is the hand's), σ_r / σ₁ is rounding over rounding
/// (docs/indices.md#minsv-and-invcond). `minsv` keeps its value there, as the product does.
/// 10⁻² rather than less: below it an f32 engine's ratio carries the projection's rounding
/// divided by σ₁, more than the accuracy contract's 10⁻³ near a nearly singular hand.
pub const INVCOND_FLOOR: f64 = 1e-2;

/// σ_r and σ_r / σ₁ of the singular values `s` (largest first) for r of them: NaN for r = 0
/// under the generic rule (no such index), 0 and 0 where the numerical rule counts none; the
/// ratio NaN where σ₁ ≤ [`INVCOND_FLOOR`] · `frobenius` (0 for the unprojected matrices).
fn spread(s: &[f64], r: usize, defined: bool, frobenius: f64) -> (f64, f64) {
    if !defined {
        (f64::NAN, f64::NAN)
    } else if r == 0 {
        (0.0, 0.0)
    } else if s[0] * s[0] <= INVCOND_FLOOR * INVCOND_FLOOR * frobenius * frobenius {
        (s[r - 1], f64::NAN)
    } else {
        (s[r - 1], s[r - 1] / s[0])
    }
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
            k => match k.measure() {
                Measure::Minsv => indices.minsv.of(k.family())[j - 1],
                _ => indices.invcond.of(k.family())[j - 1],
            },
        }
    }
}

/// A reconfiguration product of the r largest of `s`: NaN where it is not `defined` (the hand
/// is singular, or the link has no such index), 0 where the numerical rule counts none.
fn reconfiguration(s: &[f64], r: usize, defined: bool) -> f64 {
    if !defined {
        f64::NAN
    } else if r == 0 {
        0.0
    } else {
        product(s, r)
    }
}

fn indices_of(ws: &Workspace, opts: &IndexOptions) -> Indices {
    let model = ws.model;
    let ranks = model.ranks();
    let n = model.n();
    let undefined = ws.hand_singular();
    let mut drmm = Vec::with_capacity(n - 1);
    let mut rmm = Vec::with_capacity(n - 1);
    let (mut minsv, mut invcond) = (Spread::default(), Spread::default());
    let mut spreads = |family: Kind, s: &[f64], r: usize, defined: bool, frobenius: f64| {
        let (low, ratio) = spread(s, r, defined, frobenius);
        minsv.of_mut(family).push(low);
        invcond.of_mut(family).push(ratio);
    };
    let mut drmsi = 0.0;
    for j in 1..n {
        let jac = ws.jacobian(j);
        let s = singular_values(&ws.lambda(j));
        let dynamic = &jac * &ws.m_inv;
        let scale = singular_values(&dynamic)[0];
        let r = rank_of(opts.rank, ranks.drmm[j - 1], &s, scale);
        let defined = !undefined && ranks.drmm[j - 1] > 0;
        drmm.push(reconfiguration(&s, r, defined));
        spreads(Kind::Drmm, &s, r, defined, dynamic.norm());
        let sk = singular_values(&ws.lambda_kinematic(j));
        let rk = rank_of(opts.rank, ranks.rmm[j - 1], &sk, singular_values(&jac)[0]);
        let defined = !undefined && ranks.rmm[j - 1] > 0;
        rmm.push(reconfiguration(&sk, rk, defined));
        spreads(Kind::Rmm, &sk, rk, defined, jac.norm());
        drmsi += opts.weight(j) * volume(&s, r, opts.scale);
    }
    if undefined {
        drmsi = f64::NAN;
    }
    // The hand's own indices take the rows `--axes` names, with their generic rank.
    let ranks = ranks.for_axes(opts.hand_axes);
    let unprojected = |j: usize| match (j == n, opts.hand_axes.first_row()) {
        (true, None) => ws.task().clone(),
        (true, Some(first)) => ws.task().rows(first, 3).into_owned(),
        (false, _) => ws.jacobian(j),
    };
    let mut manip = Vec::with_capacity(n);
    let mut dynmanip = Vec::with_capacity(n);
    for j in 1..=n {
        let jac = unprojected(j);
        let s = singular_values(&jac);
        let r = ranks.manip[j - 1];
        manip.push(product(&s, r));
        spreads(Kind::Manip, &s, r, r > 0, 0.0);
        let s = singular_values(&(jac * &ws.m_inv));
        let r = ranks.dynmanip[j - 1];
        dynmanip.push(product(&s, r));
        spreads(Kind::Dynmanip, &s, r, r > 0, 0.0);
    }
    Indices {
        drmm,
        rmm,
        drmsi,
        manip,
        dynmanip,
        minsv,
        invcond,
    }
}

/// reach_j(u) = √(uᵀ Λⱼ Λⱼᵀ u): the largest reconfiguration acceleration of link j's point along
/// the unit direction `u` (x, y, z) from unit null-space torque. The paper's (DRME)z is
/// `reach(…, 2, z)`.
pub fn reach(model: &Model, q: &[f64], j: usize, u: Vector3<f64>) -> Result<f64> {
    Ok(Workspace::new(model, q)?.reach(j, &u))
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
    use nalgebra::{DMatrix, Vector2};
    use rand::{Rng, SeedableRng};

    #[test]
    fn sampled_ranks_reproduce_the_planar_rule() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for n in 2..=8 {
            for _ in 0..3 {
                let model = random_robot(&mut rng, n).model().unwrap();
                assert_eq!(
                    crate::algorithm::generic_ranks(&model),
                    Ranks::planar(n),
                    "n = {n}"
                );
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
            let model = random_robot(&mut rng, n).model().unwrap();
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
            let model = random_robot(&mut rng, n).model().unwrap();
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
            let opts = crate::load::urdf::ChainOptions {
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
        let frames = crate::algorithm::Frames::new(model, q);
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
        let model = Model::planar(&crate::model::planar::Robot::preset("paper").unwrap()).unwrap();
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
        let model = Model::planar(&crate::model::planar::Robot::preset("paper").unwrap()).unwrap();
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
