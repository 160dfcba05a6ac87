//! The spatial fast path: the closed form of docs/closed-form.md#spatial-arms for any serial chain
//! of revolute and prismatic joints, the CPU twin of `shaders/spatial.wgsl`.
//!
//! [`evaluate`] is one pass per configuration, in the steps and with the names the shader
//! uses: `frames` (forward kinematics in aligned joint frames), `crba` (the
//! composite-rigid-body M), `cholesky`, `hand` (the orthonormal basis of span(Jₙᵀ), and the
//! null space Z of Jₙ with the R of M Z = Q R), then `link_step` once per link. It is generic
//! over [`Real`]: a [`super::lanes::Pack`] of f32 or f64 lanes on the map engine, or a dual
//! number, which carries exact derivatives through the same code. What it shares with the
//! planar twin is in [`super::common`]; the chain's constants are [`ChainParams`]
//! ([`params`]), the tile loop and its tables are in [`tile`].
//!
//! Joint frames are *aligned*: each joint's frame is turned so that its axis is +z
//! ([`ChainParams::new`] folds the turn into the constant placements), so that a revolute
//! joint's motion is a rotation about z (two columns mixed by cos and sin) and a prismatic
//! joint's a shift along z.
#![allow(clippy::needless_range_loop)] // index loops keep the code comparable to the shader

pub mod basis;
pub mod params;
pub mod singular;
pub mod tile;

use basis::{gram_schmidt, null_project, null_space, project_out};
pub use params::{ChainParams, check, computes};
use singular::{product, spread};
pub use tile::{JointTables, compute_tile};

use super::common::{INVCOND_FLOOR2, Results, c, cholesky, dot, solve, zero};
use super::lanes::{Real, Scalar};
use crate::indices::Kind;
use crate::model::MAX_JOINTS;

/// Rows of the largest task Jacobian (`pose`).
pub const MAX_ROWS: usize = 6;

/// The joints' positions at one pack of configurations: cos and sin of a revolute joint's
/// angle, the displacement (m) of a prismatic one (the other entries are not read). The
/// default is every entry 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct JointValues<L> {
    /// cos qᵢ.
    pub cos: [L; MAX_JOINTS],
    /// sin qᵢ.
    pub sin: [L; MAX_JOINTS],
    /// qᵢ of a prismatic joint, m.
    pub disp: [L; MAX_JOINTS],
}

type V3<L> = [L; 3];

