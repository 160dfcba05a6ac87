//! What both CPU twins need, written once: the twin of `shaders/common.wgsl` (`dot`, `axpy`,
//! `cholesky`, `solve`; [`Results`] and the stores of each twin's tile loop, which the shaders'
//! `emit` does), the singular tolerance both shaders read from their constants, and the tile's
//! split into chunks for rayon.
#![allow(clippy::needless_range_loop)] // index loops keep the code comparable to the shaders

use super::lanes::{Real, Scalar};

use crate::indices::{Kind, Measure, Quantity};

/// Configurations a worker takes at a time (a multiple of every pack's width).
pub const CHUNK: usize = 1024;

/// Relative threshold of the Gram–Schmidt steps under which the hand is singular and the
/// reconfiguration indices are NaN: 64 ε of the precision (both shaders read it from their
/// constants, `tol`). In the planar twin it bounds ‖x̂₂‖/‖x₂‖; in the spatial one, a column of
/// Jₙᵀ that keeps no more than this share of the largest column's norm adds no direction.
pub fn singular_tol<S: Scalar>() -> S {
    S::of(64.0 * S::EPSILON)
}

/// The constant x.
#[inline(always)]
pub fn c<L: Real>(x: L::Scalar) -> L {
    L::splat(x)
}

/// 0.
#[inline(always)]
pub fn zero<L: Real>() -> L {
    L::splat(L::Scalar::default())
}

/// a · b over the first n entries. This loop and the others of the vector helpers run to N
/// with a test of n (as the shaders' loops do), not to n: a bound that is a constant in the
/// helper itself is unrolled before the helper is inlined, where n becomes one only in the
/// tile loop. The Panda's position map (f32, q2 × q4 128²) ran 45.4M instructions in the
/// spatial kernel with the loops to n, 39.6M with these.
#[inline(always)]
pub fn dot<L: Real, const N: usize>(a: &[L; N], b: &[L; N], n: usize) -> L {
    let mut s = a[0] * b[0];
    for i in 1..N {
        if i < n {
            s = a[i].mul_add(b[i], s);
        }
    }
    s
}

/// y − α x over the first n entries (y beyond them).
#[inline(always)]
pub fn axpy<L: Real, const N: usize>(y: &[L; N], alpha: L, x: &[L; N], n: usize) -> [L; N] {
    let mut out = *y;
    for i in 0..N {
        if i < n {
            out[i] = (-alpha).mul_add(x[i], y[i]);
        }
    }
    out
}

