// planar.wgsl — the closed form of docs/closed-form.md: every requested index of one
// configuration per invocation, for a planar arm. The twin of `evaluate` and `link_step` in
// src/engine/cpu/planar.rs: the same steps, in the same order, with the same names (`x_hand`,
// `x_link`, `y_link`, `s_link`, …); keep the two in sync. Two differences: this calls one step
// per link with a literal j where the twin loops over j (each compiler is fastest so), and this
// reads the trig tables in link pairs, skipping the factors that do not vary (the twin
// multiplies them all: the same values, but for the sign of a zero).
//
// What this shader shares with shaders/spatial.wgsl (the job's integer constants, the tile, the
// output slots and `emit`, `divide`, `dot`, `axpy`, `cholesky`, `solve`, the `alias real` line)
// is in shaders/common.wgsl, which src/engine/gpu/pipeline.rs puts before this text. Where the
// twin writes `a.mul_add(b, c)`, this writes `fma(a, b, c)`.
//
// One shader text, every arm and both precisions: src/engine/gpu/pipeline.rs compiles one module
// per number of links by swapping the `const N` line below, and builds the f64 variant by
// swapping common.wgsl's `alias real` line (the only line that names the float type). The rest
// of a job's shape (the number of axes, which links need what, what is requested, which angles
// vary along which axis) comes in as pipeline-overridable constants (`override` below and in
// common.wgsl), one pipeline per shape. With N and AXES constants every loop has a fixed trip
// count; src/engine/gpu/unroll.rs unrolls each loop bounded by a literal or a `const` of this
// text before a driver sees it, so that every array index is a constant and drivers keep the
// whole evaluation in registers. Loops run over all N entries with a test (`if p < i`) rather
// than over a shorter range, for the same reason.
//
// Control flow is kept uniform: every branch but the stores depends on constants only, values
// are masked with `select`, and an invocation past the tile's end computes its neighbour's
// configuration without storing it rather than returning early. SIMD drivers (lavapipe) run a
// branch that may diverge under a lane mask and load buffer values lane by lane there.

const N: u32 = 4u;

const MAX_LINKS: u32 = 8u;
const PI: real = 3.141592653589793;

// Bit a · MAX_LINKS + i: θᵢ₊₁ varies along axis a. Where it does not, its factor from that axis
// is constant: (1, 0) along axes 1, 2, and sample 0's along axis 0 (which holds the constant Cᵢ).
override DEPENDS: u32;

fn depends(a: u32, i: u32) -> bool {
    return ((DEPENDS >> (a * MAX_LINKS + i)) & 1u) == 1u;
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
    // 64 ε of the precision: `singular_tol` in src/engine/cpu/common.rs.
    tol: real,
    // Unit direction (y, z) of `reach_j(u)`.
    reach_dir: array<real, 2>,
}

@group(0) @binding(1) var<storage, read> reals: Reals;
// Per-axis (cos, sin) tables, links in pairs: (cos, sin) of links 2m + 1 and 2m + 2 of sample k of
// axis a at [offset[a] + k · PAIRS + m] (`PairedTrig` in src/engine/gpu/layout.rs).
@group(0) @binding(2) var<storage, read> trig: array<vec4<real>>;
// Link pairs in a row of the trig tables.
const PAIRS: u32 = (N + 1u) / 2u;

// Joint origins o₁ … oₙ₊₁ along one coordinate.
alias Points = array<real, N + 1u>;
// Two n-vectors: the rows of a 2×n Jacobian, or the columns of an n×2 matrix.
alias Pair = array<Vector, 2>;
// Orthonormal basis (u1, u2) of span(a, b), ‖b̂‖ and ‖b‖ (`Basis` in src/engine/cpu/planar.rs).
struct Basis {
    u1: Vector,
    u2: Vector,
    resid: real,
    norm: real,
}

// What every link's step reads besides the factor L of M: the arm's geometry, L's inverse
// diagonal and the hand's bases (`Shared` in src/engine/cpu/planar.rs).
struct Shared {
    oy: Points,
    oz: Points,
    inv_diag: Vector,
    x_hand: Pair,
    hand: Basis,
    kin: Basis,
}

// NaN where a ≤ b, x elsewhere (`Pack::nan_where_le`).
fn nan_where_le(x: real, a: real, b: real) -> real {
    return select(x, nan_value, a <= b);
}