/// a × b (`cross3` in the shader: WGSL's own `cross` takes no f64).
#[inline(always)]
fn cross3<L: Real>(a: &V3<L>, b: &V3<L>) -> V3<L> {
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

/// a · b over the first `len` ≥ 1 of n entries (vectors that are zero past them: Ỹⱼ's
/// columns).
#[inline(always)]
fn dot_to<L: Real, const N: usize>(a: &[L; N], b: &[L; N], len: usize, n: usize) -> L {
    let mut s = a[0] * b[0];
    for i in 1..N {
        if i < len && i < n {
            s = a[i].mul_add(b[i], s);
        }
    }
    s
}

/// y − α x over the first `len` of n entries, y beyond them.
#[inline(always)]
fn axpy_to<L: Real, const N: usize>(
    y: &[L; N],
    alpha: L,
    x: &[L; N],
    len: usize,
    n: usize,
) -> [L; N] {
    let mut out = *y;
    for i in 0..N {
        if i < len && i < n {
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

/// Jacobian of a point p as three rows over the joints: column k < `upto` is aₖ × (p − oₖ)
/// (revolute) or aₖ (prismatic); the others are zero.
#[inline(always)]
fn point_jacobian<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    axis: &[V3<L>; N],
    origin: &[V3<L>; N],
    point: &V3<L>,
    upto: usize,
    n: usize,
) -> [[L; N]; 3] {
    let mut jac = [[zero(); N]; 3];
    for k in 0..N {
        if k < upto && k < n {
            let column = if p.is_prismatic(k) {
                axis[k]
            } else {
                cross3(&axis[k], &sub3(point, &origin[k]))
            };
            for r in 0..3 {
                jac[r][k] = column[r];
            }
        }
    }
    jac
}

/// The pieces of one configuration every link shares (`Shared` in the shader, a private
/// variable there).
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

/// The bodies in the world frame at one configuration: what [`frames`] finds for [`crba`]
/// (`Bodies` in the shader).
struct Bodies<L, const N: usize> {
    /// Body i's centre of mass.
    com: [V3<L>; N],
    /// Body i's inertia about it: xx, yy, zz, xy, xz, yz.
    inertia: [[L; 6]; N],
}

/// Every index of a chain at one pack of configurations.
pub type ChainResults<L> = Results<L, MAX_JOINTS>;

/// Step 1 of [`evaluate`], frames: joint i's frame is joint i−1's aligned frame times its constant placement
/// (rot, shift), then its motion about or along z. Its axis is that frame's third column, link
/// i's point is its origin (i ≥ 1), body i's centre and inertia follow it. Writes `sh.axis`,
/// `sh.origin` and `sh.point` (`frames` in the shader).
#[inline(always)]
fn frames<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    q: &JointValues<L>,
    sh: &mut Shared<L, N>,
    bodies: &mut Bodies<L, N>,
    n: usize,
) {
    let z = zero::<L>();
    let one = c::<L>(L::Scalar::of(1.0));
    let mut r = [[z; 3]; 3];
    for k in 0..3 {
        r[k][k] = one;
    }
    let mut o = [z; 3];
    for i in 0..n {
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
        bodies.com[i] = affine(&o, &r, &p.com[i]);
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
        bodies.inertia[i] = [
            entry(0, 0),
            entry(1, 1),
            entry(2, 2),
            entry(0, 1),
            entry(0, 2),
            entry(1, 2),
        ];
    }
    sh.point[n - 1] = affine(&o, &r, &p.tip);
}

/// Step 2 of [`evaluate`]: M by the composite-rigid-body algorithm, as src/algorithm/crba.rs: from the hand down, the
/// composite of bodies l…n−1 (centre cc, inertia about it kk) moved by a unit rate of joint l
/// has momentum (lin, ang about cc); M_kl is its generalised force on joint k ≤ l (`crba` in
/// the shader).
#[inline(always)]
fn crba<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    sh: &Shared<L, N>,
    bodies: &Bodies<L, N>,
    m: &mut [[L; N]; N],
    n: usize,
) {
    let z = zero::<L>();
    let mut cc = [z; 3];
    let mut kk = [z; 6];
    for step in 0..n {
        let l = n - 1 - step;
        let d = sub3(&bodies.com[l], &cc);
        let share = c::<L>(p.share[l]);
        cc = [
            share.mul_add(d[0], cc[0]),
            share.mul_add(d[1], cc[1]),
            share.mul_add(d[2], cc[2]),
        ];
        // + μ (|d|² I − d dᵀ), μ the reduced mass.
        let mu = c::<L>(p.reduced[l]);
        let dd = dot3(&d, &d);
        let inertia = &bodies.inertia[l];
        kk = [
            kk[0] + inertia[0] + mu * (dd - d[0] * d[0]),
            kk[1] + inertia[1] + mu * (dd - d[1] * d[1]),
            kk[2] + inertia[2] + mu * (dd - d[2] * d[2]),
            kk[3] + inertia[3] - mu * (d[0] * d[1]),
            kk[4] + inertia[4] - mu * (d[0] * d[2]),
            kk[5] + inertia[5] - mu * (d[1] * d[2]),
        ];
        let total = c::<L>(p.total[l]);
        let a = sh.axis[l];
        let (lin, ang) = if p.is_prismatic(l) {
            ([total * a[0], total * a[1], total * a[2]], [z; 3])
        } else {
            let arm = cross3(&a, &sub3(&cc, &sh.origin[l]));
            let ang = [
                kk[4].mul_add(a[2], kk[3].mul_add(a[1], kk[0] * a[0])),
                kk[5].mul_add(a[2], kk[1].mul_add(a[1], kk[3] * a[0])),
                kk[2].mul_add(a[2], kk[5].mul_add(a[1], kk[4] * a[0])),
            ];
            ([total * arm[0], total * arm[1], total * arm[2]], ang)
        };
        for k in 0..n {
            if k <= l {
                let f = if p.is_prismatic(k) {
                    dot3(&sh.axis[k], &lin)
                } else {
                    let moment = cross3(&sub3(&cc, &sh.origin[k]), &lin);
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
}

/// Step 4 of [`evaluate`], the hand: Jₙ's rows (linear, then angular for a pose task), the
/// orthonormal basis of span(Jₙᵀ) and, for the dynamic indices, Z and R of the null space into
/// `sh`; manip_n and dynmanip_n into `res`, of the task's rows or of the three `--axes` takes
/// (`hand` in the shader).
#[inline(always)]
fn hand<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    m: &[[L; N]; N],
    sh: &mut Shared<L, N>,
    res: &mut ChainResults<L>,
    n: usize,
) {
    let z = zero::<L>();
    let one = c::<L>(L::Scalar::of(1.0));
    let lin = point_jacobian(p, &sh.axis, &sh.origin, &sh.point[n - 1], n, n);
    let mut jac_hand = [[z; N]; MAX_ROWS];
    for k in 0..n {
        for row in 0..3 {
            jac_hand[row][k] = lin[row][k];
            if !p.is_prismatic(k) {
                jac_hand[3 + row][k] = sh.axis[k][row];
            }
        }
    }
    let rows = p.rows;
    let last = n - 1;
    let needs = p.needs;
    let links = (1u32 << last) - 1;
    let dyn_links = needs.y_dyn & links != 0;
    let hand_manip = needs.manip >> last & 1 == 1;
    let hand_dynmanip = needs.dynmanip >> last & 1 == 1;
    // `--axes trans|rot`: the hand's indices take three of a pose task's rows.
    let split = p.hand_axes != 0;
    let first = if p.hand_axes == 2 { 3 } else { 0 };
    let jac3 = [jac_hand[first], jac_hand[first + 1], jac_hand[first + 2]];
    let dynamic = dyn_links || (hand_dynmanip && !split);
    let mut volume_kin = z;
    if needs.y_kin & links != 0 || (hand_manip && !split) || dynamic {
        (sh.mask, volume_kin) = gram_schmidt(&jac_hand, rows, p.task_rank, &mut sh.basis_kin, n);
        // manip_n, alone or as a factor of dynmanip_n.
        if rows == 3 && (hand_manip || hand_dynmanip) {
            volume_kin = product(&jac3, p.rank_of(Kind::Manip, last), n, n);
        }
    }
    let three = rows == 3 || split;
    if hand_manip {
        let wanted = three && needs.spread(Kind::Manip, last);
        res.manip[last] = if split {
            unprojected(
                res,
                (Kind::Manip, last),
                &jac3,
                p.rank_of(Kind::Manip, last),
                wanted,
                n,
            )
        } else {
            volume_kin
        };
        if wanted && !split {
            let [low, ratio, _] = spread(&jac3, p.rank_of(Kind::Manip, last), volume_kin, n, n);
            res.put_spread(Kind::Manip, last, (low, ratio));
        }
    }
    let mut volume_dyn = z;
    if dynamic {
        // The hand is singular where Jₙ is (M is invertible); det(Jₙ M⁻² Jₙᵀ) factors into
        // manip_n², det(ZᵀM²Z) and det(M)⁻², none of them from M⁻¹Jₙᵀ.
        let count = n - p.task_rank;
        let volume_null = null_space(m, &sh.basis_kin, rows, count, &mut sh.null_w, n);
        let mut det_inv = one;
        for i in 0..n {
            det_inv = det_inv * sh.inv_diag[i] * sh.inv_diag[i];
        }
        volume_dyn = volume_kin * volume_null * det_inv;
    }
    if hand_dynmanip {
        let wanted = three && needs.spread(Kind::Dynmanip, last);
        if split || wanted {
            let x3 = [0, 1, 2].map(|r| solve(&sh.chol, &sh.inv_diag, &jac3[r], n));
            let rank = p.rank_of(Kind::Dynmanip, last);
            let value = unprojected(res, (Kind::Dynmanip, last), &x3, rank, wanted, n);
            if split {
                volume_dyn = value;
            }
        }
        res.dynmanip[last] = volume_dyn;
    }
}

/// [`evaluate`] for a chain of any length, in arrays of [`MAX_JOINTS`], for what needs no map's
/// speed: the gradient's dual numbers, a value on the f64 pack (which shares the map engine's
/// [`evaluate_into`] for long chains), an operation count.
#[inline(never)]
pub fn evaluate_any<L: Real>(p: &ChainParams<L::Scalar>, q: &JointValues<L>) -> ChainResults<L> {
    evaluate::<L, MAX_JOINTS>(p, q, p.n)
}

/// What [`evaluate_into`] writes: the pieces the links share and the results, made once and
/// reused from one pack of configurations to the next (the tile loop makes one a chunk: zeroing
/// some 8 kB a pack cost more than a position task's DRMM).
pub struct Scratch<L, const N: usize> {
    sh: Shared<L, N>,
    bodies: Bodies<L, N>,
    m: [[L; N]; N],
    /// The results of the last evaluation: each requested entry; the others as they were.
    pub res: ChainResults<L>,
}

impl<L: Real, const N: usize> Scratch<L, N> {
    /// Every entry 0.
    pub fn new() -> Self {
        let z = zero::<L>();
        Scratch {
            sh: Shared {
                axis: [[z; 3]; N],
                origin: [[z; 3]; N],
                point: [[z; 3]; N],
                chol: [[z; N]; N],
                inv_diag: [z; N],
                basis_kin: [[z; N]; MAX_ROWS],
                mask: z,
                null_w: [[z; N]; N],
            },
            bodies: Bodies {
                com: [[z; 3]; N],
                inertia: [[z; 6]; N],
            },
            m: [[z; N]; N],
            res: Results::zero(),
        }
    }
}

impl<L: Real, const N: usize> Default for Scratch<L, N> {
    fn default() -> Self {
        Self::new()
    }
}

/// [`evaluate_into`] a new [`Scratch`].
#[inline(always)]
pub fn evaluate<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    q: &JointValues<L>,
    n: usize,
) -> ChainResults<L> {
    let mut scratch = Scratch::<L, N>::new();
    evaluate_into::<L, N>(p, q, n, &mut scratch);
    scratch.res
}

/// Every requested index at one pack of configurations of an n-joint chain, in arrays of N ≥ n
/// entries, into `scratch.res`: each requested entry is written, the others keep what they held.
/// Every entry of the shared pieces that a step reads is written by an earlier step of the same
/// evaluation (each step writes its entries below n, or below the task's rows, for every pack
/// alike), so `scratch` needs no zeroing between packs. The twin of `evaluate` in the shader,
/// step for step. Every loop over the joints runs over 0..n, or to N with a test of n in the
/// vector helpers ([`common::dot`](crate::engine::cpu::common::dot)), with a test where the shader
/// has one, so that one instance serves every chain up to N joints (the map engine has two a
/// precision, N = 7 and N = 12: [`compute_tile`]).
///
/// Not inlined: one call a pack costs nothing beside the pack's thousands of operations, and
/// each number type and N is then compiled once, for the tile loop and for [`evaluate_any`]
/// alike (the library's release build: 65 s with it inlined, 60 s without, here).
#[inline(never)]
pub fn evaluate_into<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    q: &JointValues<L>,
    n: usize,
    scratch: &mut Scratch<L, N>,
) {
    assert!((2..=N).contains(&n), "{n} joints in arrays of {N}");
    let z = zero::<L>();
    let Scratch { sh, bodies, m, res } = scratch;
    sh.mask = z;
    // 1. Frames.
    frames(p, q, sh, bodies, n);
    // 2. M.
    crba(p, sh, bodies, m, n);
    // 3. Cholesky M = L Lᵀ.
    cholesky(m, &mut sh.chol, &mut sh.inv_diag, n);
    // 4. The hand.
    hand(p, m, sh, res, n);
    // 5. Each link, one at a time; the DRMSI sums over them.
    res.drmsi = z;
    for jj in 0..n {
        if jj < n - 1 {
            link_step(p, sh, jj, res, n);
        }
    }
    res.drmsi = res.drmsi + sh.mask;
}

/// Link j = jj + 1: Jⱼ, Ỹⱼ = R⁻ᵀZᵀJⱼᵀ (dynamic), Jⱼ − U UᵀJⱼ (kinematic), M⁻¹Jⱼᵀ (dynmanip),
/// and the indices from them.
#[inline(always)]
fn link_step<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    s: &Shared<L, N>,
    jj: usize,
    res: &mut ChainResults<L>,
    n: usize,
) {
    let needs = p.needs;
    let bit = |mask: u32| mask >> jj & 1 == 1;
    if !(bit(needs.y_dyn) || bit(needs.y_kin) || bit(needs.manip) || bit(needs.dynmanip)) {
        return;
    }
    let rows = p.rows;
    let jac = point_jacobian(p, &s.axis, &s.origin, &s.point[jj], jj + 1, n);
    if bit(needs.manip) {
        let wanted = needs.spread(Kind::Manip, jj);
        res.manip[jj] = unprojected(
            res,
            (Kind::Manip, jj),
            &jac,
            p.rank_of(Kind::Manip, jj),
            wanted,
            n,
        );
    }
    // M⁻¹Jⱼᵀ, for dynmanip and for the floor of drmm's invcond (relative to ‖M⁻¹Jⱼᵀ‖_F).
    let drmm_spread = bit(needs.y_dyn) && needs.spread(Kind::Drmm, jj);
    let x_link = if bit(needs.dynmanip) || drmm_spread {
        [0, 1, 2].map(|r| solve(&s.chol, &s.inv_diag, &jac[r], n))
    } else {
        [[zero::<L>(); N]; 3]
    };
    if bit(needs.dynmanip) {
        let rank = p.rank_of(Kind::Dynmanip, jj);
        let wanted = needs.spread(Kind::Dynmanip, jj);
        res.dynmanip[jj] = unprojected(res, (Kind::Dynmanip, jj), &x_link, rank, wanted, n);
    }
    if bit(needs.y_dyn) {
        let count = n - p.task_rank;
        let mut y_link = [[zero::<L>(); N]; 3];
        for (y, col) in y_link.iter_mut().zip(&jac) {
            *y = null_project(&s.null_w, count, col, jj + 1, n);
        }
        let drmm = dynamic_indices(p, &y_link, count, s.mask, jj, res, n);
        if drmm_spread {
            let (y, rank) = ((&y_link, count, &x_link), p.rank_of(Kind::Drmm, jj));
            projected_spread(res, Kind::Drmm, jj, y, (rank, drmm), s.mask, n);
        }
    }
    if bit(needs.y_kin) {
        let y_kin = jac.map(|x| project_out(&x, &s.basis_kin, rows, n));
        let rank = p.rank_of(Kind::Rmm, jj);
        let w = product(&y_kin, rank, n, n);
        res.rmm[jj] = w + s.mask;
        if needs.spread(Kind::Rmm, jj) {
            let y = (&y_kin, n, &jac);
            projected_spread(res, Kind::Rmm, jj, y, (rank, w), s.mask, n);
        }
    }
}

/// The product of the `rank` largest singular values of an unprojected Y (Jⱼᵀ or M⁻¹Jⱼᵀ, for
/// `product_kind` manip or dynmanip of link jj + 1), and their σ_min and σ_min/σ_max into `res`
/// where `wanted`.
#[inline(always)]
fn unprojected<L: Real, const N: usize>(
    res: &mut ChainResults<L>,
    (product_kind, jj): (Kind, usize),
    y: &[[L; N]; 3],
    rank: u32,
    wanted: bool,
    n: usize,
) -> L {
    let w = product(y, rank, n, n);
    if wanted {
        let [low, ratio, _] = spread(y, rank, w, n, n);
        res.put_spread(product_kind, jj, (low, ratio));
    }
    w
}

/// σ_min and σ_min/σ_max of a projected Y (Ỹⱼ, whose columns have `len` entries, or the
/// kinematic Yⱼ) for `product_kind` (drmm or rmm) of link jj + 1 into `res`, plus `mask`; the
/// ratio NaN where σ_max² ≤ [`INVCOND_FLOOR2`] of ‖x‖²_F, x the matrix before the projection.
#[inline(never)]
fn projected_spread<L: Real, const N: usize>(
    res: &mut ChainResults<L>,
    product_kind: Kind,
    jj: usize,
    (y, len, x): (&[[L; N]; 3], usize, &[[L; N]; 3]),
    (rank, w): (u32, L),
    mask: L,
    n: usize,
) {
    let [low, ratio, largest] = spread(y, rank, w, len, n);
    let size = dot(&x[0], &x[0], n) + dot(&x[1], &x[1], n) + dot(&x[2], &x[2], n);
    let floor = c::<L>(L::Scalar::of(INVCOND_FLOOR2)) * size;
    let nan = c::<L>(L::Scalar::of(f64::NAN));
    let ratio = L::select_gt(largest, floor, ratio, nan);
    res.put_spread(product_kind, jj, (low + mask, ratio + mask));
}

/// Link j's DRMM, its DRMSI term and its reach from Ỹⱼ (whose ỸⱼᵀỸⱼ is Sⱼ; its columns have
/// `len` = n − r entries, the null space's dimensions), masked NaN where the hand is singular;
/// returns the DRMM unmasked.
#[inline(always)]
fn dynamic_indices<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    y_link: &[[L; N]; 3],
    len: usize,
    mask: L,
    jj: usize,
    res: &mut ChainResults<L>,
    n: usize,
) -> L {
    let drmm = product(y_link, p.rank_of(Kind::Drmm, jj), len, n);
    res.drmm[jj] = drmm + mask;
    if p.needs.requested(Kind::Drmsi) != 0 {
        res.drmsi = c::<L>(p.drmsi_coef[jj]).mul_add(drmm, res.drmsi);
    }
    if p.needs.requested(Kind::Reach) >> jj & 1 == 1 {
        let u = p.reach_dir.map(c::<L>);
        let mut along = [zero::<L>(); N];
        for i in 0..n {
            if i < len {
                along[i] = u[2].mul_add(
                    y_link[2][i],
                    u[1].mul_add(y_link[1][i], u[0] * y_link[0][i]),
                );
            }
        }
        res.reach[jj] = dot_to(&along, &along, len, n).sqrt() + mask;
    }
    drmm
}