/// The Cholesky factor L (lower) of a symmetric positive definite n×n M into `l`, the inverses
/// of its diagonal into `inv_diag` (neither is copied; `l`'s upper triangle is never written and
/// must be zero, its lower one may hold a previous factor); M is read in its
/// upper triangle (the planar twin fills no other). The loops run over all n entries with a
/// test rather than over shorter ranges, so that where n is a constant they unroll fully into
/// straight-line code whose independent chains the CPU overlaps (the shader's loops have the
/// same form for its unroller).
#[inline(always)]
pub fn cholesky<L: Real, const N: usize>(
    m: &[[L; N]; N],
    l: &mut [[L; N]; N],
    inv_diag: &mut [L; N],
    n: usize,
) {
    let one = c::<L>(L::Scalar::of(1.0));
    for j in 0..n {
        let mut d = m[j][j];
        for q in 0..n {
            if q < j {
                d = (-l[j][q]).mul_add(l[j][q], d);
            }
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        inv_diag[j] = one / ljj;
        for i in 0..n {
            if i > j {
                let mut s = m[j][i];
                for q in 0..n {
                    if q < j {
                        s = (-l[i][q]).mul_add(l[j][q], s);
                    }
                }
                l[i][j] = s * inv_diag[j];
            }
        }
    }
}

/// Solves M x = v with M's Cholesky factor L and its inverse diagonal: two triangular solves, M
/// never inverted.
#[inline(always)]
pub fn solve<L: Real, const N: usize>(
    l: &[[L; N]; N],
    inv_diag: &[L; N],
    v: &[L; N],
    n: usize,
) -> [L; N] {
    let mut y = *v;
    for i in 0..n {
        let mut s = v[i];
        for q in 0..n {
            if q < i {
                s = (-l[i][q]).mul_add(y[q], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    for k in 0..n {
        let i = n - 1 - k;
        let mut s = y[i];
        for q in 0..n {
            if q > i {
                s = (-l[q][i]).mul_add(y[q], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    y
}

/// The square of [`crate::indices::INVCOND_FLOOR`], the reference's rule for a NaN invcond: the
/// twins and the shaders (`INVCOND_FLOOR2` there) compare squared norms.
pub const INVCOND_FLOOR2: f64 = crate::indices::INVCOND_FLOOR * crate::indices::INVCOND_FLOOR;

/// The row of a product kind's family in [`Results`]' `minsv` and `invcond`: drmm, rmm, manip,
/// dynmanip.
#[inline(always)]
pub fn family(kind: Kind) -> usize {
    match kind.family() {
        Kind::Drmm => 0,
        Kind::Rmm => 1,
        Kind::Manip => 2,
        _ => 3,
    }
}

/// Every index at one set of configurations (unrequested entries stay 0), by link − 1, for arms
/// of up to `LINKS` links: what the shaders' `emit` stores.
#[derive(Debug, Clone, Copy)]
pub struct Results<L, const LINKS: usize> {
    /// `drmm_j`.
    pub drmm: [L; LINKS],
    /// `rmm_j`.
    pub rmm: [L; LINKS],
    /// `reach_j(u)`.
    pub reach: [L; LINKS],
    /// `manip_j` (n: the hand's task).
    pub manip: [L; LINKS],
    /// `dynmanip_j`.
    pub dynmanip: [L; LINKS],
    /// `drmsi`.
    pub drmsi: L,
    /// `drmm_minsv_j`, `rmm_minsv_j`, `manip_minsv_j`, `dynmanip_minsv_j` (by [`family`]).
    pub minsv: [[L; LINKS]; 4],
    /// The `…_invcond_j`.
    pub invcond: [[L; LINKS]; 4],
}

impl<L: Real, const LINKS: usize> Results<L, LINKS> {
    /// Every entry 0.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = zero::<L>();
        Results {
            drmm: [z; LINKS],
            rmm: [z; LINKS],
            reach: [z; LINKS],
            manip: [z; LINKS],
            dynmanip: [z; LINKS],
            drmsi: z,
            minsv: [[z; LINKS]; 4],
            invcond: [[z; LINKS]; 4],
        }
    }
}

impl<L: Copy, const LINKS: usize> Results<L, LINKS> {
    /// The value of one quantity.
    #[inline(always)]
    pub fn get(&self, q: Quantity) -> L {
        let j = q.link.saturating_sub(1);
        match q.kind {
            Kind::Drmm => self.drmm[j],
            Kind::Rmm => self.rmm[j],
            Kind::Reach => self.reach[j],
            Kind::Manip => self.manip[j],
            Kind::Dynmanip => self.dynmanip[j],
            Kind::Drmsi => self.drmsi,
            k => match k.measure() {
                Measure::Minsv => self.minsv[family(k)][j],
                _ => self.invcond[family(k)][j],
            },
        }
    }

    /// Stores σ_min and σ_min/σ_max of `product`'s family for link jj + 1.
    #[inline(always)]
    pub fn put_spread(&mut self, product: Kind, jj: usize, (low, ratio): (L, L)) {
        self.minsv[family(product)][jj] = low;
        self.invcond[family(product)][jj] = ratio;
    }
}

/// A tile's results (`planes`: one plane of `tile_len` values per quantity, one after another)
/// cut into the work items of rayon: per [`CHUNK`] of configurations, that part of every plane.
pub fn chunks<T>(planes: &mut [T], tile_len: usize) -> Vec<Vec<&mut [T]>> {
    let mut per_chunk: Vec<Vec<&mut [T]>> =
        (0..tile_len.div_ceil(CHUNK)).map(|_| Vec::new()).collect();
    for plane in planes.chunks_mut(tile_len) {
        for (k, part) in plane.chunks_mut(CHUNK).enumerate() {
            per_chunk[k].push(part);
        }
    }
    per_chunk
}
