//! The spatial fast path: the closed form of docs/closed-form.md#spatial-arms for any serial chain
//! of revolute and prismatic joints, the CPU twin of `shaders/spatial.wgsl`.
//!
//! [`evaluate_n`] is one pass per configuration, in the steps and with the names the shader
//! uses: [`frames`] (forward kinematics in aligned joint frames), [`crba`] (the
//! composite-rigid-body M), `cholesky`, [`hand`] (the orthonormal basis of span(Jₙᵀ), and the
//! null space Z of Jₙ with the R of M Z = Q R), then [`link_step`] once per link. It is generic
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

pub mod params;
pub mod tile;

pub use params::{ChainParams, check};
pub use tile::{JointTables, compute_tile};

use super::common::{Results, axpy, c, cholesky, dot, singular_tol, solve, zero};
use super::lanes::{Real, Scalar};
use crate::indices::Kind;
use crate::model::MAX_JOINTS;

/// Rows of the largest task Jacobian (`pose`).
pub const MAX_ROWS: usize = 6;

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

/// Step 1 of [`evaluate_n`], frames: joint i's frame is joint i−1's aligned frame times its constant placement
/// (rot, shift), then its motion about or along z. Its axis is that frame's third column, link
/// i's point is its origin (i ≥ 1), body i's centre and inertia follow it. Writes `sh.axis`,
/// `sh.origin` and `sh.point` (`frames` in the shader).
#[inline(always)]
fn frames<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    q: &JointValues<L>,
    sh: &mut Shared<L, N>,
) -> Bodies<L, N> {
    let z = zero::<L>();
    let one = c::<L>(L::Scalar::of(1.0));
    let mut r = [[z; 3]; 3];
    for k in 0..3 {
        r[k][k] = one;
    }
    let mut o = [z; 3];
    let mut bodies = Bodies {
        com: [[z; 3]; N],
        inertia: [[z; 6]; N],
    };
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
    sh.point[N - 1] = affine(&o, &r, &p.tip);
    bodies
}

/// Step 2 of [`evaluate_n`]: M by the composite-rigid-body algorithm, as src/algorithm/crba.rs: from the hand down, the
/// composite of bodies l…n−1 (centre cc, inertia about it kk) moved by a unit rate of joint l
/// has momentum (lin, ang about cc); M_kl is its generalised force on joint k ≤ l (`crba` in
/// the shader).
#[inline(always)]
fn crba<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    sh: &Shared<L, N>,
    bodies: &Bodies<L, N>,
) -> [[L; N]; N] {
    let z = zero::<L>();
    let mut m = [[z; N]; N];
    let mut cc = [z; 3];
    let mut kk = [z; 6];
    for step in 0..N {
        let l = N - 1 - step;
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
        for k in 0..N {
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
    m
}

/// Step 4 of [`evaluate_n`], the hand: Jₙ's rows (linear, then angular for a pose task), the orthonormal basis of
/// span(Jₙᵀ) and, for the dynamic indices, Z and R of the null space into `sh`; manip_n and
/// dynmanip_n into `res` (`hand` in the shader).
#[inline(always)]
fn hand<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    m: &[[L; N]; N],
    sh: &mut Shared<L, N>,
    res: &mut ChainResults<L>,
) {
    let z = zero::<L>();
    let one = c::<L>(L::Scalar::of(1.0));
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
    let last = N - 1;
    let needs = p.needs;
    let links = (1u32 << last) - 1;
    let dyn_links = needs.y_dyn & links != 0;
    let hand_manip = needs.manip >> last & 1 == 1;
    let hand_dynmanip = needs.dynmanip >> last & 1 == 1;
    let dynamic = dyn_links || hand_dynmanip;
    let mut volume_kin = z;
    if needs.y_kin & links != 0 || hand_manip || dynamic {
        (sh.mask, volume_kin) = gram_schmidt(&jac_hand, rows, p.task_rank, &mut sh.basis_kin);
        // manip_n, alone or as a factor of dynmanip_n.
        if rows == 3 && (hand_manip || hand_dynmanip) {
            volume_kin = product(
                &[jac_hand[0], jac_hand[1], jac_hand[2]],
                p.rank_manip[last],
                N,
            );
        }
        if hand_manip {
            res.manip[last] = volume_kin;
        }
    }
    let mut volume_dyn = z;
    if dynamic {
        // The hand is singular where Jₙ is (M is invertible); det(Jₙ M⁻² Jₙᵀ) factors into
        // manip_n², det(ZᵀM²Z) and det(M)⁻², none of them from M⁻¹Jₙᵀ.
        let volume_null = null_space(m, &sh.basis_kin, rows, N - p.task_rank, &mut sh.null_w);
        let mut det_inv = one;
        for i in 0..N {
            det_inv = det_inv * sh.inv_diag[i] * sh.inv_diag[i];
        }
        volume_dyn = volume_kin * volume_null * det_inv;
    }
    if hand_dynmanip {
        res.dynmanip[last] = volume_dyn;
    }
}

/// Every requested index at one pack of configurations of an N-joint chain: the twin of
/// `evaluate` in the shader, step for step.
#[inline(always)]
pub fn evaluate_n<L: Real, const N: usize>(
    p: &ChainParams<L::Scalar>,
    q: &JointValues<L>,
) -> ChainResults<L> {
    debug_assert_eq!(p.n, N);
    let z = zero::<L>();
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
    // 1. Frames.
    let bodies = frames(p, q, &mut sh);
    // 2. M.
    let m = crba(p, &sh, &bodies);
    // 3. Cholesky M = L Lᵀ.
    cholesky(&m, &mut sh.chol, &mut sh.inv_diag);
    // 4. The hand.
    let mut res = Results::zero();
    hand(p, &m, &mut sh, &mut res);
    // 5. Each link, one at a time.
    for jj in 0..N {
        if jj < N - 1 {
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
    if p.needs.requested(Kind::Drmsi) != 0 {
        res.drmsi = c::<L>(p.drmsi_coef[jj]).mul_add(drmm, res.drmsi);
    }
    if p.needs.requested(Kind::Reach) >> jj & 1 == 1 {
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

/// Every requested index at one set of joint values, the number of joints chosen at run time.
pub fn evaluate<L: Real>(p: &ChainParams<L::Scalar>, q: &JointValues<L>) -> ChainResults<L> {
    with_joints!(p.n, evaluate_n::<L>(p, q))
}