// The product of the first `rank` singular values of the 2×n matrix whose rows are a and b:
// docs/closed-form.md#products-of-singular-values. Rank 2: σ₁σ₂ = ‖a‖·‖b − proj_a b‖; rank 1: σ₁ = √λ_max(S).
fn sigma_product(a: Vector, b: Vector, rank: u32) -> real {
    switch rank {
        case 0u: {
            return 0.0;
        }
        case 1u: {
            return sqrt(lambda_max(a, b));
        }
        default: {
            let n0 = dot(a, a);
            let r = axpy(b, dot(a, b) / n0, a);
            return sqrt(n0 * dot(r, r));
        }
    }
}

// σ_min and σ_min/σ_max of the `rank` largest singular values of the 2×n matrix with rows a
// and b, given their product w, and λ_max = σ_max²: the twin of `sigma_spread` in
// src/engine/cpu/planar.rs.
fn sigma_spread(a: Vector, b: Vector, rank: u32, w: real) -> vec3<real> {
    if rank < 2u {
        return vec3<real>(w, 1.0, w * w);
    }
    let largest = lambda_max(a, b);
    return vec3<real>(w / sqrt(largest), w / largest, largest);
}

// The larger eigenvalue of S = [a·a a·b; a·b b·b], σ_max² of the 2×n matrix with rows a and b
// (twin of `lambda_max`).
fn lambda_max(a: Vector, b: Vector) -> real {
    let s00 = dot(a, a);
    let s01 = dot(a, b);
    let s11 = dot(b, b);
    let half: real = 0.5;
    let mean = half * (s00 + s11);
    let diff = half * (s00 - s11);
    return mean + sqrt(diff * diff + s01 * s01);
}

// Emits σ_min and σ_min/σ_max of the projected rows y (`spread` of them) as the kinds `minsv`
// and `invcond` of link j, each only if requested: NaN where the hand's basis is singular
// (resid ≤ limit), and the ratio NaN also where σ_max² ≤ INVCOND_FLOOR2 of ‖x‖²_F, x the rows
// before the projection (`projected_spread` in src/engine/cpu/planar.rs).
fn projected_spread(minsv: u32, invcond: u32, j: u32, spread: vec3<real>, x: Pair, resid: real, limit: real) {
    let floor = INVCOND_FLOOR2 * (dot(x[0], x[0]) + dot(x[1], x[1]));
    let ratio = select(nan_value, spread.y, spread.z > floor);
    emit(minsv, j, nan_where_le(spread.x, resid, limit));
    emit(invcond, j, nan_where_le(ratio, resid, limit));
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
// the twin of `link_step` in src/engine/cpu/planar.rs. It is called with each j as a literal, so that its arrays
// are indexed by constants (the twin calls it in a loop over j, which its compiler unrolls).
fn link_step(j: u32, l: ptr<function, Matrix>, sh: ptr<function, Shared>, drmsi: ptr<function, real>) {
    let bit = 1u << (j - 1u);
    let j_link = tip_jacobian((*sh).oy, (*sh).oz, j);
    let full_rank = min(2u, j);
    if (NEEDS_MANIP & bit) != 0u {
        let w = sigma_product(j_link[0], j_link[1], full_rank);
        emit(KIND_MANIP, j, w);
        let spread = sigma_spread(j_link[0], j_link[1], full_rank, w);
        emit(KIND_MANIP_MINSV, j, spread.x);
        emit(KIND_MANIP_INVCOND, j, spread.y);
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
            solve(*l, (*sh).inv_diag, j_link[0]),
            solve(*l, (*sh).inv_diag, j_link[1]),
        );
    }
    if (NEEDS_DYNMANIP & bit) != 0u {
        let w = sigma_product(x_link[0], x_link[1], full_rank);
        emit(KIND_DYNMANIP, j, w);
        let spread = sigma_spread(x_link[0], x_link[1], full_rank, w);
        emit(KIND_DYNMANIP_MINSV, j, spread.x);
        emit(KIND_DYNMANIP_INVCOND, j, spread.y);
    }
    if j == N {
        return;
    }
    // The generic rank rⱼ of Λⱼ, min(2, j, n − j, n − 2) (`planar_drmm_ranks` in src/engine/cpu/planar.rs).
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
        let spread = sigma_spread(y_link[0], y_link[1], rank, w);
        projected_spread(KIND_DRMM_MINSV, KIND_DRMM_INVCOND, j, spread, x_link, resid, tol * norm);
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
        let spread = sigma_spread(y_kin[0], y_kin[1], rank, rmm);
        projected_spread(KIND_RMM_MINSV, KIND_RMM_INVCOND, j, spread, j_link, (*sh).kin.resid, tol * (*sh).kin.norm);
    }
}

