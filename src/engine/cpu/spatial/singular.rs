//! Singular values of the 3-column matrices of the spatial closed form (Jⱼᵀ, M⁻¹Jⱼᵀ, Ỹⱼ and the
//! kinematic Yⱼ): [`product`], the product of the r largest (docs/closed-form.md#spatial-arms),
//! and [`spread`], the smallest and the smallest over the largest. The twin of
//! `shaders/singular.wgsl`, step for step.

use super::{axpy_to, dot_to, ratio};
use crate::engine::cpu::common::{c, zero};
use crate::engine::cpu::lanes::{Real, Scalar};

/// The squared area ‖a‖²‖b − proj_a b‖² of the parallelogram a, b.
#[inline(always)]
fn area2<L: Real, const N: usize>(a: &[L; N], b: &[L; N], len: usize, n: usize) -> L {
    let aa = dot_to(a, a, len, n);
    let perp = axpy_to(b, ratio(dot_to(a, b, len, n), aa), a, len, n);
    aa * dot_to(&perp, &perp, len, n)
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
pub fn product<L: Real, const N: usize>(y: &[[L; N]; 3], rank: u32, len: usize, n: usize) -> L {
    if rank == 0 {
        return zero();
    }
    let aa = dot_to(&y[0], &y[0], len, n);
    let b = axpy_to(
        &y[1],
        ratio(dot_to(&y[0], &y[1], len, n), aa),
        &y[0],
        len,
        n,
    );
    let c1 = axpy_to(
        &y[2],
        ratio(dot_to(&y[0], &y[2], len, n), aa),
        &y[0],
        len,
        n,
    );
    let bb = dot_to(&b, &b, len, n);
    let c2 = axpy_to(&c1, ratio(dot_to(&b, &c1, len, n), bb), &b, len, n);
    let e3 = aa * bb * dot_to(&c2, &c2, len, n);
    if rank >= 3 {
        return e3.sqrt();
    }
    let e2 = aa * bb + aa * dot_to(&c1, &c1, len, n) + area2(&y[1], &y[2], len, n);
    let e1 = aa + dot_to(&y[1], &y[1], len, n) + dot_to(&y[2], &y[2], len, n);
    if rank == 2 {
        let lowest = eigenvalue(e1, e2, e3, zero());
        return lowest.mul_add(lowest - e1, e2).sqrt();
    }
    eigenvalue(e1, e2, e3, e1).sqrt()
}

/// Cyclic sweeps of [`orthogonalize`]: each squares the columns' largest cosine once it is small
/// (three columns are orthogonal to their precision's rounding after three or four; five leave
/// a margin).
const JACOBI_SWEEPS: usize = 5;

#[inline(always)]
fn max<L: Real>(a: L, b: L) -> L {
    L::select_gt(a, b, a, b)
}

#[inline(always)]
fn min<L: Real>(a: L, b: L) -> L {
    L::select_gt(a, b, b, a)
}

/// The squared singular values of the n×3 matrix with columns y (entries past `len` zero), by
/// one-sided Jacobi rotations of the columns (Demmel and Veselić, 1992): each rotation makes one
/// pair orthogonal with t = tan θ = sign(d) 2γ / (|d| + √(d² + 4γ²)), γ their dot product and d
/// the difference of their squared norms, which is 0 where γ is; the squared norms of the
/// orthogonal columns are then the σᵢ². Rotating Y itself rather than diagonalising YᵀY finds
/// each σᵢ to a few ε of itself, not to ε σ₁ (a light wrist's σ₂, σ₃ ≪ σ₁).
#[inline(always)]
fn orthogonalize<L: Real, const N: usize>(y: &[[L; N]; 3], len: usize, n: usize) -> [L; 3] {
    let one = c::<L>(L::Scalar::of(1.0));
    let two = c::<L>(L::Scalar::of(2.0));
    let mut y = *y;
    for _ in 0..JACOBI_SWEEPS {
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let gamma = dot_to(&y[p], &y[q], len, n);
            let d = dot_to(&y[q], &y[q], len, n) - dot_to(&y[p], &y[p], len, n);
            let root = d.mul_add(d, two * two * gamma * gamma).sqrt();
            let size = max(d, -d) + root;
            let signed = L::select_gt(zero(), d, -gamma, gamma);
            let t = ratio(two * signed, size);
            let cos = one / t.mul_add(t, one).sqrt();
            let sin = t * cos;
            for i in 0..n {
                if i < len {
                    let (a, b) = (y[p][i], y[q][i]);
                    y[p][i] = cos.mul_add(a, -(sin * b));
                    y[q][i] = sin.mul_add(a, cos * b);
                }
            }
        }
    }
    [0, 1, 2].map(|k| dot_to(&y[k], &y[k], len, n))
}

/// σ_min and σ_min/σ_max of the `rank` largest singular values of the n×3 matrix Y with columns
/// y (entries past `len` zero), given their product `w` ([`product`]), and λ₁ = σ_max²: λ₁ ≥ λ₂
/// from `orthogonalize`; rank 2: σ₂ = w / σ₁, rank 3: σ₃ = w / (σ₁σ₂); rank 1: σ₁, and 1.
/// Called only where a minsv or invcond is requested, out of line: the map's instances do not
/// grow by it.
#[inline(never)]
pub fn spread<L: Real, const N: usize>(
    y: &[[L; N]; 3],
    rank: u32,
    w: L,
    len: usize,
    n: usize,
) -> [L; 3] {
    let one = c::<L>(L::Scalar::of(1.0));
    if rank < 2 {
        return [w, one, w * w];
    }
    let [a, b, d] = orthogonalize(y, len, n);
    let largest = max(max(a, b), d);
    let middle = max(min(a, b), min(max(a, b), d));
    let low = if rank == 2 {
        ratio(w, largest.sqrt())
    } else {
        ratio(w, (largest * middle).sqrt())
    };
    [low, ratio(low, largest.sqrt()), largest]
}
