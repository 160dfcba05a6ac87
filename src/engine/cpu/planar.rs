//! The CPU fast path: the closed form of docs/closed-form.md, the twin of `shaders/planar.wgsl`.
//!
//! [`evaluate`] reads line by line like the shader's `evaluate`, in the same steps (`crba`,
//! `cholesky`, `hand`, then `link_step` once per link) and with the same names (`x_hand`,
//! `x_link`, `y_link`, `s_link`, `Shared`, `Basis`), but each variable is a [`Pack`] of
//! [`LANES`] configurations so that the compiler emits SIMD; it is generic over f32 and f64.
//! What it shares with the spatial twin is in [`super::common`]. Tiles are split across cores
//! with rayon.
#![allow(clippy::needless_range_loop)] // index loops keep the code comparable to the shader

use super::common::{
    CHUNK, INVCOND_FLOOR2, Results, axpy, cholesky, chunks, dot, singular_tol, solve,
};
use super::lanes::{LANES, Pack, Real, Scalar};
use crate::engine::{GridIndex, Job, Kind, Needs, Tile, TrigTables};
use crate::error::Result;
use crate::indices::Ranks;
use crate::model::planar::MAX_LINKS;
use crate::slice::MAX_AXES;
use rayon::prelude::*;

/// The generic rank rⱼ of Λⱼ of each link of a planar arm of `n` links, min(2, j, n − j, n − 2),
/// by link − 1, as the twin reads it (the shader computes the same from its constants).
fn planar_drmm_ranks(n: usize) -> [u32; MAX_LINKS] {
    let mut r = [0; MAX_LINKS];
    for (j, &rank) in Ranks::planar(n).drmm.iter().enumerate() {
        r[j] = rank as u32;
    }
    r
}

/// Robot and job constants in the kernel's precision: the twin of the shader's
/// `Params`, `Reals` and `Tile` buffers together.
#[derive(Debug, Clone)]
pub struct Params<T> {
    /// Number of links.
    pub n: usize,
    /// lᵢ.
    pub length: [T; MAX_LINKS],
    /// The inertia of each link as the composite-body recursion of M reads it (`crba`): `arm[l]` = m_l com_l + W_{l+1} l_l, with W_{l+1} the mass of links l+1…n.
    pub arm: [T; MAX_LINKS],
    /// `own[l]` = W_{l+1} l_l² + m_l com_l² + I_l.
    pub own: [T; MAX_LINKS],
    /// Generic rank rⱼ of Λⱼ.
    pub rank: [u32; MAX_LINKS],
    /// Which intermediate results each link needs, and what is requested.
    pub needs: Needs,
    /// DRMSI weights aⱼ.
    pub weight: [T; MAX_LINKS],
    /// DRMSI singular-value scale s.
    pub scale: T,
    /// Unit direction of `reach_j(u)`.
    pub reach_dir: [T; 2],
}

impl<T: Scalar> Params<T> {
    /// The constants of a job; an error for an arm that is not planar.
    pub fn new(job: &Job) -> Result<Params<T>> {
        let robot = job.planar()?;
        let n = robot.n();
        let per_link = |f: &dyn Fn(&crate::model::planar::Link) -> f64| {
            let mut a = [T::default(); MAX_LINKS];
            for (i, l) in robot.links.iter().enumerate() {
                a[i] = T::of(f(l));
            }
            a
        };
        // The composite-body constants, in f64 once per job rather than per configuration.
        let (mut arm, mut own) = ([T::default(); MAX_LINKS], [T::default(); MAX_LINKS]);
        let mut outer_mass = 0.0;
        for (i, l) in robot.links.iter().enumerate().rev() {
            arm[i] = T::of(l.mass * l.com + outer_mass * l.length);
            own[i] = T::of(outer_mass * l.length * l.length + l.mass * l.com * l.com + l.inertia);
            outer_mass += l.mass;
        }
        let mut weight = [T::default(); MAX_LINKS];
        for j in 1..n {
            weight[j - 1] = T::of(job.opts.weight(j));
        }
        Ok(Params {
            n,
            length: per_link(&|l| l.length),
            arm,
            own,
            rank: planar_drmm_ranks(n),
            needs: job.needs,
            weight,
            scale: T::of(job.opts.scale),
            // The planar arm moves in y–z: only those components of u enter.
            reach_dir: [T::of(job.reach_dir[1]), T::of(job.reach_dir[2])],
        })
    }
}

