// drm.wgsl — the closed form of docs/closed-form.md: every requested index of one configuration per
// invocation. The twin of `eval_pack` and `link_step` in src/engine/cpu.rs: the same steps, in the same order,
// with the same names (`x_hand`, `x_link`, `y_link`, `s_link`, …); keep the two in sync. Two
// differences: this calls one step per link with a literal j where the twin loops over j (each
// compiler is fastest so), and this reads the trig tables in link pairs, skipping the factors
// that do not vary (the twin multiplies them all: the same values, but for the sign of a zero).
//
// Where the twin writes `a.mul_add(b, c)`, this writes `fma(a, b, c)`.
//
// One shader text, every arm and both precisions: src/engine/gpu/pipeline.rs compiles one module per
// number of links by swapping the `const N` line below, and builds the f64 variant by swapping
// the `alias real` line (the only line that names the float type). The rest of a job's shape
// (the number of axes, which links need what, what is requested, which angles vary along which
// // axis) comes in as pipeline-overridable constants (`override` below), one pipeline per shape.
// With N and AXES constants every loop has a fixed trip count; src/engine/gpu/unroll.rs unrolls
// each loop bounded by a literal or a `const` of this text before a driver sees it, so that every
// array index is a constant and drivers keep the whole evaluation in registers. Loops run over
// all N entries with a test (`if p < i`) rather than over a shorter range, for the same reason.
//
// Control flow is kept uniform: every branch but the stores depends on constants only, values
// are masked with `select`, and an invocation past the tile's end computes its neighbour's
// configuration without storing it rather than returning early. SIMD drivers (lavapipe) run a
// branch that may diverge under a lane mask and load buffer values lane by lane there.

alias real = f32;
const N: u32 = 4u;

const MAX_LINKS: u32 = 8u;
// Links of the longest spatial chain: the stride of `Params.slot_of`, shared with chain.wgsl.
const MAX_JOINTS: u32 = 12u;
const MAX_AXES: u32 = 3u;
const WORKGROUP_SIZE: u32 = 256u;
const PI: real = 3.141592653589793;

// The job's shape (`Shape` in src/engine/gpu/pipeline.rs): the number of slice axes (1…3), the needs of
// `Needs` in src/engine/mod.rs and the requested quantities of each kind, bit j−1 for link j
// (drmsi: bit 0).
override AXES: u32;
override NEEDS_Y_DYN: u32;
override NEEDS_Y_KIN: u32;
override NEEDS_MANIP: u32;
override NEEDS_DYNMANIP: u32;
override REQUESTED_DRMM: u32;
override REQUESTED_RMM: u32;
override REQUESTED_DRMSI: u32;
override REQUESTED_MANIP: u32;
override REQUESTED_DYNMANIP: u32;
override REQUESTED_REACH: u32;
// Bit a · MAX_LINKS + i: θᵢ₊₁ varies along axis a. Where it does not, its factor from that axis
// is constant: (1, 0) along axes 1, 2, and sample 0's along axis 0 (which holds the constant Cᵢ).
override DEPENDS: u32;

fn depends(a: u32, i: u32) -> bool {
    return ((DEPENDS >> (a * MAX_LINKS + i)) & 1u) == 1u;
}

// Output kinds: the order of `Kind::ALL` in src/engine/mod.rs.
const KIND_DRMM: u32 = 0u;
const KIND_RMM: u32 = 1u;
const KIND_DRMSI: u32 = 2u;
const KIND_MANIP: u32 = 3u;
const KIND_DYNMANIP: u32 = 4u;
const KIND_REACH: u32 = 5u;

