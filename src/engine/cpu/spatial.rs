//! The spatial fast path: the closed form of docs/closed-form.md#spatial-arms for any serial chain
//! of revolute and prismatic joints, the CPU twin of `shaders/spatial.wgsl`.
//!
//! [`evaluate_n`] is one pass per configuration, in the steps and with the names the shader
//! uses: `frames` (forward kinematics in aligned joint frames), `crba` (the composite-rigid-body
//! M), `cholesky`, `hand` (the orthonormal basis of span(Jₙᵀ), and the null space Z of Jₙ with
//! the R of M Z = Q R), then `link_step` once per link. It is generic over [`Real`]: a
//! [`super::lanes::Pack`] of f32 or f64 lanes on the map engine, or a dual number, which
//! carries exact derivatives through the same code.
//!
//! Joint frames are *aligned*: each joint's frame is turned so that its axis is +z
//! ([`ChainParams::new`] folds the turn into the constant placements), so that a revolute
//! joint's motion is a rotation about z (two columns mixed by cos and sin) and a prismatic
//! joint's a shift along z.
#![allow(clippy::needless_range_loop)] // index loops keep the code comparable to the shader

use super::CHUNK;
use super::lanes::{Lanes, Real, Scalar, Wide};
use super::subnormal::FlushSubnormals;
use crate::engine::{GridIndex, Job};
use crate::error::{Error, Result};
use crate::indices::{IndexOptions, Kind, Quantity, RankRule};
use crate::model::{JointKind, MAX_JOINTS, Model, Task};
use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// Rows of the largest task Jacobian (`pose`).
pub const MAX_ROWS: usize = 6;

/// Relative threshold: a column of Jₙᵀ that keeps no more than this share of the
/// largest column's norm after Gram–Schmidt adds no direction to the basis, and where fewer
/// directions than the task's generic rank remain, the hand is singular: 64 ε of the precision.
pub fn singular_tol<S: Scalar>() -> S {
    S::of(64.0) * S::EPSILON
}

/// Which links need which intermediate results, as bits j − 1 for link j (bit n − 1: the hand).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ChainNeeds {
    /// Yⱼ of the dynamic problem (drmm, drmsi, reach).
    pub y_dyn: u32,
    /// Yⱼ of the kinematic problem (rmm).
    pub y_kin: u32,
    /// manip_j.
    pub manip: u32,
    /// dynmanip_j.
    pub dynmanip: u32,
    /// reach_j.
    pub reach: u32,
    /// drmsi.
    pub drmsi: bool,
}

impl ChainNeeds {
    /// The needs of a list of quantities on an arm of n joints.
    pub fn of(n: usize, quantities: &[Quantity]) -> ChainNeeds {
        let mut needs = ChainNeeds::default();
        for q in quantities {
            let bit = 1u32 << q.link.saturating_sub(1);
            match q.kind {
                Kind::Drmm => needs.y_dyn |= bit,
                Kind::Reach => {
                    needs.y_dyn |= bit;
                    needs.reach |= bit;
                }
                Kind::Drmsi => {
                    needs.y_dyn |= (1 << (n - 1)) - 1;
                    needs.drmsi = true;
                }
                Kind::Rmm => needs.y_kin |= bit,
                Kind::Manip => needs.manip |= bit,
                Kind::Dynmanip => needs.dynmanip |= bit,
            }
        }
        needs
    }
}

/// The constants of an arm and a job in the kernel's precision: the twin of the shader's
/// `Chain` buffer. Index i is joint i (0-based), which moves body i; link j (1-based) is body
/// j − 1, whose point is joint j + 1's origin (the hand for j = n).
#[derive(Debug, Clone)]
pub struct ChainParams<S> {
    /// Number of joints.
    pub n: usize,
    /// Rows of the hand's task Jacobian: 3 (`position`) or 6 (`pose`).
    pub rows: usize,
    /// The task's generic rank.
    pub task_rank: usize,
    /// Bit i: joint i is prismatic.
    pub prismatic: u32,
    /// Joint i's frame at qᵢ = 0 in joint i − 1's aligned frame (the world for i = 0): rotation,
    /// row-major.
    pub rot: [[S; 9]; MAX_JOINTS],
    /// The same placement's translation.
    pub shift: [[S; 3]; MAX_JOINTS],
    /// The hand in the last joint's aligned frame.
    pub tip: [S; 3],
    /// Body i's centre of mass in joint i's aligned frame.
    pub com: [[S; 3]; MAX_JOINTS],
    /// Body i's inertia about its centre of mass in joint i's aligned frame: xx, yy, zz, xy, xz, yz.
    pub inertia: [[S; 6]; MAX_JOINTS],
    /// W_l: the mass of bodies l…n−1.
    pub total: [S; MAX_JOINTS],
    /// m_l / W_l (0 where W_l = 0): how far body l pulls the composite's centre of mass.
    pub share: [S; MAX_JOINTS],
    /// W_{l+1} m_l / W_l: the reduced mass of the parallel-axis term when body l joins.
    pub reduced: [S; MAX_JOINTS],
    /// Generic rank of Λⱼ, by link − 1.
    pub rank_drmm: [u32; MAX_JOINTS],
    /// Generic rank of Λᵏⱼ.
    pub rank_rmm: [u32; MAX_JOINTS],
    /// Generic rank of Jⱼ (n − 1: the task Jacobian).
    pub rank_manip: [u32; MAX_JOINTS],
    /// Generic rank of Jⱼ M⁻¹.
    pub rank_dynmanip: [u32; MAX_JOINTS],
    /// What each link needs.
    pub needs: ChainNeeds,
    /// aⱼ times the DRMSI volume's constant for link j's rank (4/3 π s³, π s² or 2 s).
    pub drmsi_coef: [S; MAX_JOINTS],
    /// Joint i's armature, added to Mᵢᵢ.
    pub armature: [S; MAX_JOINTS],
    /// Unit direction u of `reach_j(u)`.
    pub reach_dir: [S; 3],
    /// Whether joint i is within its limits is tested on its position in model units here
    /// (lower, upper; ±∞ for none).
    pub limits: [[f64; 2]; MAX_JOINTS],
}

/// A rotation taking +z to the unit vector `axis`.
fn aligning(axis: &Vector3<f64>) -> Rotation3<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), axis)
        .map(|q| q.to_rotation_matrix())
        // Only −z has no shortest rotation: half a turn about x.
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