/// An n-vector per configuration, in an array of N ≥ n (the map engine's N = n, a constant, so
/// that loops unroll).
type Vector<T, const N: usize> = [Pack<T>; N];

/// The product of the first `rank` singular values of the 2×n matrix whose rows are a and b
/// (equivalently of the n×2 matrix with columns a, b): docs/closed-form.md#products-of-singular-values.
/// Rank 2: σ₁σ₂ = ‖a‖·‖b − proj_a b‖; rank 1: σ₁ = √λ_max(S), S = [a·a a·b; a·b b·b].
#[inline(always)]
fn sigma_product<T: Scalar, const N: usize>(
    a: &Vector<T, N>,
    b: &Vector<T, N>,
    rank: u32,
    n: usize,
) -> Pack<T> {
    match rank {
        0 => Pack::splat(T::default()),
        1 => lambda_max(a, b, n).sqrt(),
        _ => {
            let n0 = dot(a, a, n);
            let r = axpy(b, dot(a, b, n) / n0, a, n);
            (n0 * dot(&r, &r, n)).sqrt()
        }
    }
}

/// σ_min and σ_min/σ_max of the `rank` largest singular values of the 2×n matrix with rows a
/// and b, given their product `w` ([`sigma_product`]), and λ_max = σ_max²: λ_max of S as in the
/// rank-1 product; for rank 2, σ_min = w / σ_max and σ_min/σ_max = w / λ_max (no difference of
/// nearly equal numbers); for rank 1 the one singular value, and 1 (`sigma_spread` in the
/// shader).
#[inline(never)]
fn sigma_spread<T: Scalar, const N: usize>(
    a: &Vector<T, N>,
    b: &Vector<T, N>,
    rank: u32,
    w: Pack<T>,
    n: usize,
) -> [Pack<T>; 3] {
    if rank < 2 {
        return [w, Pack::splat(T::of(1.0)), w * w];
    }
    let lambda_max = lambda_max(a, b, n);
    [w / lambda_max.sqrt(), w / lambda_max, lambda_max]
}

/// The larger eigenvalue of S = [a·a a·b; a·b b·b], σ_max² of the 2×n matrix with rows a and b
/// (`lambda_max` in the shader).
#[inline(always)]
fn lambda_max<T: Scalar, const N: usize>(a: &Vector<T, N>, b: &Vector<T, N>, n: usize) -> Pack<T> {
    let (s00, s01, s11) = (dot(a, a, n), dot(a, b, n), dot(b, b, n));
    let half = Pack::splat(T::of(0.5));
    let mean = half * (s00 + s11);
    let diff = half * (s00 - s11);
    mean + (diff * diff + s01 * s01).sqrt()
}

/// Link j's σ_min and σ_min/σ_max of Λⱼ (rows y) into `out` for `product` (drmm or rmm), NaN
/// where the hand's basis is singular (`resid` ≤ `limit`) and the ratio NaN also where σ_max² is
/// under [`INVCOND_FLOOR2`] of ‖x‖²_F, x the matrix before the projection (`emit_spread` in the
/// shader).
#[inline(never)]
fn projected_spread<T: Scalar, const N: usize>(
    out: &mut PlanarResults<T>,
    product: Kind,
    j: usize,
    (y, x): (&[Vector<T, N>; 2], &[Vector<T, N>; 2]),
    (rank, w): (u32, Pack<T>),
    (resid, limit): (Pack<T>, Pack<T>),
    n: usize,
) {
    let [low, ratio, lambda_max] = sigma_spread(&y[0], &y[1], rank, w, n);
    let floor = Pack::splat(T::of(INVCOND_FLOOR2)) * (dot(&x[0], &x[0], n) + dot(&x[1], &x[1], n));
    let ratio = ratio.nan_where_le(lambda_max, floor);
    out.put_spread(
        product,
        j - 1,
        (
            low.nan_where_le(resid, limit),
            ratio.nan_where_le(resid, limit),
        ),
    );
}