// The integer constants of a job, shared with chain.wgsl. Twin of `GpuParams` in src/engine/gpu/layout.rs (keep in sync). A
// storage buffer like the others: software drivers (lavapipe) recompile a shader on the values of
// a uniform buffer, and with N constant there is nothing left for them to specialise.
struct Params {
    // Samples along each axis.
    dims: vec4<u32>,
    // ⌊(2³² − 1) / dims⌋, for `divide`.
    reciprocal: vec4<u32>,
    // Where each axis' block starts in `trig`.
    offset: vec4<u32>,
    // The output slot of each requested (kind, link) (the others are never read): entry
    // k = kind · MAX_JOINTS + link − 1 at [k / 4][k % 4] (drmsi at link 1's place).
    slot_of: array<vec4<u32>, 18>,
    // 0x7fc00000, a quiet NaN's bits: read at run time (WGSL has no NaN constant).
    nan_bits: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// Where the tile lies. Twin of `GpuTile` in src/engine/gpu/layout.rs (keep in sync).
struct Tile {
    // Grid index along each axis of the tile's first configuration.
    start: vec4<u32>,
    // Configurations in this tile.
    len: u32,
    // Workgroups along x: the dispatch is folded into 2-D.
    groups_x: u32,
    pad0: u32,
    pad1: u32,
}

// The real constants of a job, in the kernel's precision (a storage buffer, so that one layout
// serves f32 and f64). Twin of `GpuReals` in src/engine/gpu/layout.rs (keep in sync).
struct Reals {
    // lᵢ.
    length: array<real, MAX_LINKS>,
    // m_l com_l + W_{l+1} l_l, W_{l+1} the mass of links l+1…n (step 2 of `evaluate`).
    arm: array<real, MAX_LINKS>,
    // W_{l+1} l_l² + m_l com_l² + I_l.
    own: array<real, MAX_LINKS>,
    // DRMSI weights aⱼ.
    weight: array<real, MAX_LINKS>,
    // DRMSI singular-value scale s.
    scale: real,
    // 64 ε of the precision: `singular_tol` in cpu.rs.
    tol: real,
    // Unit direction (y, z) of `reach_j(u)`.
    reach_dir: array<real, 2>,
}

// Constant for a whole job.
@group(0) @binding(0) var<storage, read> p: Params;
@group(0) @binding(1) var<storage, read> reals: Reals;
@group(0) @binding(4) var<storage, read> tile: Tile;
// Per-axis (cos, sin) tables, links in pairs: (cos, sin) of links 2m + 1 and 2m + 2 of sample k of
// axis a at [offset[a] + k · PAIRS + m] (`PairedTrig` in src/engine/gpu/layout.rs).
@group(0) @binding(2) var<storage, read> trig: array<vec4<real>>;
// Quantity-major results: quantity q of configuration c at [q * tile_len + c].
@group(0) @binding(3) var<storage, read_write> values: array<real>;

// Link pairs in a row of the trig tables.
const PAIRS: u32 = (N + 1u) / 2u;

// One n-vector.
alias Vector = array<real, N>;
// Joint origins o₁ … oₙ₊₁ along one coordinate.
alias Points = array<real, N + 1u>;
// Two n-vectors: the rows of a 2×n Jacobian, or the columns of an n×2 matrix.
alias Pair = array<Vector, 2>;
// n×n.
alias Matrix = array<Vector, N>;

// This invocation's configuration: its index in the tile.
var<private> config: u32;
// Whether that is this invocation's own (false past the tile's end: nothing is stored).
var<private> live: bool;
// The tile's length, read once: a buffer read inside a branch is made lane by lane by SIMD
// drivers.
var<private> tile_len: u32;
// A quiet NaN, read once.
var<private> nan_value: real;

// Whether (kind, link) is requested: a constant wherever kind and link are.
fn requested(kind: u32, link: u32) -> bool {
    let bits = select(0u, REQUESTED_DRMM, kind == KIND_DRMM)
        | select(0u, REQUESTED_RMM, kind == KIND_RMM)
        | select(0u, REQUESTED_DRMSI, kind == KIND_DRMSI)
        | select(0u, REQUESTED_MANIP, kind == KIND_MANIP)
        | select(0u, REQUESTED_DYNMANIP, kind == KIND_DYNMANIP)
        | select(0u, REQUESTED_REACH, kind == KIND_REACH);
    return ((bits >> (link - 1u)) & 1u) == 1u;
}

// Writes the value of (kind, link) to its output slot, if it was requested (`Results` and
// `Results::get` in cpu.rs; written at once, so that no array is indexed at run time). Called
// with literal kinds and links: what is not requested, and its value, compiles away.
fn emit(kind: u32, link: u32, v: real) {
    if requested(kind, link) {
        let k = kind * MAX_JOINTS + link - 1u;
        let at = p.slot_of[k / 4u][k % 4u] * tile_len + config;
        if live {
            values[at] = v;
        }
    }
}

// Orthonormal basis (u1, u2) of span(a, b), ‖b̂‖ and ‖b‖ (`Basis` in cpu.rs).
struct Basis {
    u1: Vector,
    u2: Vector,
    resid: real,
    norm: real,
}

// What every link's step reads besides the factor L of M: the arm's geometry, L's inverse
// diagonal and the hand's bases (`Shared` in cpu.rs).
struct Shared {
    oy: Points,
    oz: Points,
    inv_diag: Vector,
    x_hand: Pair,
    hand: Basis,
    kin: Basis,
}

// The high 32 bits of the 64-bit product a·b, from 16-bit halves (WGSL has no 64-bit integers).
fn mul_hi(a: u32, b: u32) -> u32 {
    let a_lo = a & 0xffffu;
    let a_hi = a >> 16u;
    let b_lo = b & 0xffffu;
    let b_hi = b >> 16u;
    let lo_lo = a_lo * b_lo;
    let hi_lo = a_hi * b_lo;
    let lo_hi = a_lo * b_hi;
    let hi_hi = a_hi * b_hi;
    let cross = (lo_lo >> 16u) + (hi_lo & 0xffffu) + lo_hi;
    return hi_hi + (hi_lo >> 16u) + (cross >> 16u);
}

// (⌊c / d⌋, c mod d) from m = ⌊(2³² − 1) / d⌋, exact for every c (`divide` in
// src/engine/gpu/layout.rs, which proves and tests it): SIMD drivers divide integers lane by lane.
fn divide(c: u32, d: u32, m: u32) -> vec2<u32> {
    var q = mul_hi(c, m);
    var r = c - q * d;
    let over = r >= d;
    q = select(q, q + 1u, over);
    r = select(r, r - d, over);
    return vec2(q, r);
}

// NaN where a ≤ b, x elsewhere (`Pack::nan_where_le`).
fn nan_where_le(x: real, a: real, b: real) -> real {
    return select(x, nan_value, a <= b);
}

fn dot(a: Vector, b: Vector) -> real {
    var s = a[0] * b[0];
    for (var i = 1u; i < N; i++) {
        s = fma(a[i], b[i], s);
    }
    return s;
}

// a − k b.
fn axpy(a: Vector, k: real, b: Vector) -> Vector {
    var out = a;
    for (var i = 0u; i < N; i++) {
        out[i] = fma(-k, b[i], a[i]);
    }
    return out;
}

// The product of the first `rank` singular values of the 2×n matrix whose rows are a and b:
// docs/closed-form.md#products-of-singular-values. Rank 2: σ₁σ₂ = ‖a‖·‖b − proj_a b‖; rank 1: σ₁ = √λ_max(S).
fn sigma_product(a: Vector, b: Vector, rank: u32) -> real {
    switch rank {
        case 0u: {
            return 0.0;
        }
        case 1u: {
            let s00 = dot(a, a);
            let s01 = dot(a, b);
            let s11 = dot(b, b);
            let half: real = 0.5;
            let mean = half * (s00 + s11);
            let diff = half * (s00 - s11);
            return sqrt(mean + sqrt(diff * diff + s01 * s01));
        }
        default: {
            let n0 = dot(a, a);
            let r = axpy(b, dot(a, b) / n0, a);
            return sqrt(n0 * dot(r, r));
        }
    }
}

// The rows (y, z) of the 2×n Jacobian Jⱼ of link j's tip: column i < j is
// (−(p − oᵢ)_z, (p − oᵢ)_y), columns i ≥ j are zero.
fn tip_jacobian(oy: Points, oz: Points, j: u32) -> Pair {
    var jac: Pair;
    for (var i = 0u; i < N; i++) {
        if i < j {
            jac[0][i] = -(oz[j] - oz[i]);
            jac[1][i] = oy[j] - oy[i];
        }
    }
    return jac;
}

// Solves M x = v with the Cholesky factor L (lower) and its inverse diagonal.
fn solve(l: ptr<function, Matrix>, inv_diag: Vector, v: Vector) -> Vector {
    var y = v;
    for (var i = 0u; i < N; i++) {
        var s = v[i];
        for (var q = 0u; q < N; q++) {
            if q < i {
                s = fma(-(*l)[i][q], y[q], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    for (var k = 0u; k < N; k++) {
        let i = N - 1u - k;
        var s = y[i];
        for (var q = 0u; q < N; q++) {
            if q > i {
                s = fma(-(*l)[q][i], y[q], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    return y;
}

// Orthonormal basis (u₁, u₂) of span(a, b) by Gram–Schmidt, with ‖b̂‖ and ‖b‖: where ‖b̂‖ is
// tiny against ‖b‖, b is (numerically) parallel to a and the basis is undefined.
fn gram_schmidt(a: Vector, b: Vector) -> Basis {
    let one: real = 1.0;
    let inv_a = one / sqrt(dot(a, a));
    var u1 = a;
    for (var i = 0u; i < N; i++) {
        u1[i] = a[i] * inv_a;
    }
    let b_hat = axpy(b, dot(u1, b), u1);
    let norm_b_hat = sqrt(dot(b_hat, b_hat));
    let inv_b = one / norm_b_hat;
    var u2 = b_hat;
    for (var i = 0u; i < N; i++) {
        u2[i] = b_hat[i] * inv_b;
    }
    return Basis(u1, u2, norm_b_hat, sqrt(dot(b, b)));
}

// x − U Uᵀ x: removes span(u₁, u₂) from x.
fn project_out(x: Vector, u1: Vector, u2: Vector) -> Vector {
    let x1 = axpy(x, dot(u1, x), u1);
    return axpy(x1, dot(u2, x1), u2);
}

// Every requested index of link j (1 ≤ j ≤ N), emitted, and its DRMSI term added to `drmsi`:
// the twin of `link_step` in cpu.rs. It is called with each j as a literal, so that its arrays
// are indexed by constants (the twin calls it in a loop over j, which its compiler unrolls).
fn link_step(j: u32, l: ptr<function, Matrix>, sh: ptr<function, Shared>, drmsi: ptr<function, real>) {
    let bit = 1u << (j - 1u);
    let j_link = tip_jacobian((*sh).oy, (*sh).oz, j);
    let full_rank = min(2u, j);
    if (NEEDS_MANIP & bit) != 0u {
        emit(KIND_MANIP, j, sigma_product(j_link[0], j_link[1], full_rank));
    }
    let dyn_needed = (NEEDS_DYNMANIP & bit) != 0u || (j < N && (NEEDS_Y_DYN & bit) != 0u);
    let kin_needed = j < N && (NEEDS_Y_KIN & bit) != 0u;
    if !dyn_needed && !kin_needed {
        return;
    }
    // 5. Xⱼ = M⁻¹Jⱼᵀ; Yⱼ = Xⱼ − U Uᵀ Xⱼ; Λⱼ Λⱼᵀ = Yⱼᵀ Yⱼ = Sⱼ (paper Eq. 15, docs/closed-form.md#the-idea).
    var x_link: Pair;
    if j == N {
        x_link = (*sh).x_hand;
    } else if dyn_needed {
        x_link = Pair(
            solve(l, (*sh).inv_diag, j_link[0]),
            solve(l, (*sh).inv_diag, j_link[1]),
        );
    }
    if (NEEDS_DYNMANIP & bit) != 0u {
        emit(KIND_DYNMANIP, j, sigma_product(x_link[0], x_link[1], full_rank));
    }
    if j == N {
        return;
    }
    // The generic rank rⱼ of Λⱼ, min(2, j, n − j, n − 2) (`generic_rank` in src/indices.rs).
    let rank = min(min(2u, j), min(N - j, N - 2u));
    let tol = reals.tol;
    if (NEEDS_Y_DYN & bit) != 0u {
        let u1 = (*sh).hand.u1;
        let u2 = (*sh).hand.u2;
        let resid = (*sh).hand.resid;
        let norm = (*sh).hand.norm;
        let y_link = Pair(project_out(x_link[0], u1, u2), project_out(x_link[1], u1, u2));
        // DRMM (paper Eq. 23): σ₁⋯σ_r of Λⱼ.
        let w = sigma_product(y_link[0], y_link[1], rank);
        emit(KIND_DRMM, j, nan_where_le(w, resid, tol * norm));
        // s_link = Sⱼ, for reach_j(u) = √(uᵀ Sⱼ u).
        let s_link = array<real, 3>(
            dot(y_link[0], y_link[0]),
            dot(y_link[0], y_link[1]),
            dot(y_link[1], y_link[1]),
        );
        let uy = reals.reach_dir[0];
        let uz = reals.reach_dir[1];
        let two: real = 2.0;
        // Without a null space (n = 2) Λⱼ = 0 exactly; the projection leaves only rounding.
        var reach: real = 0.0;
        if rank != 0u {
            reach = sqrt(uy * uy * s_link[0] + two * uy * uz * s_link[1] + uz * uz * s_link[2]);
        }
        emit(KIND_REACH, j, nan_where_le(reach, resid, tol * norm));
        // DRMSI (paper Eq. 24): Vⱼ = π s² σ₁σ₂ (r = 2) or 2 s σ₁ (r = 1).
        let s = reals.scale;
        var volume: real = 0.0;
        if rank == 2u {
            volume = PI * s * s * w;
        } else if rank == 1u {
            volume = two * s * w;
        }
        *drmsi = *drmsi + reals.weight[j - 1u] * volume;
    }
    if (NEEDS_Y_KIN & bit) != 0u {
        // The kinematic twin (M = I): Yᵏⱼ = Jⱼᵀ − K Kᵀ Jⱼᵀ.
        let k1 = (*sh).kin.u1;
        let k2 = (*sh).kin.u2;
        let y_kin = Pair(project_out(j_link[0], k1, k2), project_out(j_link[1], k1, k2));
        let rmm = sigma_product(y_kin[0], y_kin[1], rank);
        emit(KIND_RMM, j, nan_where_le(rmm, (*sh).kin.resid, tol * (*sh).kin.norm));
    }
}

// Every requested index of one configuration, from the cos and sin of the absolute link angles
// θᵢ, emitted to the output slots. The twin of `eval_pack` in src/engine/cpu.rs.
fn evaluate(cos: Vector, sin: Vector) {
    var sh: Shared;

    // 1. Joint origins oᵢ (docs/conventions.md#planar-arms) and link directions eᵢ = (−sin θᵢ, cos θᵢ).
    for (var i = 0u; i < N; i++) {
        sh.oy[i + 1u] = fma(reals.length[i], -sin[i], sh.oy[i]);
        sh.oz[i + 1u] = fma(reals.length[i], cos[i], sh.oz[i]);
    }

    // 2. Inertia matrix M_kl = Σ_{i ≥ max(k,l)} mᵢ (cᵢ − o_k)·(cᵢ − o_l) + Iᵢ (docs/conventions.md#planar-arms), upper
    // triangle, from the composite bodies of links l…n (the planar composite-rigid-body
    // recursion): with W_l = Σ_{i≥l} mᵢ, E_l = Σ_{i≥l} mᵢ (cᵢ − o_l) and D_l = M_ll,
    //   E_l = E_{l+1} + (m_l com_l + W_{l+1} l_l) e_l,
    //   D_l = D_{l+1} + 2 l_l e_l·E_{l+1} + W_{l+1} l_l² + m_l com_l² + I_l,
    //   M_kl = D_l + (o_l − o_k)·E_l  (k < l).
    // The per-link constants `arm` and `own` (the e_l coefficient and the constant term) come
    // from `Reals`, computed once per job.
    var m: Matrix;
    var ey_sum: real = 0.0;
    var ez_sum: real = 0.0;
    var d_sum: real = 0.0;
    for (var k = 0u; k < N; k++) {
        let i = N - 1u - k;
        let ey = -sin[i];
        let ez = cos[i];
        let along = fma(ey, ey_sum, ez * ez_sum);
        let twice_len = 2.0 * reals.length[i];
        d_sum = fma(twice_len, along, d_sum + reals.own[i]);
        let arm = reals.arm[i];
        ey_sum = fma(arm, ey, ey_sum);
        ez_sum = fma(arm, ez, ez_sum);
        m[i][i] = d_sum;
        for (var r = 0u; r < N; r++) {
            if r < i {
                m[r][i] = fma(sh.oy[i] - sh.oy[r], ey_sum, fma(sh.oz[i] - sh.oz[r], ez_sum, d_sum));
            }
        }
    }

    // 3. Cholesky factor M = L Lᵀ (never invert M).
    let one: real = 1.0;
    var l: Matrix;
    for (var j = 0u; j < N; j++) {
        var d = m[j][j];
        for (var q = 0u; q < N; q++) {
            if q < j {
                d = fma(-l[j][q], l[j][q], d);
            }
        }
        let ljj = sqrt(d);
        l[j][j] = ljj;
        sh.inv_diag[j] = one / ljj;
        for (var i = 0u; i < N; i++) {
            if i > j {
                var s = m[j][i];
                for (var q = 0u; q < N; q++) {
                    if q < j {
                        s = fma(-l[i][q], l[j][q], s);
                    }
                }
                l[i][j] = s * sh.inv_diag[j];
            }
        }
    }

    // 4. The hand: Xₙ = M⁻¹Jₙᵀ and an orthonormal basis U of its span (the row space of Jₙ M⁻¹).
    let j_hand = tip_jacobian(sh.oy, sh.oz, N);
    let reconfig = NEEDS_Y_DYN != 0u;
    if reconfig || ((NEEDS_DYNMANIP >> (N - 1u)) & 1u) == 1u {
        sh.x_hand = Pair(solve(&l, sh.inv_diag, j_hand[0]), solve(&l, sh.inv_diag, j_hand[1]));
    }
    let none = Basis(Vector(), Vector(), one, 0.0);
    sh.hand = none;
    if reconfig {
        sh.hand = gram_schmidt(sh.x_hand[0], sh.x_hand[1]);
    }
    sh.kin = none;
    if NEEDS_Y_KIN != 0u {
        sh.kin = gram_schmidt(j_hand[0], j_hand[1]);
    }

    var drmsi: real = 0.0;
    // Every link, each j a literal (links beyond N are not there).
    link_step(1u, &l, &sh, &drmsi);
    if N >= 2u {
        link_step(2u, &l, &sh, &drmsi);
    }
    if N >= 3u {
        link_step(3u, &l, &sh, &drmsi);
    }
    if N >= 4u {
        link_step(4u, &l, &sh, &drmsi);
    }
    if N >= 5u {
        link_step(5u, &l, &sh, &drmsi);
    }
    if N >= 6u {
        link_step(6u, &l, &sh, &drmsi);
    }
    if N >= 7u {
        link_step(7u, &l, &sh, &drmsi);
    }
    if N >= 8u {
        link_step(8u, &l, &sh, &drmsi);
    }
    emit(KIND_DRMSI, 1u, nan_where_le(drmsi, sh.hand.resid, reals.tol * sh.hand.norm));
}

// One invocation per configuration: c = its index in the tile (`compute_tile` in cpu.rs).
@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    tile_len = tile.len;
    let own = gid.y * (tile.groups_x * WORKGROUP_SIZE) + gid.x;
    live = own < tile_len;
    let c = min(own, tile_len - 1u);
    nan_value = real(bitcast<f32>(p.nan_bits));
    // The grid index of each axis of flat index (tile start + c), unravelled in C order: the
    // tile's start (unravelled on the CPU, in 64 bits) plus c, added digit by digit with carry,
    // so maps of more than 2³² configurations need no 64-bit integers here.
    // The first axis needs no division: tile start + c lies inside the grid.
    var idx: array<u32, MAX_AXES>;
    var rest = c;
    var carry = 0u;
    for (var k = 1u; k < AXES; k++) {
        let a = AXES - k;
        let d = p.dims[a];
        let qr = divide(rest, d, p.reciprocal[a]);
        let sum = tile.start[a] + qr.y + carry;
        carry = select(0u, 1u, sum >= d);
        idx[a] = sum - carry * d;
        rest = qr.x;
    }
    idx[0] = tile.start[0] + rest + carry;
    // (cos θᵢ, sin θᵢ): the complex product over the axes of the tables' entries, of the factors
    // that vary (a load at an index that differs between invocations is a gather on SIMD
    // drivers), two links at a time (i, i + 1: a pair of the tables).
    var cos: Vector;
    var sin: Vector;
    for (var m = 0u; m < PAIRS; m++) {
        let i = 2u * m;
        // Whether the pair holds a second link (the last pair of an odd arm does not).
        let second = i + 1u < N;
        // Axis 0's block starts the table; where neither angle varies along it, sample 0 holds
        // the constant factor.
        var t0 = trig[m];
        if depends(0u, i) || (second && depends(0u, i + 1u)) {
            t0 = trig[idx[0] * PAIRS + m];
        }
        var co = t0.xz;
        var si = t0.yw;
        for (var a = 1u; a < AXES; a++) {
            let first_varies = depends(a, i);
            let second_varies = second && depends(a, i + 1u);
            if first_varies || second_varies {
                let t = trig[p.offset[a] + idx[a] * PAIRS + m];
                let tc = t.xz;
                let ts = t.yw;
                let co_next = co * tc - si * ts;
                let si_next = si * tc + co * ts;
                // A factor that does not vary is (1, 0): the product keeps that link's value.
                co = select(co, co_next, vec2(first_varies, second_varies));
                si = select(si, si_next, vec2(first_varies, second_varies));
            }
        }
        cos[i] = co.x;
        sin[i] = si.x;
        if second {
            cos[i + 1u] = co.y;
            sin[i + 1u] = si.y;
        }
    }
    config = c;
    evaluate(cos, sin);
}