impl<S: Scalar> ChainParams<S> {
    /// The constants of a job.
    pub fn new(job: &Job) -> Result<ChainParams<S>> {
        let params = ChainParams::for_model(&job.model, &job.quantities, &job.opts, job.reach_dir)?;
        check(job)?;
        Ok(params)
    }

    /// The constants of `quantities` on `model` (what a single evaluation needs; no slice).
    pub fn for_model(
        model: &Model,
        quantities: &[Quantity],
        opts: &IndexOptions,
        reach_dir: [f64; 3],
    ) -> Result<ChainParams<S>> {
        supported(model, quantities, opts)?;
        let n = model.n();
        let zero = S::default();
        let mut p = ChainParams {
            n,
            rows: model.task.rows(),
            task_rank: model.ranks().task,
            prismatic: 0,
            rot: [[zero; 9]; MAX_JOINTS],
            shift: [[zero; 3]; MAX_JOINTS],
            tip: [zero; 3],
            com: [[zero; 3]; MAX_JOINTS],
            inertia: [[zero; 6]; MAX_JOINTS],
            total: [zero; MAX_JOINTS],
            share: [zero; MAX_JOINTS],
            reduced: [zero; MAX_JOINTS],
            rank_drmm: [0; MAX_JOINTS],
            rank_rmm: [0; MAX_JOINTS],
            rank_manip: [0; MAX_JOINTS],
            rank_dynmanip: [0; MAX_JOINTS],
            needs: ChainNeeds::of(n, quantities),
            drmsi_coef: [zero; MAX_JOINTS],
            armature: [zero; MAX_JOINTS],
            reach_dir: reach_dir.map(S::of),
            limits: [[f64::NEG_INFINITY, f64::INFINITY]; MAX_JOINTS],
        };
        // In f64 once per job: the placements between aligned frames, the bodies in them.
        let mut previous = Rotation3::identity();
        for (i, joint) in model.joints.iter().enumerate() {
            let align = aligning(&joint.axis.into_inner());
            let placement: Isometry3<f64> = joint.placement;
            let rot = previous.inverse() * placement.rotation.to_rotation_matrix() * align;
            let shift = previous.inverse() * placement.translation.vector;
            for r in 0..3 {
                for c in 0..3 {
                    p.rot[i][3 * r + c] = S::of(rot[(r, c)]);
                }
                p.shift[i][r] = S::of(shift[r]);
            }
            if joint.kind == JointKind::Prismatic {
                p.prismatic |= 1 << i;
            }
            let body = model.bodies[i];
            let com = align.inverse() * body.com;
            let inertia = align.matrix().transpose() * body.rot * align.matrix();
            p.com[i] = [com.x, com.y, com.z].map(S::of);
            p.inertia[i] = [
                inertia[(0, 0)],
                inertia[(1, 1)],
                inertia[(2, 2)],
                inertia[(0, 1)],
                inertia[(0, 2)],
                inertia[(1, 2)],
            ]
            .map(S::of);
            if let Some(l) = joint.limits {
                p.limits[i] = l;
            }
            p.armature[i] = S::of(joint.armature);
            previous = align;
        }
        let tip = previous.inverse() * model.tip.translation.vector;
        p.tip = [tip.x, tip.y, tip.z].map(S::of);
        let mut outer = 0.0;
        for l in (0..n).rev() {
            let m = model.bodies[l].mass;
            let total = outer + m;
            p.total[l] = S::of(total);
            if total > 0.0 {
                p.share[l] = S::of(m / total);
                p.reduced[l] = S::of(outer * m / total);
            }
            outer = total;
        }
        let ranks = model.ranks();
        let to_u32 = |v: &[usize], out: &mut [u32; MAX_JOINTS]| {
            for (o, &r) in out.iter_mut().zip(v) {
                *o = r as u32;
            }
        };
        to_u32(&ranks.drmm, &mut p.rank_drmm);
        to_u32(&ranks.rmm, &mut p.rank_rmm);
        to_u32(&ranks.manip, &mut p.rank_manip);
        to_u32(&ranks.dynmanip, &mut p.rank_dynmanip);
        use std::f64::consts::PI;
        let s = opts.scale;
        for j in 1..n {
            let coef = match ranks.drmm[j - 1] {
                3 => 4.0 / 3.0 * PI * s * s * s,
                2 => PI * s * s,
                1 => 2.0 * s,
                _ => 0.0,
            };
            p.drmsi_coef[j - 1] = S::of(opts.weight(j) * coef);
        }
        Ok(p)
    }

    /// Whether joint i is prismatic.
    #[inline(always)]
    fn is_prismatic(&self, i: usize) -> bool {
        self.prismatic >> i & 1 == 1
    }
}

/// Refuses what the spatial closed form does not compute: the numerical rank rule, and the
/// manipulability of a 6-row task whose generic rank is below 6 (its product of singular values
/// would need every subset of the task's rows).
fn supported(model: &Model, quantities: &[Quantity], opts: &IndexOptions) -> Result<()> {
    if let RankRule::Numerical { .. } = opts.rank {
        return Err(Error::Argument(
            "the numerical rank rule is computed by the reference backend only (--backend reference)"
                .into(),
        ));
    }
    let n = model.n();
    let ranks = model.ranks();
    if model.task == Task::Pose
        && ranks.task < MAX_ROWS
        && let Some(q) = quantities
            .iter()
            .find(|q| matches!(q.kind, Kind::Manip | Kind::Dynmanip) && q.link == n)
    {
        return Err(Error::Argument(format!(
            "{}: the pose task of '{}' has generic rank {} < 6, whose product of singular values \
             the closed form does not compute (use --backend reference)",
            q.name(),
            model.name,
            ranks.task
        )));
    }
    Ok(())
}

/// Checks that the spatial fast path can compute this job.
pub fn check(job: &Job) -> Result<()> {
    supported(&job.model, &job.quantities, &job.opts)
}

/// The joints' positions at one pack of configurations: cos and sin of a revolute joint's
/// angle, the displacement (m) of a prismatic one (the other entries are not read).
#[derive(Debug, Clone, Copy)]
pub struct JointValues<L> {
    /// cos qᵢ.
    pub cos: [L; MAX_JOINTS],
    /// sin qᵢ.
    pub sin: [L; MAX_JOINTS],
    /// qᵢ of a prismatic joint, m.
    pub disp: [L; MAX_JOINTS],
}