/// The rows (y, z) of the 2×n Jacobian Jⱼ of link j's tip: column i < j is
/// (−(p − oᵢ)_z, (p − oᵢ)_y), columns i ≥ j are zero.
#[inline(always)]
fn tip_jacobian<T: Scalar, const N: usize>(
    oy: &[Pack<T>; MAX_LINKS + 1],
    oz: &[Pack<T>; MAX_LINKS + 1],
    j: usize,
    n: usize,
) -> [Vector<T, N>; 2] {
    let zero = Pack::splat(T::default());
    let mut jac = [[zero; N]; 2];
    for i in 0..n {
        if i < j {
            jac[0][i] = -(oz[j] - oz[i]);
            jac[1][i] = oy[j] - oy[i];
        }
    }
    jac
}

/// Orthonormal basis (u₁, u₂) of span(a, b) by Gram–Schmidt, with ‖b̂‖ and ‖b‖: where ‖b̂‖ is
/// tiny against ‖b‖, b is (numerically) parallel to a and the basis is undefined.
#[inline(always)]
fn gram_schmidt<T: Scalar, const N: usize>(
    a: &Vector<T, N>,
    b: &Vector<T, N>,
    n: usize,
) -> Basis<T, N> {
    let one = Pack::splat(T::of(1.0));
    let inv_a = one / dot(a, a, n).sqrt();
    let mut u1 = *a;
    for i in 0..n {
        u1[i] = a[i] * inv_a;
    }
    let b_hat = axpy(b, dot(&u1, b, n), &u1, n);
    let norm_b_hat = dot(&b_hat, &b_hat, n).sqrt();
    let inv_b = one / norm_b_hat;
    let mut u2 = b_hat;
    for i in 0..n {
        u2[i] = b_hat[i] * inv_b;
    }
    Basis {
        u1,
        u2,
        resid: norm_b_hat,
        norm: dot(b, b, n).sqrt(),
    }
}

/// x − U Uᵀ x: removes span(u₁, u₂) from x.
#[inline(always)]
fn project_out<T: Scalar, const N: usize>(
    x: &Vector<T, N>,
    u1: &Vector<T, N>,
    u2: &Vector<T, N>,
    n: usize,
) -> Vector<T, N> {
    let x1 = axpy(x, dot(u1, x, n), u1, n);
    axpy(&x1, dot(u2, &x1, n), u2, n)
}

/// Orthonormal basis (u₁, u₂) of span(a, b), ‖b̂‖ and ‖b‖ ([`gram_schmidt`]; `Basis` in the
/// shader).
#[derive(Debug, Clone, Copy)]
struct Basis<T, const N: usize> {
    u1: Vector<T, N>,
    u2: Vector<T, N>,
    resid: Pack<T>,
    norm: Pack<T>,
}

/// What every link's step reads besides the factor L of M: the arm's geometry, L's inverse
/// diagonal and the hand's bases (`Shared` in the shader).
struct Shared<T, const N: usize> {
    oy: [Pack<T>; MAX_LINKS + 1],
    oz: [Pack<T>; MAX_LINKS + 1],
    inv_diag: Vector<T, N>,
    x_hand: [Vector<T, N>; 2],
    hand: Basis<T, N>,
    kin: Basis<T, N>,
}

/// Every index of a planar arm at one pack of configurations.
pub type PlanarResults<T> = Results<Pack<T>, MAX_LINKS>;