// 2. The inertia matrix M_kl = Σ_{i ≥ max(k,l)} mᵢ (cᵢ − o_k)·(cᵢ − o_l) + Iᵢ
// (docs/conventions.md#planar-arms), upper triangle, from the composite bodies of links l…n (the
// planar composite-rigid-body recursion): with W_l = Σ_{i≥l} mᵢ, E_l = Σ_{i≥l} mᵢ (cᵢ − o_l) and
// D_l = M_ll,
//   E_l = E_{l+1} + (m_l com_l + W_{l+1} l_l) e_l,
//   D_l = D_{l+1} + 2 l_l e_l·E_{l+1} + W_{l+1} l_l² + m_l com_l² + I_l,
//   M_kl = D_l + (o_l − o_k)·E_l  (k < l).
// The per-link constants `arm` and `own` (the e_l coefficient and the constant term) come from
// `Reals`, computed once per job (`crba` in src/engine/cpu/planar.rs).
fn crba(cos: Vector, sin: Vector, oy: Points, oz: Points) -> Matrix {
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
                m[r][i] = fma(oy[i] - oy[r], ey_sum, fma(oz[i] - oz[r], ez_sum, d_sum));
            }
        }
    }
    return m;
}

// 4. The hand: Xₙ = M⁻¹Jₙᵀ and an orthonormal basis U of its span (the row space of Jₙ M⁻¹),
// and the basis K of span(Jₙᵀ) for the kinematic indices, into `sh` (`hand` in
// src/engine/cpu/planar.rs).
fn hand(l: ptr<function, Matrix>, sh: ptr<function, Shared>) {
    let one: real = 1.0;
    let j_hand = tip_jacobian((*sh).oy, (*sh).oz, N);
    let reconfig = NEEDS_Y_DYN != 0u;
    if reconfig || ((NEEDS_DYNMANIP >> (N - 1u)) & 1u) == 1u {
        (*sh).x_hand = Pair(
            solve(*l, (*sh).inv_diag, j_hand[0]),
            solve(*l, (*sh).inv_diag, j_hand[1]),
        );
    }
    let none = Basis(Vector(), Vector(), one, 0.0);
    (*sh).hand = none;
    if reconfig {
        (*sh).hand = gram_schmidt((*sh).x_hand[0], (*sh).x_hand[1]);
    }
    (*sh).kin = none;
    if NEEDS_Y_KIN != 0u {
        (*sh).kin = gram_schmidt(j_hand[0], j_hand[1]);
    }
}

// Every requested index of one configuration, from the cos and sin of the absolute link angles
// θᵢ, emitted to the output slots. The twin of `evaluate` in src/engine/cpu/planar.rs.
fn evaluate(cos: Vector, sin: Vector) {
    var sh: Shared;

    // 1. Joint origins oᵢ (docs/conventions.md#planar-arms) and link directions eᵢ = (−sin θᵢ, cos θᵢ).
    for (var i = 0u; i < N; i++) {
        sh.oy[i + 1u] = fma(reals.length[i], -sin[i], sh.oy[i]);
        sh.oz[i + 1u] = fma(reals.length[i], cos[i], sh.oz[i]);
    }

    // 2. The inertia matrix.
    let m = crba(cos, sin, sh.oy, sh.oz);

    // 3. Cholesky factor M = L Lᵀ (never invert M).
    let chol = cholesky(m);
    var l = chol.l;
    sh.inv_diag = chol.inv_diag;

    // 4. The hand.
    hand(&l, &sh);

    var drmsi: real = 0.0;
    // 5. Every link, each j a literal (links beyond N are not there).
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

// cos θᵢ and sin θᵢ of every link.
struct LinkTrig {
    cos: Vector,
    sin: Vector,
}

// (cos θᵢ, sin θᵢ) at grid index `idx`: the complex product over the axes of the tables'
// entries, of the factors that vary (a load at an index that differs between invocations is a
// gather on SIMD drivers), two links at a time (i, i + 1: a pair of the tables). The twin is
// `link_trig` in src/engine/cpu/planar.rs.
fn link_trig(idx: array<u32, MAX_AXES>) -> LinkTrig {
    var trig_of: LinkTrig;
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
        trig_of.cos[i] = co.x;
        trig_of.sin[i] = si.x;
        if second {
            trig_of.cos[i + 1u] = co.y;
            trig_of.sin[i + 1u] = si.y;
        }
    }
    return trig_of;
}

// One invocation per configuration: c = its index in the tile (`compute_tile_n` in
// src/engine/cpu/planar.rs).
@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = invocation(gid);
    let trig_of = link_trig(grid_index(c));
    evaluate(trig_of.cos, trig_of.sin);
}