/// Every index at one pack of configurations (unrequested entries stay 0), by link − 1.
#[derive(Debug, Clone, Copy)]
pub struct ChainResults<L> {
    /// `drmm_j`.
    pub drmm: [L; MAX_JOINTS],
    /// `rmm_j`.
    pub rmm: [L; MAX_JOINTS],
    /// `reach_j(u)`.
    pub reach: [L; MAX_JOINTS],
    /// `manip_j` (n: the task).
    pub manip: [L; MAX_JOINTS],
    /// `dynmanip_j`.
    pub dynmanip: [L; MAX_JOINTS],
    /// `drmsi`.
    pub drmsi: L,
}

impl<L: Copy> ChainResults<L> {
    /// The value of one quantity.
    pub fn get(&self, q: Quantity) -> L {
        let j = q.link.saturating_sub(1);
        match q.kind {
            Kind::Drmm => self.drmm[j],
            Kind::Rmm => self.rmm[j],
            Kind::Reach => self.reach[j],
            Kind::Manip => self.manip[j],
            Kind::Dynmanip => self.dynmanip[j],
            Kind::Drmsi => self.drmsi,
        }
    }
}

type V3<L> = [L; 3];

#[inline(always)]
fn c<L: Real>(x: L::Scalar) -> L {
    L::splat(x)
}

#[inline(always)]
fn zero<L: Real>() -> L {
    L::splat(L::Scalar::default())
}

#[inline(always)]
fn cross<L: Real>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn dot3<L: Real>(a: &V3<L>, b: &V3<L>) -> L {
    a[2].mul_add(b[2], a[1].mul_add(b[1], a[0] * b[0]))
}

#[inline(always)]
fn sub3<L: Real>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a + R x for a row-major R of constants.
#[inline(always)]
fn affine<L: Real>(a: &V3<L>, r: &[[L; 3]; 3], x: &[L::Scalar; 3]) -> V3<L> {
    let mut out = *a;
    for row in 0..3 {
        for k in 0..3 {
            out[row] = r[row][k].mul_add(c(x[k]), out[row]);
        }
    }
    out
}

/// a · b over N entries.
#[inline(always)]
fn dot<L: Real, const N: usize>(a: &[L; N], b: &[L; N]) -> L {
    dot_to(a, b, N)
}

/// a · b over the first `len` ≥ 1 entries (vectors that are zero past them: Ỹⱼ's columns).
#[inline(always)]
fn dot_to<L: Real, const N: usize>(a: &[L; N], b: &[L; N], len: usize) -> L {
    let mut s = a[0] * b[0];
    for i in 1..N {
        if i < len {
            s = a[i].mul_add(b[i], s);
        }
    }
    s
}

/// y − α x.
#[inline(always)]
fn axpy<L: Real, const N: usize>(y: &[L; N], alpha: L, x: &[L; N]) -> [L; N] {
    axpy_to(y, alpha, x, N)
}

/// y − α x over the first `len` entries, y beyond them.
#[inline(always)]
fn axpy_to<L: Real, const N: usize>(y: &[L; N], alpha: L, x: &[L; N], len: usize) -> [L; N] {
    let mut out = *y;
    for i in 0..N {
        if i < len {
            out[i] = (-alpha).mul_add(x[i], y[i]);
        }
    }
    out
}

/// a / b where b > 0, else 0 (never a NaN from a zero vector).
#[inline(always)]
fn ratio<L: Real>(a: L, b: L) -> L {
    L::select_gt(b, zero(), a / b, zero())
}