/// Every requested index of link j (1 ≤ j ≤ n) into `out`, its DRMSI term added to
/// `out.drmsi`: the twin of `link_step` in `shaders/planar.wgsl`, step for step.
#[inline(always)]
fn link_step<T: Scalar, const N: usize>(
    p: &Params<T>,
    j: usize,
    l: &[Vector<T, N>; N],
    sh: &Shared<T, N>,
    out: &mut PlanarResults<T>,
    n: usize,
) {
    let zero = Pack::splat(T::default());
    let bit = 1u32 << (j - 1);
    let j_link = tip_jacobian::<T, N>(&sh.oy, &sh.oz, j, n);
    let full_rank = 2.min(j) as u32;
    if p.needs.manip & bit != 0 {
        out.manip[j - 1] = sigma_product(&j_link[0], &j_link[1], full_rank, n);
        if p.needs.spread(Kind::Manip, j - 1) {
            let [low, ratio, _] =
                sigma_spread(&j_link[0], &j_link[1], full_rank, out.manip[j - 1], n);
            out.put_spread(Kind::Manip, j - 1, (low, ratio));
        }
    }
    let dyn_needed = p.needs.dynmanip & bit != 0 || (j < n && p.needs.y_dyn & bit != 0);
    let kin_needed = j < n && p.needs.y_kin & bit != 0;
    if !dyn_needed && !kin_needed {
        return;
    }
    // 5. Xⱼ = M⁻¹Jⱼᵀ; Yⱼ = Xⱼ − U Uᵀ Xⱼ; Λⱼ Λⱼᵀ = Yⱼᵀ Yⱼ = Sⱼ (paper Eq. 15, docs/closed-form.md#the-idea).
    let x_link = if j == n {
        sh.x_hand
    } else if dyn_needed {
        [
            solve(l, &sh.inv_diag, &j_link[0], n),
            solve(l, &sh.inv_diag, &j_link[1], n),
        ]
    } else {
        [[zero; N]; 2]
    };
    if p.needs.dynmanip & bit != 0 {
        out.dynmanip[j - 1] = sigma_product(&x_link[0], &x_link[1], full_rank, n);
        if p.needs.spread(Kind::Dynmanip, j - 1) {
            let [low, ratio, _] =
                sigma_spread(&x_link[0], &x_link[1], full_rank, out.dynmanip[j - 1], n);
            out.put_spread(Kind::Dynmanip, j - 1, (low, ratio));
        }
    }
    if j == n {
        return;
    }
    // The generic rank rⱼ of Λⱼ.
    let rank = p.rank[j - 1];
    let tol = Pack::splat(singular_tol::<T>());
    if p.needs.y_dyn & bit != 0 {
        let Basis {
            u1,
            u2,
            resid,
            norm,
        } = &sh.hand;
        let y_link = [
            project_out(&x_link[0], u1, u2, n),
            project_out(&x_link[1], u1, u2, n),
        ];
        // DRMM (paper Eq. 23): σ₁⋯σ_r of Λⱼ.
        let w = sigma_product(&y_link[0], &y_link[1], rank, n);
        out.drmm[j - 1] = w.nan_where_le(*resid, tol * *norm);
        if p.needs.spread(Kind::Drmm, j - 1) {
            let limits = (*resid, tol * *norm);
            projected_spread(out, Kind::Drmm, j, (&y_link, &x_link), (rank, w), limits, n);
        }
        // Where reach is not requested the twin skips its three dot products (in the shader
        // they compile away).
        if p.needs.requested(Kind::Reach) & bit != 0 {
            // s_link = Sⱼ, for reach_j(u) = √(uᵀ Sⱼ u).
            let s_link = [
                dot(&y_link[0], &y_link[0], n),
                dot(&y_link[0], &y_link[1], n),
                dot(&y_link[1], &y_link[1], n),
            ];
            let (uy, uz) = (Pack::splat(p.reach_dir[0]), Pack::splat(p.reach_dir[1]));
            let two = Pack::splat(T::of(2.0));
            // Without a null space (n = 2) Λⱼ = 0 exactly; the projection leaves only rounding.
            let reach = if rank == 0 {
                zero
            } else {
                (uy * uy * s_link[0] + two * uy * uz * s_link[1] + uz * uz * s_link[2]).sqrt()
            };
            out.reach[j - 1] = reach.nan_where_le(*resid, tol * *norm);
        }
        // DRMSI (paper Eq. 24): Vⱼ = π s² σ₁σ₂ (r = 2) or 2 s σ₁ (r = 1).
        let s = Pack::splat(p.scale);
        let volume = match rank {
            2 => Pack::splat(T::of(std::f64::consts::PI)) * s * s * w,
            1 => Pack::splat(T::of(2.0)) * s * w,
            _ => zero,
        };
        out.drmsi = out.drmsi + Pack::splat(p.weight[j - 1]) * volume;
    }
    if p.needs.y_kin & bit != 0 {
        // The kinematic twin (M = I): Yᵏⱼ = Jⱼᵀ − K Kᵀ Jⱼᵀ.
        let Basis { u1: k1, u2: k2, .. } = &sh.kin;
        let y_kin = [
            project_out(&j_link[0], k1, k2, n),
            project_out(&j_link[1], k1, k2, n),
        ];
        let w = sigma_product(&y_kin[0], &y_kin[1], rank, n);
        out.rmm[j - 1] = w.nan_where_le(sh.kin.resid, tol * sh.kin.norm);
        if p.needs.spread(Kind::Rmm, j - 1) {
            let limits = (sh.kin.resid, tol * sh.kin.norm);
            projected_spread(out, Kind::Rmm, j, (&y_kin, &j_link), (rank, w), limits, n);
        }
    }
}

