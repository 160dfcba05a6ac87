//! The hand's two orthonormal bases in the spatial twin: span(Jₙᵀ) by Gram–Schmidt
//! (`gram_schmidt`, `project_out`) and the null space of Jₙ by Householder reflections, with
//! the R of M Z = Q R (`null_space`, `null_project`) — the functions of the same names in
//! `shaders/spatial.wgsl`.
#![allow(clippy::needless_range_loop)] // index loops keep the code comparable to the shader

use super::{MAX_ROWS, dot_to, ratio};
use crate::engine::cpu::common::{axpy, c, dot, singular_tol, zero};
use crate::engine::cpu::lanes::{Real, Scalar};

/// An orthonormal basis of the span of `rows` columns by Gram–Schmidt: a column adds its
/// direction while fewer than `rank` are kept and it keeps more than the tolerance of the
/// largest column's norm; the others leave a zero vector. Writes the basis into `basis` (zero
/// on entry); returns the mask (0, or NaN where fewer than `rank` directions were found: the
/// hand is singular) and the Gram volume (the product of every column's norm after the earlier
/// directions are removed).
#[inline(always)]
pub(super) fn gram_schmidt<L: Real, const N: usize>(
    columns: &[[L; N]; MAX_ROWS],
    rows: usize,
    rank: usize,
    basis: &mut [[L; N]; MAX_ROWS],
    n: usize,
) -> (L, L) {
    let one = c::<L>(L::Scalar::of(1.0));
    let mut largest = zero::<L>();
    for k in 0..MAX_ROWS {
        if k < rows {
            let norm = dot(&columns[k], &columns[k], n).sqrt();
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
                        v = axpy(&v, dot(&basis[b], &v, n), &basis[b], n);
                    }
                }
            }
            let norm = dot(&v, &v, n).sqrt();
            volume = volume * norm;
            let room = L::select_gt(wanted, kept, one, zero());
            let keep = L::select_gt(norm, floor, room, zero());
            let scale = L::select_gt(keep, zero(), one / norm, zero());
            for i in 0..n {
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
pub(super) fn project_out<L: Real, const N: usize>(
    x: &[L; N],
    basis: &[[L; N]; MAX_ROWS],
    rows: usize,
    n: usize,
) -> [L; N] {
    let mut y = *x;
    for b in 0..MAX_ROWS {
        if b < rows {
            y = axpy(&y, dot(&basis[b], &y, n), &basis[b], n);
        }
    }
    y
}

/// y − τ (vᵀy) v: the Householder reflection I − τ v vᵀ applied to y.
#[inline(always)]
pub(super) fn reflect<L: Real, const N: usize>(y: &[L; N], v: &[L; N], tau: L, n: usize) -> [L; N] {
    axpy(y, tau * dot(v, y, n), v, n)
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
pub(super) fn null_space<L: Real, const N: usize>(
    m: &[[L; N]; N],
    basis: &[[L; N]; MAX_ROWS],
    rows: usize,
    count: usize,
    w_out: &mut [[L; N]; N],
    n: usize,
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
                    x = reflect(&x, &reflector[a], tau[a], n);
                }
            }
            // Rows below t hold x's components along the earlier vectors (rounding: the basis
            // is orthonormal) and are left out; e_t is where x is reflected to.
            let mut onto = [zero::<L>(); N];
            let mut head = zero::<L>();
            for i in 0..n {
                let from_t = L::select_gt(c(L::Scalar::of(i as f64 + 0.5)), t, one, zero());
                let past_t = L::select_gt(c(L::Scalar::of(i as f64 - 0.5)), t, one, zero());
                onto[i] = from_t - past_t;
                x[i] = x[i] * from_t;
                head = onto[i].mul_add(x[i], head);
            }
            // v = x + sign(x_t)‖x‖ e_t: no cancellation in v_t.
            let norm = dot(&x, &x, n).sqrt();
            let alpha = L::select_gt(zero(), head, -norm, norm);
            for i in 0..n {
                x[i] = alpha.mul_add(onto[i], x[i]);
            }
            tau[b] = ratio(two, dot(&x, &x, n));
            reflector[b] = x;
            // A kept basis vector has unit length, a dropped one zero.
            t = t + L::select_gt(norm, half, one, zero());
        }
    }
    let mut z = [[zero::<L>(); N]; N];
    for s in 0..n {
        if s < count {
            let mut y = [zero::<L>(); N];
            y[n - count + s] = one;
            for k in 0..MAX_ROWS {
                let b = MAX_ROWS - 1 - k;
                if b < rows {
                    y = reflect(&y, &reflector[b], tau[b], n);
                }
            }
            z[s] = y;
        }
    }
    let mut q = [[zero::<L>(); N]; N];
    let mut r = [[zero::<L>(); N]; N];
    let mut volume = one;
    for k in 0..n {
        if k < count {
            // M is symmetric: (M zₖ)ᵢ = Σₗ Mᵢₗ zₖₗ.
            let mut w = [zero::<L>(); N];
            for i in 0..n {
                let mut s = zero::<L>();
                for l in 0..n {
                    s = m[i][l].mul_add(z[k][l], s);
                }
                w[i] = s;
            }
            for _pass in 0..2 {
                for b in 0..n {
                    if b < k {
                        let d = dot(&q[b], &w, n);
                        r[b][k] = r[b][k] + d;
                        w = axpy(&w, d, &q[b], n);
                    }
                }
            }
            let norm = dot(&w, &w, n).sqrt();
            volume = volume * L::select_gt(norm, zero(), norm, one);
            let inv = ratio(one, norm);
            for i in 0..n {
                q[k][i] = w[i] * inv;
            }
            // W R = Z, column k: wₖ = (zₖ − Σ_{b<k} w_b R_bk) / R_kk (0 where R_kk is).
            let mut col = z[k];
            for b in 0..n {
                if b < k {
                    col = axpy(&col, r[b][k], &w_out[b], n);
                }
            }
            for i in 0..n {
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
pub(super) fn null_project<L: Real, const N: usize>(
    w: &[[L; N]; N],
    count: usize,
    col: &[L; N],
    len: usize,
    n: usize,
) -> [L; N] {
    let mut y = [zero::<L>(); N];
    for k in 0..N {
        if k < count && k < n {
            y[k] = dot_to(&w[k], col, len, n);
        }
    }
    y
}