/// The Cholesky factor L (lower) of M into `l`, the inverses of its diagonal into `inv_diag`
/// (both zero on entry: the shader writes `sh` the same way, and neither is copied). The loops
/// run over all N entries with a test rather than over shorter ranges, so that they unroll
/// fully.
#[inline(always)]
fn cholesky<L: Real, const N: usize>(m: &[[L; N]; N], l: &mut [[L; N]; N], inv_diag: &mut [L; N]) {
    let one = c::<L>(L::Scalar::of(1.0));
    for j in 0..N {
        let mut d = m[j][j];
        for p in 0..N {
            if p < j {
                d = (-l[j][p]).mul_add(l[j][p], d);
            }
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        inv_diag[j] = one / ljj;
        for i in 0..N {
            if i > j {
                let mut s = m[i][j];
                for p in 0..N {
                    if p < j {
                        s = (-l[i][p]).mul_add(l[j][p], s);
                    }
                }
                l[i][j] = s * inv_diag[j];
            }
        }
    }
}

/// Solves M x = v with M's Cholesky factor: two triangular solves, M never inverted.
#[inline(always)]
fn solve<L: Real, const N: usize>(l: &[[L; N]; N], inv_diag: &[L; N], v: &[L; N]) -> [L; N] {
    let mut y = *v;
    for i in 0..N {
        let mut s = v[i];
        for p in 0..N {
            if p < i {
                s = (-l[i][p]).mul_add(y[p], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    for k in 0..N {
        let i = N - 1 - k;
        let mut s = y[i];
        for p in 0..N {
            if p > i {
                s = (-l[p][i]).mul_add(y[p], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    y
}

/// An orthonormal basis of the span of `rows` columns by Gram–Schmidt: a column adds its
/// direction while fewer than `rank` are kept and it keeps more than the tolerance of the
/// largest column's norm; the others leave a zero vector. Writes the basis into `basis` (zero
/// on entry); returns the mask (0, or NaN where fewer than `rank` directions were found: the
/// hand is singular) and the Gram volume (the product of every column's norm after the earlier
/// directions are removed).
#[inline(always)]
fn gram_schmidt<L: Real, const N: usize>(
    columns: &[[L; N]; MAX_ROWS],
    rows: usize,
    rank: usize,
    basis: &mut [[L; N]; MAX_ROWS],
) -> (L, L) {
    let one = c::<L>(L::Scalar::of(1.0));
    let mut largest = zero::<L>();
    for k in 0..MAX_ROWS {
        if k < rows {
            let norm = dot(&columns[k], &columns[k]).sqrt();
            largest = L::select_gt(norm, largest, norm, largest);
        }
    }
    let floor = c::<L>(singular_tol::<L::Scalar>()) * largest;
    let wanted = c::<L>(L::Scalar::of(rank as f64 - 0.5));
    let mut kept = zero::<L>();
    let mut volume = one;
    for k in 0..MAX_ROWS {
        if k < rows {
            // Twice: one pass leaves v off orthogonal to the basis by ε times the ratio of
            // the column's norm to v's, which a pose task's nearly dependent columns make large.
            let mut v = columns[k];
            for _pass in 0..2 {
                for b in 0..MAX_ROWS {
                    if b < k {
                        v = axpy(&v, dot(&basis[b], &v), &basis[b]);
                    }
                }
            }
            let norm = dot(&v, &v).sqrt();
            volume = volume * norm;
            let room = L::select_gt(wanted, kept, one, zero());
            let keep = L::select_gt(norm, floor, room, zero());
            let scale = L::select_gt(keep, zero(), one / norm, zero());
            for i in 0..N {
                basis[k][i] = v[i] * scale;
            }
            kept = kept + keep;
        }
    }
    let nan = c::<L>(L::Scalar::NAN);
    let mask = L::select_gt(wanted, kept, nan, zero());
    (mask, volume)
}

/// x − U Uᵀ x for the basis of [`gram_schmidt`] (its zero vectors remove nothing).
#[inline(always)]
fn project_out<L: Real, const N: usize>(
    x: &[L; N],
    basis: &[[L; N]; MAX_ROWS],
    rows: usize,
) -> [L; N] {
    let mut y = *x;
    for b in 0..MAX_ROWS {
        if b < rows {
            y = axpy(&y, dot(&basis[b], &y), &basis[b]);
        }
    }
    y
}

/// y − τ (vᵀy) v: the Householder reflection I − τ v vᵀ applied to y.
#[inline(always)]
fn reflect<L: Real, const N: usize>(y: &[L; N], v: &[L; N], tau: L) -> [L; N] {
    axpy(y, tau * dot(v, y), v)
}

/// The dynamic problem in the null space (docs/closed-form.md#the-null-space-form). With Z an
/// orthonormal basis of null(Jₙ), the torques that leave the hand alone are range(M Z), so
/// Sⱼ = YⱼᵀYⱼ = ỸⱼᵀỸⱼ with Ỹⱼ = R⁻ᵀ ZᵀJⱼᵀ, where M Z = Q R: no M⁻¹, and no span of M⁻¹Jₙᵀ,
/// whose last directions come out of cancellation where the task leaves few (a pose task on a
/// 7-joint arm with a light wrist: that form erred by up to 16 % of the largest DRMM in f32).
///
/// Z comes from Householder reflections of `basis` (span(Jₙᵀ), orthonormal, with zero vectors
/// where Gram–Schmidt dropped a column): reflection b takes basis vector b onto ±e_t, t the
/// number of vectors kept before it (a zero vector leaves no reflection and t as it was), so
/// that Q = H₀H₁… has span(Jₙᵀ) in its first r columns and null(Jₙ) in the other `count` =
/// n − r: zₛ = Q e_{r+s}, slots s < `count` (LAPACK's orgqr, column by column). R is
/// Gram–Schmidt's, twice, of M Z. Writes W = Z R⁻¹ into `w_out` (zero on entry; slots from
/// `count` on stay zero), so that every link's Ỹⱼ is Wᵀ Jⱼᵀ (see [`null_project`]), and
/// returns the product of R's diagonal (√det(ZᵀM²Z)).
#[inline(always)]
fn null_space<L: Real, const N: usize>(
    m: &[[L; N]; N],
    basis: &[[L; N]; MAX_ROWS],
    rows: usize,
    count: usize,
    w_out: &mut [[L; N]; N],
) -> L {
    let one = c::<L>(L::Scalar::of(1.0));
    let two = c::<L>(L::Scalar::of(2.0));
    let half = c::<L>(L::Scalar::of(0.5));
    let mut reflector = [[zero::<L>(); N]; MAX_ROWS];
    let mut tau = [zero::<L>(); MAX_ROWS];
    // Vectors kept so far: the row each reflection targets (the same in every lane unless the
    // hand is singular there, or the task's rank is below its rows).
    let mut t = zero::<L>();
    for b in 0..MAX_ROWS {
        if b < rows {
            let mut x = basis[b];
            for a in 0..MAX_ROWS {
                if a < b {
                    x = reflect(&x, &reflector[a], tau[a]);
                }
            }
            // Rows below t hold x's components along the earlier vectors (rounding: the basis
            // is orthonormal) and are left out; e_t is where x is reflected to.
            let mut onto = [zero::<L>(); N];
            let mut head = zero::<L>();
            for i in 0..N {
                let from_t = L::select_gt(c(L::Scalar::of(i as f64 + 0.5)), t, one, zero());
                let past_t = L::select_gt(c(L::Scalar::of(i as f64 - 0.5)), t, one, zero());
                onto[i] = from_t - past_t;
                x[i] = x[i] * from_t;
                head = onto[i].mul_add(x[i], head);
            }
            // v = x + sign(x_t)‖x‖ e_t: no cancellation in v_t.
            let norm = dot(&x, &x).sqrt();
            let alpha = L::select_gt(zero(), head, -norm, norm);
            for i in 0..N {
                x[i] = alpha.mul_add(onto[i], x[i]);
            }
            tau[b] = ratio(two, dot(&x, &x));
            reflector[b] = x;
            // A kept basis vector has unit length, a dropped one zero.
            t = t + L::select_gt(norm, half, one, zero());
        }
    }
    let mut z = [[zero::<L>(); N]; N];
    for s in 0..N {
        if s < count {
            let mut y = [zero::<L>(); N];
            y[N - count + s] = one;
            for k in 0..MAX_ROWS {
                let b = MAX_ROWS - 1 - k;
                if b < rows {
                    y = reflect(&y, &reflector[b], tau[b]);
                }
            }
            z[s] = y;
        }
    }
    let mut q = [[zero::<L>(); N]; N];
    let mut r = [[zero::<L>(); N]; N];
    let mut volume = one;
    for k in 0..N {
        if k < count {
            // M is symmetric: (M zₖ)ᵢ = Σₗ Mᵢₗ zₖₗ.
            let mut w = [zero::<L>(); N];
            for i in 0..N {
                let mut s = zero::<L>();
                for l in 0..N {
                    s = m[i][l].mul_add(z[k][l], s);
                }
                w[i] = s;
            }
            for _pass in 0..2 {
                for b in 0..N {
                    if b < k {
                        let d = dot(&q[b], &w);
                        r[b][k] = r[b][k] + d;
                        w = axpy(&w, d, &q[b]);
                    }
                }
            }
            let norm = dot(&w, &w).sqrt();
            volume = volume * L::select_gt(norm, zero(), norm, one);
            let inv = ratio(one, norm);
            for i in 0..N {
                q[k][i] = w[i] * inv;
            }
            // W R = Z, column k: wₖ = (zₖ − Σ_{b<k} w_b R_bk) / R_kk (0 where R_kk is).
            let mut col = z[k];
            for b in 0..N {
                if b < k {
                    col = axpy(&col, r[b][k], &w_out[b]);
                }
            }
            for i in 0..N {
                w_out[k][i] = col[i] * inv;
            }
        }
    }
    volume
}

/// Ỹ's column for a column `col` of Jⱼᵀ, whose entries from `len` on are zero (the joints
/// past link j): R⁻ᵀ Zᵀ col = Wᵀ col over the `count` slots of W = Z R⁻¹ (see
/// [`null_space`]); the others stay zero. One dot product of `len` entries per slot: forward
/// substitution on Zᵀ col would cost `count` dots of all n entries, a triangle and `count`
/// divisions for each of the three columns of each link.
#[inline(always)]
fn null_project<L: Real, const N: usize>(
    w: &[[L; N]; N],
    count: usize,
    col: &[L; N],
    len: usize,
) -> [L; N] {
    let mut y = [zero::<L>(); N];
    for k in 0..N {
        if k < count {
            y[k] = dot_to(&w[k], col, len);
        }
    }
    y
}

/// The squared area ‖a‖²‖b − proj_a b‖² of the parallelogram a, b.
#[inline(always)]
fn area2<L: Real, const N: usize>(a: &[L; N], b: &[L; N], len: usize) -> L {
    let aa = dot_to(a, a, len);
    let perp = axpy_to(b, ratio(dot_to(a, b, len), aa), a, len);
    aa * dot_to(&perp, &perp, len)
}

/// Newton steps on the characteristic polynomial in [`product`]: quadratic convergence where
/// the root is simple, and enough where it is not (a double root halves the error each step).
const NEWTON_STEPS: usize = 12;

/// A root of λ³ − e₁λ² + e₂λ − e₃ (the characteristic polynomial of a 3×3 positive
/// semi-definite S with eigenvalues λ₁ ≥ λ₂ ≥ λ₃) by Newton's method from `start`: from e₁ the
/// iterates fall monotonically to λ₁, from 0 they rise to λ₃ (the polynomial is convex above e₁/3
/// and concave below it, and λ₃ ≤ e₁/3 ≤ λ₁).
#[inline(always)]
fn eigenvalue<L: Real>(e1: L, e2: L, e3: L, start: L) -> L {
    let (two, three) = (c::<L>(L::Scalar::of(2.0)), c::<L>(L::Scalar::of(3.0)));
    let mut x = start;
    for _ in 0..NEWTON_STEPS {
        let f = ((x - e1) * x + e2) * x - e3;
        let slope = (three * x - two * e1) * x + e2;
        x = x - L::select_gt(slope, zero(), f / slope, zero());
    }
    x
}

/// The product of the `rank` largest singular values of the n×3 matrix Y with columns y
/// (docs/closed-form.md#spatial-arms), from the elementary symmetric functions of the
/// eigenvalues of S = YᵀY computed without forming S: e₁ = trace S = Σ‖yₖ‖², e₂ the sum of the
/// three column pairs' squared areas (Cauchy–Binet), e₃ = det S the squared volume by
/// Gram–Schmidt. Rank 3: √e₃. Rank 2: √(λ₁λ₂) = √(e₂ − λ₃(e₁ − λ₃)), which is √e₂ where
/// λ₃ = 0. Rank 1: √λ₁, which is √e₁ where λ₂ = λ₃ = 0. The smaller eigenvalues vanish at
/// generic configurations when the generic rank is right; where the rank rule counts fewer
/// than the matrix has (an arm whose wrist weighs 10⁻⁴ of its shoulder: σ₂ falls under the
/// rule's 10⁻⁴ cut but is not zero), the roots keep the product the r largest singular values'.
#[inline(always)]
fn product<L: Real, const N: usize>(y: &[[L; N]; 3], rank: u32, len: usize) -> L {
    if rank == 0 {
        return zero();
    }
    let aa = dot_to(&y[0], &y[0], len);
    let b = axpy_to(&y[1], ratio(dot_to(&y[0], &y[1], len), aa), &y[0], len);
    let c1 = axpy_to(&y[2], ratio(dot_to(&y[0], &y[2], len), aa), &y[0], len);
    let bb = dot_to(&b, &b, len);
    let c2 = axpy_to(&c1, ratio(dot_to(&b, &c1, len), bb), &b, len);
    let e3 = aa * bb * dot_to(&c2, &c2, len);
    if rank >= 3 {
        return e3.sqrt();
    }
    let e2 = aa * bb + aa * dot_to(&c1, &c1, len) + area2(&y[1], &y[2], len);
    let e1 = aa + dot_to(&y[1], &y[1], len) + dot_to(&y[2], &y[2], len);
    if rank == 2 {
        let lowest = eigenvalue(e1, e2, e3, zero());
        return lowest.mul_add(lowest - e1, e2).sqrt();
    }
    eigenvalue(e1, e2, e3, e1).sqrt()
}

/// Jacobian of a point p as three rows over the joints: column k < `upto` is aₖ × (p − oₖ)
/// (revolute) or aₖ (prismatic); the others are zero.
#[inline(always)]
fn point_jacobian<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    axis: &[V3<L>; N],
    origin: &[V3<L>; N],
    point: &V3<L>,
    upto: usize,
) -> [[L; N]; 3] {
    let mut jac = [[zero(); N]; 3];
    for k in 0..N {
        if k < upto {
            let column = if p.is_prismatic(k) {
                axis[k]
            } else {
                cross(&axis[k], &sub3(point, &origin[k]))
            };
            for r in 0..3 {
                jac[r][k] = column[r];
            }
        }
    }
    jac
}

/// The pieces of one configuration every link shares.
struct Shared<L, const N: usize> {
    axis: [V3<L>; N],
    origin: [V3<L>; N],
    point: [V3<L>; N],
    chol: [[L; N]; N],
    inv_diag: [L; N],
    basis_kin: [[L; N]; MAX_ROWS],
    /// 0, or NaN where the hand is singular (Jₙ has lost rank): added to every
    /// reconfiguration index.
    mask: L,
    /// W = Z R⁻¹ of [`null_space`] (zero where no dynamic index is requested).
    null_w: [[L; N]; N],
}

/// Every requested index at one pack of configurations of an N-joint chain.
#[inline(always)]
pub fn evaluate_n<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    q: &JointValues<L>,
) -> ChainResults<L> {
    debug_assert_eq!(p.n, N);
    let z = zero::<L>();
    let one = c::<L>(L::Scalar::of(1.0));

    // 1. Frames: joint i's frame is joint i−1's aligned frame times its constant placement
    // (rot, shift), then its motion about or along z. Its axis is that frame's third column,
    // link i's point is its origin (i ≥ 1), body i's centre and inertia follow it.
    let mut r = [[z; 3]; 3];
    for k in 0..3 {
        r[k][k] = one;
    }
    let mut o = [z; 3];
    // Everything the links share is written where they read it.
    let mut sh = Shared {
        axis: [[z; 3]; N],
        origin: [[z; 3]; N],
        point: [[z; 3]; N],
        chol: [[z; N]; N],
        inv_diag: [z; N],
        basis_kin: [[z; N]; MAX_ROWS],
        mask: z,
        null_w: [[z; N]; N],
    };
    let mut com = [[z; 3]; N];
    let mut inertia = [[z; 6]; N];
    for i in 0..N {
        let at = affine(&o, &r, &p.shift[i]);
        let mut fixed = [[z; 3]; 3];
        for row in 0..3 {
            for col in 0..3 {
                let mut s = r[row][0] * c(p.rot[i][col]);
                s = r[row][1].mul_add(c(p.rot[i][3 + col]), s);
                fixed[row][col] = r[row][2].mul_add(c(p.rot[i][6 + col]), s);
            }
        }
        sh.axis[i] = [fixed[0][2], fixed[1][2], fixed[2][2]];
        if i > 0 {
            sh.point[i - 1] = at;
        }
        if p.is_prismatic(i) {
            o = [
                q.disp[i].mul_add(sh.axis[i][0], at[0]),
                q.disp[i].mul_add(sh.axis[i][1], at[1]),
                q.disp[i].mul_add(sh.axis[i][2], at[2]),
            ];
            r = fixed;
        } else {
            o = at;
            let (co, si) = (q.cos[i], q.sin[i]);
            for row in 0..3 {
                r[row][0] = co.mul_add(fixed[row][0], si * fixed[row][1]);
                r[row][1] = co.mul_add(fixed[row][1], -(si * fixed[row][0]));
                r[row][2] = fixed[row][2];
            }
        }
        sh.origin[i] = o;
        com[i] = affine(&o, &r, &p.com[i]);
        // R I Rᵀ, I symmetric.
        let [ixx, iyy, izz, ixy, ixz, iyz] = p.inertia[i].map(c::<L>);
        let local = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]];
        let mut ri = [[z; 3]; 3];
        for row in 0..3 {
            for col in 0..3 {
                let mut s = r[row][0] * local[0][col];
                s = r[row][1].mul_add(local[1][col], s);
                ri[row][col] = r[row][2].mul_add(local[2][col], s);
            }
        }
        let entry = |a: usize, b: usize| {
            let s = ri[a][0] * r[b][0];
            let s = ri[a][1].mul_add(r[b][1], s);
            ri[a][2].mul_add(r[b][2], s)
        };
        inertia[i] = [
            entry(0, 0),
            entry(1, 1),
            entry(2, 2),
            entry(0, 1),
            entry(0, 2),
            entry(1, 2),
        ];
    }
    sh.point[N - 1] = affine(&o, &r, &p.tip);

    // 2. M by the composite-rigid-body algorithm, as src/algorithm/crba.rs: from the hand down,
    // the composite of bodies l…n−1 (centre cc, inertia about it kk) moved by a unit rate of
    // joint l has momentum (lin, ang about cc); M_kl is its generalised force on joint k ≤ l.
    let mut m = [[z; N]; N];
    let mut cc = [z; 3];
    let mut kk = [z; 6];
    for step in 0..N {
        let l = N - 1 - step;
        let d = sub3(&com[l], &cc);
        let share = c::<L>(p.share[l]);
        cc = [
            share.mul_add(d[0], cc[0]),
            share.mul_add(d[1], cc[1]),
            share.mul_add(d[2], cc[2]),
        ];
        // + μ (|d|² I − d dᵀ), μ the reduced mass.
        let mu = c::<L>(p.reduced[l]);
        let dd = dot3(&d, &d);
        kk = [
            kk[0] + inertia[l][0] + mu * (dd - d[0] * d[0]),
            kk[1] + inertia[l][1] + mu * (dd - d[1] * d[1]),
            kk[2] + inertia[l][2] + mu * (dd - d[2] * d[2]),
            kk[3] + inertia[l][3] - mu * (d[0] * d[1]),
            kk[4] + inertia[l][4] - mu * (d[0] * d[2]),
            kk[5] + inertia[l][5] - mu * (d[1] * d[2]),
        ];
        let total = c::<L>(p.total[l]);
        let a = sh.axis[l];
        let (lin, ang) = if p.is_prismatic(l) {
            ([total * a[0], total * a[1], total * a[2]], [z; 3])
        } else {
            let arm = cross(&a, &sub3(&cc, &sh.origin[l]));
            let ang = [
                kk[4].mul_add(a[2], kk[3].mul_add(a[1], kk[0] * a[0])),
                kk[5].mul_add(a[2], kk[1].mul_add(a[1], kk[3] * a[0])),
                kk[2].mul_add(a[2], kk[5].mul_add(a[1], kk[4] * a[0])),
            ];
            ([total * arm[0], total * arm[1], total * arm[2]], ang)
        };
        for k in 0..N {
            if k <= l {
                let f = if p.is_prismatic(k) {
                    dot3(&sh.axis[k], &lin)
                } else {
                    let moment = cross(&sub3(&cc, &sh.origin[k]), &lin);
                    let total_moment = [ang[0] + moment[0], ang[1] + moment[1], ang[2] + moment[2]];
                    dot3(&sh.axis[k], &total_moment)
                };
                m[k][l] = f;
                m[l][k] = f;
            }
        }
        // Joint l's armature on its own diagonal entry.
        m[l][l] = m[l][l] + c::<L>(p.armature[l]);
    }

    // 3. Cholesky M = L Lᵀ.
    cholesky(&m, &mut sh.chol, &mut sh.inv_diag);

    // 4. The hand: Jₙ's rows (linear, then angular for a pose task), the orthonormal basis of
    // span(Jₙᵀ) and, for the dynamic indices, Z and R of the null space.
    let lin = point_jacobian(p, &sh.axis, &sh.origin, &sh.point[N - 1], N);
    let mut jac_hand = [[z; N]; MAX_ROWS];
    for k in 0..N {
        for row in 0..3 {
            jac_hand[row][k] = lin[row][k];
            if !p.is_prismatic(k) {
                jac_hand[3 + row][k] = sh.axis[k][row];
            }
        }
    }
    let rows = p.rows;
    let hand = N - 1;
    let needs = p.needs;
    let mut res = ChainResults {
        drmm: [z; MAX_JOINTS],
        rmm: [z; MAX_JOINTS],
        reach: [z; MAX_JOINTS],
        manip: [z; MAX_JOINTS],
        dynmanip: [z; MAX_JOINTS],
        drmsi: z,
    };
    let links = (1u32 << hand) - 1;
    let dyn_links = needs.y_dyn & links != 0;
    let hand_manip = needs.manip >> hand & 1 == 1;
    let hand_dynmanip = needs.dynmanip >> hand & 1 == 1;
    let dynamic = dyn_links || hand_dynmanip;
    let mut volume_kin = z;
    if needs.y_kin & links != 0 || hand_manip || dynamic {
        (sh.mask, volume_kin) = gram_schmidt(&jac_hand, rows, p.task_rank, &mut sh.basis_kin);
        // manip_n, alone or as a factor of dynmanip_n.
        if rows == 3 && (hand_manip || hand_dynmanip) {
            volume_kin = product(
                &[jac_hand[0], jac_hand[1], jac_hand[2]],
                p.rank_manip[hand],
                N,
            );
        }
        if hand_manip {
            res.manip[hand] = volume_kin;
        }
    }
    let mut volume_dyn = z;
    if dynamic {
        // The hand is singular where Jₙ is (M is invertible); det(Jₙ M⁻² Jₙᵀ) factors into
        // manip_n², det(ZᵀM²Z) and det(M)⁻², none of them from M⁻¹Jₙᵀ.
        let volume_null = null_space(&m, &sh.basis_kin, rows, N - p.task_rank, &mut sh.null_w);
        let mut det_inv = one;
        for i in 0..N {
            det_inv = det_inv * sh.inv_diag[i] * sh.inv_diag[i];
        }
        volume_dyn = volume_kin * volume_null * det_inv;
    }
    if hand_dynmanip {
        res.dynmanip[hand] = volume_dyn;
    }

    // 5. Each link, one at a time.
    for jj in 0..N {
        if jj < hand {
            link_step(p, &sh, jj, &mut res);
        }
    }
    res.drmsi = res.drmsi + sh.mask;
    res
}

/// Link j = jj + 1: Jⱼ, Ỹⱼ = R⁻ᵀZᵀJⱼᵀ (dynamic), Jⱼ − U UᵀJⱼ (kinematic), M⁻¹Jⱼᵀ (dynmanip),
/// and the indices from them.
#[inline(always)]
fn link_step<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    s: &Shared<L, N>,
    jj: usize,
    res: &mut ChainResults<L>,
) {
    let needs = p.needs;
    let bit = |mask: u32| mask >> jj & 1 == 1;
    if !(bit(needs.y_dyn) || bit(needs.y_kin) || bit(needs.manip) || bit(needs.dynmanip)) {
        return;
    }
    let rows = p.rows;
    let jac = point_jacobian(p, &s.axis, &s.origin, &s.point[jj], jj + 1);
    if bit(needs.manip) {
        res.manip[jj] = product(&jac, p.rank_manip[jj], N);
    }
    if bit(needs.dynmanip) {
        let x_link = [0, 1, 2].map(|r| solve(&s.chol, &s.inv_diag, &jac[r]));
        res.dynmanip[jj] = product(&x_link, p.rank_dynmanip[jj], N);
    }
    if bit(needs.y_dyn) {
        let count = N - p.task_rank;
        let mut y_link = [[zero::<L>(); N]; 3];
        for (y, col) in y_link.iter_mut().zip(&jac) {
            *y = null_project(&s.null_w, count, col, jj + 1);
        }
        dynamic_indices(p, &y_link, count, s.mask, jj, res);
    }
    if bit(needs.y_kin) {
        let y_kin = jac.map(|x| project_out(&x, &s.basis_kin, rows));
        res.rmm[jj] = product(&y_kin, p.rank_rmm[jj], N) + s.mask;
    }
}

/// Link j's DRMM, its DRMSI term and its reach from Ỹⱼ (whose ỸⱼᵀỸⱼ is Sⱼ; its columns have
/// `len` = N − r entries, the null space's dimensions), masked NaN where the hand is singular.
#[inline(always)]
fn dynamic_indices<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    y_link: &[[L; N]; 3],
    len: usize,
    mask: L,
    jj: usize,
    res: &mut ChainResults<L>,
) {
    let drmm = product(y_link, p.rank_drmm[jj], len);
    res.drmm[jj] = drmm + mask;
    if p.needs.drmsi {
        res.drmsi = c::<L>(p.drmsi_coef[jj]).mul_add(drmm, res.drmsi);
    }
    if p.needs.reach >> jj & 1 == 1 {
        let u = p.reach_dir.map(c::<L>);
        let mut along = [zero::<L>(); N];
        for i in 0..N {
            if i < len {
                along[i] = u[2].mul_add(
                    y_link[2][i],
                    u[1].mul_add(y_link[1][i], u[0] * y_link[0][i]),
                );
            }
        }
        res.reach[jj] = dot_to(&along, &along, len).sqrt() + mask;
    }
}

/// Calls `f::<T, N>(…)` with the number of joints `n` as a constant (2…12).
macro_rules! with_joints {
    ($n:expr, $f:ident :: <$t:ty>($($arg:expr),*)) => {
        match $n {
            2 => $f::<$t, 2>($($arg),*),
            3 => $f::<$t, 3>($($arg),*),
            4 => $f::<$t, 4>($($arg),*),
            5 => $f::<$t, 5>($($arg),*),
            6 => $f::<$t, 6>($($arg),*),
            7 => $f::<$t, 7>($($arg),*),
            8 => $f::<$t, 8>($($arg),*),
            9 => $f::<$t, 9>($($arg),*),
            10 => $f::<$t, 10>($($arg),*),
            11 => $f::<$t, 11>($($arg),*),
            _ => $f::<$t, 12>($($arg),*),
        }
    };
}

/// Every requested index at one set of joint values, the number of joints chosen at run time.
pub fn evaluate<L: Real>(p: &ChainParams<L::Scalar>, q: &JointValues<L>) -> ChainResults<L> {
    with_joints!(p.n, evaluate_n::<L>(p, q))
}

/// Per axis and sample, each joint's share of its position: (cos, sin, value), the value in
/// user units (degrees or metres) for the limit test, cos and sin of the share in radians for
/// revolute joints. Joint i's position is the sum over axes, its cos and sin the complex
/// product (the constant folded into axis 0).
pub struct JointTables {
    /// `[offset[a] + k · joints + i]`: cos and sin of joint i's share of sample k of axis a (in
    /// radians, the constant in axis 0's), and the share gain · value in user units.
    table: Vec<[f64; 3]>,
    offset: [usize; 3],
    joints: usize,
}

/// Joint i's position so far: cos, sin, and its user-unit sum without the constant.
type Share = (f64, f64, f64);

impl JointTables {
    /// The tables of a job's slice.
    pub fn new(job: &Job) -> JointTables {
        let slice = &job.slice;
        let mut table = Vec::new();
        let mut offset = [0; 3];
        for (a, axis) in slice.axes.iter().enumerate() {
            offset[a] = table.len();
            for k in 0..axis.steps {
                let u = axis.value(k);
                for (i, joint) in slice.joints.iter().enumerate() {
                    let term = u * joint.gain[a];
                    let part = joint.gain[a] * u + if a == 0 { joint.constant } else { 0.0 };
                    let (s, c) = job.model.joints[i].from_user(part).sin_cos();
                    table.push([c, s, term]);
                }
            }
        }
        JointTables {
            table,
            offset,
            joints: slice.joints.len(),
        }
    }

    /// `share` with joint i's share of sample k of axis a added: turned by its angle, and its
    /// term added to the sum in axis order, as [`crate::slice::Slice::user_config`] sums it.
    #[inline(always)]
    fn add(&self, (co, si, sum): Share, a: usize, k: usize, i: usize) -> Share {
        let [tc, ts, term] = self.table[self.offset[a] + k * self.joints + i];
        (co * tc - si * ts, si * tc + co * ts, sum + term)
    }
}

/// Computes the configurations of `tile` into `out` (quantity after quantity), in parallel.
pub fn compute_tile<T: Wide>(
    job: &Job,
    params: &ChainParams<T>,
    tables: &JointTables,
    tile: super::Tile,
    out: &mut [T],
) {
    with_joints!(
        params.n,
        compute_tile_n::<T>(job, params, tables, tile, out)
    )
}

fn compute_tile_n<T: Wide, const N: usize>(
    job: &Job,
    params: &ChainParams<T>,
    tables: &JointTables,
    tile: super::Tile,
    out: &mut [T],
) {
    let slice = &job.slice;
    let last = slice.axes.len() - 1;
    // Axis 0's table holds the joints' constants, so where it is the only axis every joint
    // takes its entry.
    let moved_by_last: [bool; N] =
        std::array::from_fn(|i| last == 0 || slice.joints[i].gain[last] != 0.0);
    let model = &job.model;
    let check_limits = !job.ignore_limits && model.joints.iter().any(|j| j.limits.is_some());
    let mut per_chunk: Vec<Vec<&mut [T]>> =
        (0..tile.len.div_ceil(CHUNK)).map(|_| Vec::new()).collect();
    for plane in out.chunks_mut(tile.len) {
        for (k, part) in plane.chunks_mut(CHUNK).enumerate() {
            per_chunk[k].push(part);
        }
    }
    per_chunk
        .into_par_iter()
        .enumerate()
        .for_each(|(chunk, mut planes)| {
            let _flush = FlushSubnormals::on_this_thread();
            let first = chunk * CHUNK;
            let count = planes[0].len();
            let mut grid = GridIndex::new(slice, tile.start + first as u64);
            let zero = T::Pack::splat(T::default());
            let width = <T::Pack as Lanes>::WIDTH;
            let mut q = JointValues {
                cos: [zero; MAX_JOINTS],
                sin: [zero; MAX_JOINTS],
                disp: [zero; MAX_JOINTS],
            };
            // Each joint's share of the axes before the last (cos, sin, user-unit sum) in the
            // grid row of the current lane: computed at the chunk's first lane and wherever a
            // lane starts a row (the grid moves on in C order).
            let mut row: [Share; N] = [(1.0, 0.0, 0.0); N];
            let mut first_lane = true;
            for base in (0..count).step_by(width) {
                let valid = width.min(count - base);
                let mut outside = [false; 64];
                for lane in 0..valid {
                    let idx = grid.idx;
                    if first_lane || idx[last] == 0 {
                        first_lane = false;
                        for (i, share) in row.iter_mut().enumerate() {
                            *share =
                                (0..last).fold((1.0, 0.0, 0.0), |s, a| tables.add(s, a, idx[a], i));
                        }
                    }
                    for i in 0..N {
                        // A joint the last axis does not move keeps its row's share (its entry
                        // there is cos 0 = 1, sin 0 = 0 and 0, unless the constant is in it).
                        let (co, si, sum) = if moved_by_last[i] {
                            tables.add(row[i], last, idx[last], i)
                        } else {
                            row[i]
                        };
                        let joint = &model.joints[i];
                        let value = joint.from_user(slice.joints[i].constant + sum);
                        if check_limits {
                            let [lo, hi] = params.limits[i];
                            outside[lane] |= !(value >= lo && value <= hi);
                        }
                        q.cos[i].set_lane(lane, T::of(co));
                        q.sin[i].set_lane(lane, T::of(si));
                        q.disp[i].set_lane(lane, T::of(value));
                    }
                    grid.advance(1);
                }
                let res = evaluate_n::<T::Pack, N>(params, &q);
                for (k, &qty) in job.quantities.iter().enumerate() {
                    let v = res.get(qty);
                    for lane in 0..valid {
                        planes[k][base + lane] = if outside[lane] { T::NAN } else { v.lane(lane) };
                    }
                }
            }
        });
}