/// Step 2 of [`evaluate`]: the inertia matrix
/// M_kl = Σ_{i ≥ max(k,l)} mᵢ (cᵢ − o_k)·(cᵢ − o_l) + Iᵢ (docs/conventions.md#planar-arms),
/// upper triangle, from the composite bodies of links l…n (the planar composite-rigid-body
/// recursion): with W_l = Σ_{i≥l} mᵢ, E_l = Σ_{i≥l} mᵢ (cᵢ − o_l) and D_l = M_ll,
///
/// ```text
/// E_l = E_{l+1} + (m_l com_l + W_{l+1} l_l) e_l,
/// D_l = D_{l+1} + 2 l_l e_l·E_{l+1} + W_{l+1} l_l² + m_l com_l² + I_l,
/// M_kl = D_l + (o_l − o_k)·E_l  (k < l).
/// ```
///
/// The per-link constants `arm` and `own` (the e_l coefficient and the constant term) come
/// from [`Params`], computed once per job (`crba` in the shader).
#[inline(always)]
fn crba<T: Scalar, const N: usize>(
    p: &Params<T>,
    cos: &Vector<T, N>,
    sin: &Vector<T, N>,
    oy: &[Pack<T>; MAX_LINKS + 1],
    oz: &[Pack<T>; MAX_LINKS + 1],
    n: usize,
) -> [Vector<T, N>; N] {
    let zero = Pack::splat(T::default());
    let mut m = [[zero; N]; N];
    let (mut ey_sum, mut ez_sum, mut d_sum) = (zero, zero, zero);
    for k in 0..n {
        let i = n - 1 - k;
        let (ey, ez) = (-sin[i], cos[i]);
        let along = ey.mul_add(ey_sum, ez * ez_sum);
        let twice_len = Pack::splat(T::of(2.0) * p.length[i]);
        d_sum = twice_len.mul_add(along, d_sum + Pack::splat(p.own[i]));
        let arm = Pack::splat(p.arm[i]);
        ey_sum = arm.mul_add(ey, ey_sum);
        ez_sum = arm.mul_add(ez, ez_sum);
        m[i][i] = d_sum;
        for r in 0..n {
            if r < i {
                m[r][i] = (oy[i] - oy[r]).mul_add(ey_sum, (oz[i] - oz[r]).mul_add(ez_sum, d_sum));
            }
        }
    }
    m
}

/// Step 4 of [`evaluate`], the hand: Xₙ = M⁻¹Jₙᵀ and an orthonormal basis U of its span (the row space of Jₙ M⁻¹),
/// and the basis K of span(Jₙᵀ) for the kinematic indices, into `sh` (`hand` in the shader).
#[inline(always)]
fn hand<T: Scalar, const N: usize>(
    p: &Params<T>,
    l: &[Vector<T, N>; N],
    sh: &mut Shared<T, N>,
    n: usize,
) {
    let j_hand = tip_jacobian::<T, N>(&sh.oy, &sh.oz, n, n);
    let reconfig = p.needs.y_dyn != 0;
    if reconfig || p.needs.dynmanip >> (n - 1) & 1 == 1 {
        sh.x_hand = [
            solve(l, &sh.inv_diag, &j_hand[0], n),
            solve(l, &sh.inv_diag, &j_hand[1], n),
        ];
    }
    if reconfig {
        sh.hand = gram_schmidt(&sh.x_hand[0], &sh.x_hand[1], n);
    }
    if p.needs.y_kin != 0 {
        sh.kin = gram_schmidt(&j_hand[0], &j_hand[1], n);
    }
}

/// [`evaluate`] for an arm of any number of links, in arrays of [`MAX_LINKS`]: one instance of
/// the closed form for every arm, for what needs no map's speed (`eval` on the twin, an
/// operation count).
#[inline(never)]
pub fn evaluate_any<T: Scalar>(
    p: &Params<T>,
    cos: &Vector<T, MAX_LINKS>,
    sin: &Vector<T, MAX_LINKS>,
) -> PlanarResults<T> {
    evaluate::<T, MAX_LINKS>(p, cos, sin, p.n)
}

/// [`evaluate_into_shared`] a [`Results`] of zeros.
#[inline(always)]
pub fn evaluate<T: Scalar, const N: usize>(
    p: &Params<T>,
    cos: &Vector<T, N>,
    sin: &Vector<T, N>,
    n: usize,
) -> PlanarResults<T> {
    let mut out = Results::zero();
    evaluate_into_shared(p, cos, sin, n, &mut out);
    out
}

/// Every requested index at one pack of configurations of an arm of n links, in arrays of
/// N ≥ n, from the cos and sin of the absolute link angles θᵢ, into `out`: each requested
/// entry is written, the others keep what they held (the tile loop zeroes `out` once a chunk,
/// not a 3 kB struct a pack). The twin of `evaluate` in `shaders/planar.wgsl`. The map
/// engine's instance for the paper's arm calls it with n = N, a constant, so that every loop
/// unrolls (see [`compute_tile`]); the others call it through [`evaluate_into_shared`].
#[inline(always)]
pub fn evaluate_into<T: Scalar, const N: usize>(
    p: &Params<T>,
    cos: &Vector<T, N>,
    sin: &Vector<T, N>,
    n: usize,
    out: &mut PlanarResults<T>,
) {
    assert!((2..=N).contains(&n), "{n} links in arrays of {N}");
    debug_assert_eq!(n, p.n);
    let zero = Pack::splat(T::default());
    let one = Pack::splat(T::of(1.0));
    let tol = Pack::splat(singular_tol::<T>());
    let none = Basis {
        u1: [zero; N],
        u2: [zero; N],
        resid: one,
        norm: zero,
    };
    let mut sh = Shared {
        oy: [zero; MAX_LINKS + 1],
        oz: [zero; MAX_LINKS + 1],
        inv_diag: [zero; N],
        x_hand: [[zero; N]; 2],
        hand: none,
        kin: none,
    };

    // 1. Joint origins oᵢ (docs/conventions.md#planar-arms) and link directions eᵢ = (−sin θᵢ, cos θᵢ).
    for i in 0..n {
        sh.oy[i + 1] = Pack::splat(p.length[i]).mul_add(-sin[i], sh.oy[i]);
        sh.oz[i + 1] = Pack::splat(p.length[i]).mul_add(cos[i], sh.oz[i]);
    }

    // 2. The inertia matrix.
    let m = crba(p, cos, sin, &sh.oy, &sh.oz, n);

    // 3. Cholesky factor M = L Lᵀ (never invert M).
    let mut l = [[zero; N]; N];
    cholesky(&m, &mut l, &mut sh.inv_diag, n);

    // 4. The hand.
    hand(p, &l, &mut sh, n);

    // 5. Every link (the shader calls its `link_step` with each j a literal); the DRMSI sums
    // over them.
    out.drmsi = zero;
    for j in 1..=n {
        link_step(p, j, &l, &sh, out, n);
    }
    out.drmsi = out.drmsi.nan_where_le(sh.hand.resid, tol * sh.hand.norm);
}

/// [`evaluate_into`], not inlined, where n is read at run time: one instance a number type and
/// N, which the padded tile loop and [`evaluate_any`] share (one call a pack costs nothing beside
/// the pack's hundreds of operations). The instance of exactly 4 links inlines
/// [`evaluate_into`] itself, so that n is the constant N in it.
#[inline(never)]
pub fn evaluate_into_shared<T: Scalar, const N: usize>(
    p: &Params<T>,
    cos: &Vector<T, N>,
    sin: &Vector<T, N>,
    n: usize,
    out: &mut PlanarResults<T>,
) {
    evaluate_into(p, cos, sin, n, out);
}

/// The trig tables in the kernel's precision.
pub struct Tables<T> {
    table: Vec<[T; 2]>,
    offset: [usize; MAX_AXES],
    /// The last axis' cos and sin, link-major (`[i · steps + k]`), so that the lanes of a pack
    /// along that axis load as one vector.
    last_cos: Vec<T>,
    last_sin: Vec<T>,
}

impl<T: Scalar> Tables<T> {
    /// The tables of `slice`.
    pub fn new(slice: &crate::slice::Slice) -> Tables<T> {
        let trig = TrigTables::new(slice);
        let n = slice.n;
        let last = slice.axes.len() - 1;
        let steps = slice.axes[last].steps;
        let entry = |i: usize, k: usize| trig.table[trig.offset[last] + k * n + i];
        let link_major = |part: usize| {
            (0..n)
                .flat_map(|i| (0..steps).map(move |k| T::of(entry(i, k)[part])))
                .collect()
        };
        Tables {
            table: trig.table.iter().map(|p| p.map(T::of)).collect(),
            offset: trig.offset,
            last_cos: link_major(0),
            last_sin: link_major(1),
        }
    }

    /// cos θᵢ and sin θᵢ of the `valid` configurations from `grid` on, into the lanes of `cos`
    /// and `sin` (the twin of `link_trig` in the shader). Padding lanes of the last pack keep
    /// earlier values; their results are dropped.
    #[inline(always)]
    fn link_trig<const N: usize>(
        &self,
        slice: &crate::slice::Slice,
        grid: &GridIndex,
        valid: usize,
        cos: &mut Vector<T, N>,
        sin: &mut Vector<T, N>,
        n: usize,
    ) {
        let idx = grid.idx;
        let last = grid.last();
        let steps = grid.dims()[last];
        if valid == LANES && idx[last] + LANES <= steps {
            // The lanes run along the last axis and share the others: the other axes' angle
            // once, the last axis' as one vector load, one complex product.
            for i in 0..n {
                let (mut co, mut si) = (T::of(1.0), T::default());
                for a in 0..last {
                    let [tc, ts] = self.table[self.offset[a] + idx[a] * n + i];
                    (co, si) = (co * tc - si * ts, si * tc + co * ts);
                }
                let at = i * steps + idx[last];
                let mut tc = Pack::splat(T::default());
                let mut ts = tc;
                tc.0.copy_from_slice(&self.last_cos[at..at + LANES]);
                ts.0.copy_from_slice(&self.last_sin[at..at + LANES]);
                let (co, si) = (Pack::splat(co), Pack::splat(si));
                cos[i] = co * tc - si * ts;
                sin[i] = si * tc + co * ts;
            }
        } else {
            let mut lane_grid = *grid;
            for lane in 0..valid {
                if lane > 0 {
                    lane_grid.advance(1);
                }
                let lane_idx = lane_grid.idx;
                for i in 0..n {
                    let [mut co, mut si] = self.table[self.offset[0] + lane_idx[0] * n + i];
                    for a in 1..slice.axes.len() {
                        let [tc, ts] = self.table[self.offset[a] + lane_idx[a] * n + i];
                        (co, si) = (co * tc - si * ts, si * tc + co * ts);
                    }
                    cos[i].0[lane] = co;
                    sin[i].0[lane] = si;
                }
            }
        }
    }
}

/// Computes the configurations of `tile` into `out` (quantity-major: quantity after quantity),
/// in parallel: on the instance of 4 links (the paper's arm) where the arm has 4, and on the one
/// in arrays of [`MAX_LINKS`] that reads the number of links at run time for any other. The
/// instance of exactly 4 knows n as a constant, so every loop over the links unrolls.
pub fn compute_tile<T: Scalar>(
    job: &Job,
    params: &Params<T>,
    tables: &Tables<T>,
    tile: Tile,
    out: &mut [T],
) {
    if params.n == 4 {
        compute_tile_n::<T, 4, true>(job, params, tables, tile, out)
    } else {
        compute_tile_n::<T, MAX_LINKS, false>(job, params, tables, tile, out)
    }
}

/// [`compute_tile`] in arrays of N ≥ n links; n = N, a constant, where `EXACT`.
fn compute_tile_n<T: Scalar, const N: usize, const EXACT: bool>(
    job: &Job,
    params: &Params<T>,
    tables: &Tables<T>,
    tile: Tile,
    out: &mut [T],
) {
    let slice = &job.slice;
    chunks(out, tile.len)
        .into_par_iter()
        .enumerate()
        .for_each(|(chunk, mut blocks)| {
            // In the closure, which rayon calls through a pointer: a captured n would be a load
            // there, not the constant N.
            let n = if EXACT { N } else { params.n };
            let first = chunk * CHUNK;
            let count = blocks[0].len();
            // The grid index of the pack's first configuration (C order).
            let mut grid = GridIndex::new(slice, tile.start + first as u64);
            let zero = Pack::splat(T::default());
            let (mut cos, mut sin) = ([zero; N], [zero; N]);
            let mut res = Results::zero();
            for base in (0..count).step_by(LANES) {
                let valid = LANES.min(count - base);
                tables.link_trig(slice, &grid, valid, &mut cos, &mut sin, n);
                grid.advance(valid);
                if EXACT {
                    evaluate_into::<T, N>(params, &cos, &sin, n, &mut res);
                } else {
                    evaluate_into_shared::<T, N>(params, &cos, &sin, n, &mut res);
                }
                for (q, &qty) in job.quantities.iter().enumerate() {
                    let v = res.get(qty);
                    blocks[q][base..base + valid].copy_from_slice(&v.0[..valid]);
                }
            }
        });
}

/// Every quantity of `job` at explicit configurations `q` (rad), quantity-major (for `drmap
/// eval`): on [`evaluate_any`], the one instance for every arm, as eval needs no map's speed.
pub fn evaluate_configs<T: Scalar>(job: &Job, configs: &[Vec<f64>]) -> Result<Vec<T>> {
    let params = Params::<T>::new(job)?;
    let len = configs.len();
    let nq = job.quantities.len();
    let mut out = vec![T::default(); nq * len];
    let zero = Pack::splat(T::default());
    for base in (0..len).step_by(LANES) {
        let (mut cos, mut sin) = ([zero; MAX_LINKS], [zero; MAX_LINKS]);
        for lane in 0..LANES {
            let q = &configs[(base + lane).min(len - 1)];
            let mut theta = 0.0;
            for i in 0..params.n {
                theta += q[i];
                cos[i].0[lane] = T::of(theta.cos());
                sin[i].0[lane] = T::of(theta.sin());
            }
        }
        let res = evaluate_any(&params, &cos, &sin);
        let valid = LANES.min(len - base);
        for (q, &qty) in job.quantities.iter().enumerate() {
            out[q * len + base..q * len + base + valid].copy_from_slice(&res.get(qty).0[..valid]);
        }
    }
    Ok(out)
}
