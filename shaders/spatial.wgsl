// spatial.wgsl — the spatial closed form of docs/closed-form.md#spatial-arms for a serial chain
// of revolute and prismatic joints: every requested index of one configuration per invocation.
// The twin of `evaluate` and `link_step` in src/engine/cpu/spatial/mod.rs: the same steps (`frames`,
// `crba`, `cholesky`, `hand`, then one `link_step` per link), in the same order, with the same
// names; keep the two in sync. Joint frames are aligned as there: each joint's axis is its
// frame's +z, so a revolute joint mixes two columns by cos and sin and a prismatic one shifts
// along z.
//
// What this shader shares with shaders/planar.wgsl (the job's integer constants, the tile, the
// output slots and `emit`, `divide`, `dot`, `axpy`, `cholesky`, `solve`, the `alias real` line)
// is in shaders/common.wgsl, which src/engine/gpu/pipeline.rs puts before this text. Where the
// twin writes `a.mul_add(b, c)`, this writes `fma(a, b, c)`; where it writes
// `L::select_gt(a, b, yes, no)`, this writes `select(no, yes, a > b)`. Two differences: the
// twin's `Shared` is a private variable here (`sh`), read by every step; and the joint values
// come from per-axis tables that also carry the joint-limit test (`joint_values` below).
//
// One text, every chain length and both precisions: src/engine/gpu/pipeline.rs compiles one
// module per number of joints by swapping the `const N` line below, and builds the f64 variant
// by swapping common.wgsl's `alias real` line (the only line that names the float type). The
// rest of a job's shape — the task, which joints are prismatic, the generic ranks, what each
// link needs, what is requested, which joint varies along which axis — comes in as `override`
// constants, one pipeline per shape (`ChainShape` in src/engine/gpu/pipeline.rs). With them
// every loop has a constant trip count, every branch but the stores is decided when the
// pipeline is compiled and what is not requested is not computed.
//
// Every loop `for (var i = A; i < B; i++)` whose bound is a literal or a `const` of this text
// is unrolled before a driver sees it (src/engine/gpu/unroll.rs), so that every array index in
// it is a constant: a SIMD driver (lavapipe) keeps an array indexed by a register in memory and
// reads and writes it lane by lane. So an index must be valid in every unrolled copy, also in
// one whose branch is dead (`i − 1u` where i = 0 is not). The link loop alone has another form
// and stays rolled (see there).
//
// Control flow is uniform: values are masked with `select`, an invocation past the tile's end
// computes its neighbour's configuration without storing it, nothing returns early.

const N: u32 = 7u;

const MAX_ROWS: u32 = 6u;

// The job's shape. Rows of the hand's task Jacobian (3: position, 6: pose) and its generic rank.
override ROWS: u32;
override TASK_RANK: u32;
// Bit i: joint i (0-based) is prismatic.
override PRISMATIC: u32;
// Generic ranks, two bits per link (bits 2(j−1), 2(j−1)+1 for link j, at most 3; the hand's
// manip and dynmanip ranks are read only for a position task): Λⱼ, Λᵏⱼ, Jⱼ, Jⱼ M⁻¹.
override RANK_DRMM: u32;
override RANK_RMM: u32;
override RANK_MANIP: u32;
override RANK_DYNMANIP: u32;
// Which rows of a pose task the hand's own indices take: 0 the task's, 1 the linear three, 2 the
// angular three (`ChainParams::hand_axes`).
override HAND_AXES: u32;
// Per axis, bit i: joint i's position varies along it.
override DEPENDS_0: u32;
override DEPENDS_1: u32;
override DEPENDS_2: u32;
// Bit i: joint i is limited and its position varies along two or more axes; its limits are
// tested here. The limits of every other joint come with the tables (`ChainTables`).
override LIMITED: u32;

// The real constants of the chain and the job, in the kernel's precision: the twin of the real
// fields of `ChainParams` in src/engine/cpu/spatial/params.rs, as `GpuChain32`/`GpuChain64` in
// src/engine/gpu/layout.rs lay them out (keep in sync). Index i is joint i, which moves body i.
struct Chain {
    // Joint i's frame at qᵢ = 0 in joint i − 1's aligned frame: rotation, row-major.
    rot: array<array<real, 9>, MAX_JOINTS>,
    // The same placement's translation.
    shift: array<array<real, 3>, MAX_JOINTS>,
    // Body i's centre of mass in joint i's aligned frame.
    com: array<array<real, 3>, MAX_JOINTS>,
    // Body i's inertia about its centre of mass there: xx, yy, zz, xy, xz, yz.
    inertia: array<array<real, 6>, MAX_JOINTS>,
    // W_l: the mass of bodies l…n−1.
    total: array<real, MAX_JOINTS>,
    // m_l / W_l.
    share: array<real, MAX_JOINTS>,
    // W_{l+1} m_l / W_l.
    reduced: array<real, MAX_JOINTS>,
    // aⱼ times the DRMSI volume's constant for link j's rank.
    drmsi_coef: array<real, MAX_JOINTS>,
    // Joint i's armature, added to Mᵢᵢ.
    armature: array<real, MAX_JOINTS>,
    // Limits of the joints in `LIMITED`, model units.
    lower: array<real, MAX_JOINTS>,
    upper: array<real, MAX_JOINTS>,
    // The hand in the last joint's aligned frame.
    tip: array<real, 3>,
    // Unit direction u of `reach_j(u)`.
    reach_dir: array<real, 3>,
    // 64 ε of the precision: `singular_tol` in src/engine/cpu/common.rs.
    tol: real,
}

@group(0) @binding(1) var<storage, read> chain: Chain;
// Per axis and sample, each joint's share of its position, (cos, sin, value, outside): cos and
// sin of a revolute joint's share, the share in model units (rad or m), and 1 where the joint,
// whose position varies along this axis alone (or none, on axis 0), is outside its limits at
// this sample. Joint i at sample k of axis a: [offset[a] + k · N + i]; the constant of its
// position is folded into axis 0.
@group(0) @binding(2) var<storage, read> joints: array<vec4<real>>;

alias V3 = vec3<real>;
// Three rows of a 3×3 matrix, r[row][col].
alias M3 = array<V3, 3>;
// A Jacobian's three rows over the joints, or the three columns of an n×3 matrix.
alias Jac = array<Vector, 3>;
// Up to six rows (the task Jacobian's), or the columns of an n×6 matrix.
alias Rows = array<Vector, MAX_ROWS>;
// The joints' positions at this configuration: cos and sin of a revolute joint's angle, the
// displacement of a prismatic one (`JointValues` in src/engine/cpu/spatial/mod.rs).
struct JointValues {
    cos: Vector,
    sin: Vector,
    disp: Vector,
}

// The pieces of one configuration every link shares (`Shared` in src/engine/cpu/spatial/mod.rs).
struct Shared {
    axis: array<V3, N>,
    origin: array<V3, N>,
    point: array<V3, N>,
    chol: Matrix,
    inv_diag: Vector,
    basis_kin: Rows,
    // 0, or NaN where the hand is singular: added to every reconfiguration index.
    mask: real,
    // W = Z R⁻¹ of `null_space` (zero where no dynamic index is requested).
    null_w: Matrix,
}

// What `gram_schmidt` returns: the basis, the mask (0, or NaN where the hand is singular) and
// the Gram volume.
struct GramSchmidt {
    basis: Rows,
    mask: real,
    volume: real,
}

var<private> sh: Shared;

fn is_prismatic(i: u32) -> bool {
    return ((PRISMATIC >> i) & 1u) == 1u;
}

// Link j = jj + 1's generic rank in one of the `RANK_*` constants.
fn rank_of(ranks: u32, jj: u32) -> u32 {
    return (ranks >> (2u * jj)) & 3u;
}

fn depends(a: u32, i: u32) -> bool {
    let bits = select(0u, DEPENDS_0, a == 0u) | select(0u, DEPENDS_1, a == 1u)
        | select(0u, DEPENDS_2, a == 2u);
    return ((bits >> i) & 1u) == 1u;
}

// `cross3` in src/engine/cpu/spatial/mod.rs (WGSL's own `cross` takes no f64).
fn cross3(a: V3, b: V3) -> V3 {
    return V3(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}

fn dot3(a: V3, b: V3) -> real {
    return fma(a[2], b[2], fma(a[1], b[1], a[0] * b[0]));
}

fn sub3(a: V3, b: V3) -> V3 {
    return a - b;
}

// a + R x for a row-major R.
fn affine(a: V3, r: M3, x: array<real, 3>) -> V3 {
    var out = a;
    for (var row = 0u; row < 3u; row++) {
        for (var k = 0u; k < 3u; k++) {
            out[row] = fma(r[row][k], x[k], out[row]);
        }
    }
    return out;
}

// a · b over the first `len` ≥ 1 entries (twin of `dot_to`).
fn dot_to(a: Vector, b: Vector, len: u32) -> real {
    var s = a[0] * b[0];
    for (var i = 1u; i < N; i++) {
        if i < len {
            s = fma(a[i], b[i], s);
        }
    }
    return s;
}

// y − α x over the first `len` entries, y beyond them (twin of `axpy_to`).
fn axpy_to(y: Vector, alpha: real, x: Vector, len: u32) -> Vector {
    var out = y;
    for (var i = 0u; i < N; i++) {
        if i < len {
            out[i] = fma(-alpha, x[i], y[i]);
        }
    }
    return out;
}

// a / b where b > 0, else 0.
fn ratio(a: real, b: real) -> real {
    return select(0.0, a / b, b > 0.0);
}

// An orthonormal basis of the span of `rows` columns by Gram–Schmidt (`gram_schmidt` in
// src/engine/cpu/spatial/basis.rs): a column adds its direction while fewer than `rank` are
// kept and it keeps more than the tolerance of the largest column's norm.
fn gram_schmidt(columns: Rows, rows: u32, rank: u32) -> GramSchmidt {
    let one: real = 1.0;
    var largest: real = 0.0;
    for (var k = 0u; k < MAX_ROWS; k++) {
        if k < rows {
            let norm = sqrt(dot(columns[k], columns[k]));
            largest = select(largest, norm, norm > largest);
        }
    }
    let floor = chain.tol * largest;
    let wanted = real(rank) - 0.5;
    var basis: Rows;
    var kept: real = 0.0;
    var volume = one;
    for (var k = 0u; k < MAX_ROWS; k++) {
        if k < rows {
            // Twice, as the twin (see there why).
            var v = columns[k];
            for (var sweep = 0u; sweep < 2u; sweep++) {
                for (var b = 0u; b < MAX_ROWS; b++) {
                    if b < k {
                        v = axpy(v, dot(basis[b], v), basis[b]);
                    }
                }
            }
            let norm = sqrt(dot(v, v));
            volume = volume * norm;
            let room = select(0.0, one, wanted > kept);
            let keep = select(0.0, room, norm > floor);
            let scale = select(0.0, one / norm, keep > 0.0);
            for (var i = 0u; i < N; i++) {
                basis[k][i] = v[i] * scale;
            }
            kept = kept + keep;
        }
    }
    let mask = select(0.0, nan_value, wanted > kept);
    return GramSchmidt(basis, mask, volume);
}

// x − U Uᵀ x for a basis of `gram_schmidt`.
fn project_out(x: Vector, basis: Rows, rows: u32) -> Vector {
    var y = x;
    for (var b = 0u; b < MAX_ROWS; b++) {
        if b < rows {
            y = axpy(y, dot(basis[b], y), basis[b]);
        }
    }
    return y;
}

// y − τ (vᵀy) v: the Householder reflection I − τ v vᵀ applied to y.
fn reflect(y: Vector, v: Vector, tau: real) -> Vector {
    return axpy(y, tau * dot(v, y), v);
}

// The null space's Z (`count` slots) by Householder reflections of the kinematic basis
// `sh.basis_kin`, R by Gram–Schmidt of M Z, and W = Z R⁻¹ into `sh.null_w`; returns the
// product of R's diagonal (`null_space` in src/engine/cpu/spatial/basis.rs, see there why).
fn null_space(m: ptr<function, Matrix>, rows: u32, count: u32) -> real {
    let one: real = 1.0;
    var reflector: Rows;
    var tau: array<real, MAX_ROWS>;
    // Vectors kept so far: the row each reflection targets.
    var t: real = 0.0;
    for (var b = 0u; b < MAX_ROWS; b++) {
        if b < rows {
            var x = sh.basis_kin[b];
            for (var a = 0u; a < MAX_ROWS; a++) {
                if a < b {
                    x = reflect(x, reflector[a], tau[a]);
                }
            }
            var onto = Vector();
            var head: real = 0.0;
            for (var i = 0u; i < N; i++) {
                let from_t = select(0.0, one, real(i) + 0.5 > t);
                let past_t = select(0.0, one, real(i) - 0.5 > t);
                onto[i] = from_t - past_t;
                x[i] = x[i] * from_t;
                head = fma(onto[i], x[i], head);
            }
            let norm = sqrt(dot(x, x));
            let alpha = select(norm, -norm, 0.0 > head);
            for (var i = 0u; i < N; i++) {
                x[i] = fma(alpha, onto[i], x[i]);
            }
            tau[b] = ratio(2.0, dot(x, x));
            reflector[b] = x;
            t = t + select(0.0, one, norm > 0.5);
        }
    }
    var z = Matrix();
    for (var s = 0u; s < N; s++) {
        if s < count {
            var y = Vector();
            y[N - count + s] = one;
            for (var k = 0u; k < MAX_ROWS; k++) {
                let b = MAX_ROWS - 1u - k;
                if b < rows {
                    y = reflect(y, reflector[b], tau[b]);
                }
            }
            z[s] = y;
        }
    }
    var q = Matrix();
    var r = Matrix();
    var volume = one;
    for (var k = 0u; k < N; k++) {
        if k < count {
            // M is symmetric: (M zₖ)ᵢ = Σₗ Mᵢₗ zₖₗ.
            var w = Vector();
            for (var i = 0u; i < N; i++) {
                var s: real = 0.0;
                for (var l = 0u; l < N; l++) {
                    s = fma((*m)[i][l], z[k][l], s);
                }
                w[i] = s;
            }
            for (var sweep = 0u; sweep < 2u; sweep++) {
                for (var b = 0u; b < N; b++) {
                    if b < k {
                        let d = dot(q[b], w);
                        r[b][k] = r[b][k] + d;
                        w = axpy(w, d, q[b]);
                    }
                }
            }
            let norm = sqrt(dot(w, w));
            volume = volume * select(one, norm, norm > 0.0);
            let inv = ratio(one, norm);
            for (var i = 0u; i < N; i++) {
                q[k][i] = w[i] * inv;
            }
            // W R = Z, column k: wₖ = (zₖ − Σ_{b<k} w_b R_bk) / R_kk (0 where R_kk is).
            var col = z[k];
            for (var b = 0u; b < N; b++) {
                if b < k {
                    col = axpy(col, r[b][k], sh.null_w[b]);
                }
            }
            for (var i = 0u; i < N; i++) {
                sh.null_w[k][i] = col[i] * inv;
            }
        }
    }
    return volume;
}

// Ỹ's column for a column of Jⱼᵀ that is zero from `len` on: Wᵀ col over the `count` slots
// (`null_project` in src/engine/cpu/spatial/basis.rs).
fn null_project(col: Vector, count: u32, len: u32) -> Vector {
    var y = Vector();
    for (var k = 0u; k < N; k++) {
        if k < count {
            y[k] = dot_to(sh.null_w[k], col, len);
        }
    }
    return y;
}

fn point_jacobian(point: V3, upto: u32) -> Jac {
    var jac: Jac;
    for (var k = 0u; k < N; k++) {
        if k < upto {
            var column: V3;
            if is_prismatic(k) {
                column = sh.axis[k];
            } else {
                column = cross3(sh.axis[k], sub3(point, sh.origin[k]));
            }
            for (var r = 0u; r < 3u; r++) {
                jac[r][k] = column[r];
            }
        }
    }
    return jac;
}

// Link j = jj + 1's DRMM, its DRMSI term and its reach from Ỹⱼ, whose columns have `len` =
// N − r entries, emitted; returns the DRMM unmasked (`dynamic_indices` in
// src/engine/cpu/spatial/mod.rs).
fn dynamic_indices(y_link: Jac, len: u32, jj: u32, drmsi: ptr<function, real>) -> real {
    let link = jj + 1u;
    let drmm = product(y_link, rank_of(RANK_DRMM, jj), len);
    emit(KIND_DRMM, link, drmm + sh.mask);
    if REQUESTED_DRMSI != 0u {
        *drmsi = fma(chain.drmsi_coef[jj], drmm, *drmsi);
    }
    if (REQUESTED_REACH & (1u << jj)) != 0u {
        let u = chain.reach_dir;
        var along: Vector;
        for (var i = 0u; i < N; i++) {
            if i < len {
                along[i] = fma(u[2], y_link[2][i], fma(u[1], y_link[1][i], u[0] * y_link[0][i]));
            }
        }
        emit(KIND_REACH, link, sqrt(dot_to(along, along, len)) + sh.mask);
    }
    return drmm;
}

// Whether σ_min or σ_min/σ_max of (`minsv`, `invcond`) is requested for `link`.
fn spread_wanted(minsv: u32, invcond: u32, link: u32) -> bool {
    return requested(minsv, link) || requested(invcond, link);
}

// The product of the `rank` largest singular values of an unprojected Y (Jⱼᵀ or M⁻¹Jⱼᵀ), emitted
// as `kind` of `link`, with σ_min and σ_min/σ_max as `kind + 1`… (`unprojected` in
// src/engine/cpu/spatial/mod.rs).
fn unprojected(kind: u32, minsv: u32, invcond: u32, link: u32, y: Jac, rank: u32) -> real {
    let w = product(y, rank, N);
    emit(kind, link, w);
    if spread_wanted(minsv, invcond, link) {
        let sp = spread(y, rank, w, N);
        emit(minsv, link, sp.x);
        emit(invcond, link, sp.y);
    }
    return w;
}

// σ_min and σ_min/σ_max of a projected Y (columns of `len` entries) emitted, plus the mask; the
// ratio NaN where σ_max² ≤ INVCOND_FLOOR2 of ‖x‖²_F, x the matrix before the projection
// (`projected_spread` in src/engine/cpu/spatial/mod.rs).
fn projected_spread(minsv: u32, invcond: u32, link: u32, y: Jac, len: u32, x: Jac, rank: u32, w: real) {
    let sp = spread(y, rank, w, len);
    let size = dot(x[0], x[0]) + dot(x[1], x[1]) + dot(x[2], x[2]);
    let ratio = select(nan_value, sp.y, sp.z > INVCOND_FLOOR2 * size);
    emit(minsv, link, sp.x + sh.mask);
    emit(invcond, link, ratio + sh.mask);
}

// Link j = jj + 1: Jⱼ, Ỹⱼ = R⁻ᵀZᵀJⱼᵀ, Jⱼ − U UᵀJⱼ and M⁻¹Jⱼᵀ, and the indices from them,
// emitted; its DRMSI term added to `drmsi` (`link_step` in src/engine/cpu/spatial/mod.rs, whose `s` is `sh` here).
fn link_step(jj: u32, drmsi: ptr<function, real>) {
    let bit = 1u << jj;
    let y_dyn = (NEEDS_Y_DYN & bit) != 0u;
    let y_kin = (NEEDS_Y_KIN & bit) != 0u;
    let manip = (NEEDS_MANIP & bit) != 0u;
    let dynmanip = (NEEDS_DYNMANIP & bit) != 0u;
    if !(y_dyn || y_kin || manip || dynmanip) {
        return;
    }
    let rows = ROWS;
    let link = jj + 1u;
    let jac = point_jacobian(sh.point[jj], jj + 1u);
    if manip {
        unprojected(KIND_MANIP, KIND_MANIP_MINSV, KIND_MANIP_INVCOND, link, jac, rank_of(RANK_MANIP, jj));
    }
    // M⁻¹Jⱼᵀ, for dynmanip and for the floor of drmm's invcond (relative to ‖M⁻¹Jⱼᵀ‖_F).
    let drmm_spread = y_dyn && spread_wanted(KIND_DRMM_MINSV, KIND_DRMM_INVCOND, link);
    var x_link: Jac;
    if dynmanip || drmm_spread {
        x_link = solve3(jac);
    }
    if dynmanip {
        unprojected(KIND_DYNMANIP, KIND_DYNMANIP_MINSV, KIND_DYNMANIP_INVCOND, link, x_link, rank_of(RANK_DYNMANIP, jj));
    }
    if y_dyn {
        let count = N - TASK_RANK;
        let len = jj + 1u;
        let y_link = Jac(null_project(jac[0], count, len), null_project(jac[1], count, len), null_project(jac[2], count, len));
        let drmm = dynamic_indices(y_link, count, jj, drmsi);
        if drmm_spread {
            projected_spread(KIND_DRMM_MINSV, KIND_DRMM_INVCOND, link, y_link, count, x_link, rank_of(RANK_DRMM, jj), drmm);
        }
    }
    if y_kin {
        let y_kin_link = Jac(
            project_out(jac[0], sh.basis_kin, rows),
            project_out(jac[1], sh.basis_kin, rows),
            project_out(jac[2], sh.basis_kin, rows),
        );
        let w = product(y_kin_link, rank_of(RANK_RMM, jj), N);
        emit(KIND_RMM, link, w + sh.mask);
        if spread_wanted(KIND_RMM_MINSV, KIND_RMM_INVCOND, link) {
            projected_spread(KIND_RMM_MINSV, KIND_RMM_INVCOND, link, y_kin_link, N, jac, rank_of(RANK_RMM, jj), w);
        }
    }
}

// M⁻¹ applied to each of three columns.
fn solve3(y: Jac) -> Jac {
    return Jac(solve(sh.chol, sh.inv_diag, y[0]), solve(sh.chol, sh.inv_diag, y[1]), solve(sh.chol, sh.inv_diag, y[2]));
}

// The bodies in the world frame at one configuration: what `frames` finds for `crba`.
struct Bodies {
    // Body i's centre of mass.
    com: array<V3, N>,
    // Body i's inertia about it: xx, yy, zz, xy, xz, yz.
    inertia: array<array<real, 6>, N>,
}

// Entry (a, b) of (R I) Rᵀ (the `entry` closure in src/engine/cpu/spatial/mod.rs).
fn entry(ri: M3, r: M3, a: u32, b: u32) -> real {
    let s = ri[a][0] * r[b][0];
    let s1 = fma(ri[a][1], r[b][1], s);
    return fma(ri[a][2], r[b][2], s1);
}

// 1. Frames: joint i's frame is joint i−1's aligned frame times its constant placement
// (rot, shift), then its motion about or along z. Its axis is that frame's third column, link
// i's point is its origin (i ≥ 1), body i's centre and inertia follow it. Writes `sh.axis`,
// `sh.origin` and `sh.point` (`frames` in src/engine/cpu/spatial/mod.rs).
fn frames(q: JointValues) -> Bodies {
    let z: real = 0.0;
    let one: real = 1.0;
    var r = M3(V3(one, z, z), V3(z, one, z), V3(z, z, one));
    var o = V3(z, z, z);
    var bodies: Bodies;
    // Joint i's placed origin, before its motion.
    var placed: array<V3, N>;
    for (var i = 0u; i < N; i++) {
        let at = affine(o, r, chain.shift[i]);
        var fixed: M3;
        for (var row = 0u; row < 3u; row++) {
            for (var col = 0u; col < 3u; col++) {
                var s = r[row][0] * chain.rot[i][col];
                s = fma(r[row][1], chain.rot[i][3u + col], s);
                fixed[row][col] = fma(r[row][2], chain.rot[i][6u + col], s);
            }
        }
        sh.axis[i] = V3(fixed[0][2], fixed[1][2], fixed[2][2]);
        placed[i] = at;
        if is_prismatic(i) {
            o = V3(
                fma(q.disp[i], sh.axis[i][0], at[0]),
                fma(q.disp[i], sh.axis[i][1], at[1]),
                fma(q.disp[i], sh.axis[i][2], at[2]),
            );
            r = fixed;
        } else {
            o = at;
            let co = q.cos[i];
            let si = q.sin[i];
            for (var row = 0u; row < 3u; row++) {
                r[row][0] = fma(co, fixed[row][0], si * fixed[row][1]);
                r[row][1] = fma(co, fixed[row][1], -(si * fixed[row][0]));
                r[row][2] = fixed[row][2];
            }
        }
        sh.origin[i] = o;
        bodies.com[i] = affine(o, r, chain.com[i]);
        // R I Rᵀ, I symmetric.
        let c = chain.inertia[i];
        let local = M3(V3(c[0], c[3], c[4]), V3(c[3], c[1], c[5]), V3(c[4], c[5], c[2]));
        var ri: M3;
        for (var row = 0u; row < 3u; row++) {
            for (var col = 0u; col < 3u; col++) {
                var s = r[row][0] * local[0][col];
                s = fma(r[row][1], local[1][col], s);
                ri[row][col] = fma(r[row][2], local[2][col], s);
            }
        }
        bodies.inertia[i] = array<real, 6>(
            entry(ri, r, 0u, 0u),
            entry(ri, r, 1u, 1u),
            entry(ri, r, 2u, 2u),
            entry(ri, r, 0u, 1u),
            entry(ri, r, 0u, 2u),
            entry(ri, r, 1u, 2u),
        );
    }
    // Link i's point: joint i's placed origin (the twin stores it in the loop, under `i > 0`:
    // here each loop is unrolled, and `i − 1` must be a valid index for i = 0 too).
    for (var i = 1u; i < N; i++) {
        sh.point[i - 1u] = placed[i];
    }
    sh.point[N - 1u] = affine(o, r, chain.tip);
    return bodies;
}

// 2. M by the composite-rigid-body algorithm, as src/algorithm/crba.rs: from the hand down, the
// composite of bodies l…n−1 (centre cc, inertia about it kk) moved by a unit rate of joint l has
// momentum (lin, ang about cc); M_kl is its generalised force on joint k ≤ l (`crba` in
// src/engine/cpu/spatial/mod.rs).
fn crba(bodies: Bodies) -> Matrix {
    let z: real = 0.0;
    var m: Matrix;
    var cc = V3(z, z, z);
    var kk = array<real, 6>(z, z, z, z, z, z);
    for (var step = 0u; step < N; step++) {
        let l = N - 1u - step;
        let d = sub3(bodies.com[l], cc);
        let share = chain.share[l];
        cc = V3(fma(share, d[0], cc[0]), fma(share, d[1], cc[1]), fma(share, d[2], cc[2]));
        // + μ (|d|² I − d dᵀ), μ the reduced mass.
        let mu = chain.reduced[l];
        let dd = dot3(d, d);
        let inertia = bodies.inertia[l];
        kk = array<real, 6>(
            kk[0] + inertia[0] + mu * (dd - d[0] * d[0]),
            kk[1] + inertia[1] + mu * (dd - d[1] * d[1]),
            kk[2] + inertia[2] + mu * (dd - d[2] * d[2]),
            kk[3] + inertia[3] - mu * (d[0] * d[1]),
            kk[4] + inertia[4] - mu * (d[0] * d[2]),
            kk[5] + inertia[5] - mu * (d[1] * d[2]),
        );
        let total = chain.total[l];
        let a = sh.axis[l];
        var lin: V3;
        var ang: V3;
        if is_prismatic(l) {
            lin = V3(total * a[0], total * a[1], total * a[2]);
            ang = V3(z, z, z);
        } else {
            let arm = cross3(a, sub3(cc, sh.origin[l]));
            ang = V3(
                fma(kk[4], a[2], fma(kk[3], a[1], kk[0] * a[0])),
                fma(kk[5], a[2], fma(kk[1], a[1], kk[3] * a[0])),
                fma(kk[2], a[2], fma(kk[5], a[1], kk[4] * a[0])),
            );
            lin = V3(total * arm[0], total * arm[1], total * arm[2]);
        }
        for (var k = 0u; k < N; k++) {
            if k <= l {
                var f: real;
                if is_prismatic(k) {
                    f = dot3(sh.axis[k], lin);
                } else {
                    let moment = cross3(sub3(cc, sh.origin[k]), lin);
                    let total_moment = V3(ang[0] + moment[0], ang[1] + moment[1], ang[2] + moment[2]);
                    f = dot3(sh.axis[k], total_moment);
                }
                m[k][l] = f;
                m[l][k] = f;
            }
        }
        // Joint l's armature on its own diagonal entry.
        m[l][l] = m[l][l] + chain.armature[l];
    }
    return m;
}

// 4. The hand: Jₙ's rows (linear, then angular for a pose task), the orthonormal basis of
// span(Jₙᵀ) and, for the dynamic indices, Z and R of the null space; manip_n and dynmanip_n
// emitted (`hand` in src/engine/cpu/spatial/mod.rs).
fn hand(m: ptr<function, Matrix>) {
    let z: real = 0.0;
    let one: real = 1.0;
    let lin = point_jacobian(sh.point[N - 1u], N);
    var jac_hand: Rows;
    for (var k = 0u; k < N; k++) {
        for (var row = 0u; row < 3u; row++) {
            jac_hand[row][k] = lin[row][k];
            if !is_prismatic(k) {
                jac_hand[3u + row][k] = sh.axis[k][row];
            }
        }
    }
    let rows = ROWS;
    let last = N - 1u;
    let links = (1u << last) - 1u;
    let dyn_links = (NEEDS_Y_DYN & links) != 0u;
    let hand_manip = ((NEEDS_MANIP >> last) & 1u) == 1u;
    let hand_dynmanip = ((NEEDS_DYNMANIP >> last) & 1u) == 1u;
    // `--axes trans|rot`: the hand's indices take three of a pose task's rows.
    let split = HAND_AXES != 0u;
    var jac3 = Jac(jac_hand[0], jac_hand[1], jac_hand[2]);
    if HAND_AXES == 2u {
        jac3 = Jac(jac_hand[3], jac_hand[4], jac_hand[5]);
    }
    let dynamic = dyn_links || (hand_dynmanip && !split);
    sh.mask = z;
    var volume_kin = z;
    if (NEEDS_Y_KIN & links) != 0u || (hand_manip && !split) || dynamic {
        let gs = gram_schmidt(jac_hand, rows, TASK_RANK);
        sh.basis_kin = gs.basis;
        sh.mask = gs.mask;
        volume_kin = gs.volume;
        // manip_n, alone or as a factor of dynmanip_n.
        if rows == 3u && (hand_manip || hand_dynmanip) {
            volume_kin = product(jac3, rank_of(RANK_MANIP, last), N);
        }
    }
    let three = rows == 3u || split;
    if hand_manip {
        if three {
            unprojected(KIND_MANIP, KIND_MANIP_MINSV, KIND_MANIP_INVCOND, N, jac3, rank_of(RANK_MANIP, last));
        } else {
            emit(KIND_MANIP, N, volume_kin);
        }
    }
    var volume_dyn = z;
    if dynamic {
        // As the twin: singular where Jₙ is; det(Jₙ M⁻² Jₙᵀ) from manip_n, det(ZᵀM²Z), det(M).
        let volume_null = null_space(m, rows, N - TASK_RANK);
        var det_inv = one;
        for (var i = 0u; i < N; i++) {
            det_inv = det_inv * sh.inv_diag[i] * sh.inv_diag[i];
        }
        volume_dyn = volume_kin * volume_null * det_inv;
    }
    if hand_dynmanip {
        let rank = rank_of(RANK_DYNMANIP, last);
        if split {
            unprojected(KIND_DYNMANIP, KIND_DYNMANIP_MINSV, KIND_DYNMANIP_INVCOND, N, solve3(jac3), rank);
        } else {
            emit(KIND_DYNMANIP, N, volume_dyn);
            if three && spread_wanted(KIND_DYNMANIP_MINSV, KIND_DYNMANIP_INVCOND, N) {
                // σ_min needs the columns of M⁻¹Jₙᵀ (the factored volume does without them).
                let x3 = solve3(jac3);
                let sp = spread(x3, rank, product(x3, rank, N), N);
                emit(KIND_DYNMANIP_MINSV, N, sp.x);
                emit(KIND_DYNMANIP_INVCOND, N, sp.y);
            }
        }
    }
}

// Every requested index at one configuration of the N-joint chain, emitted (`evaluate` in
// src/engine/cpu/spatial/mod.rs).
fn evaluate(q: JointValues) {
    // 1. Frames.
    let bodies = frames(q);
    // 2. M.
    var m = crba(bodies);
    // 3. Cholesky M = L Lᵀ.
    let chol = cholesky(m);
    sh.chol = chol.l;
    sh.inv_diag = chol.inv_diag;
    // 4. The hand.
    hand(&m);
    // 5. Each link, one at a time, in a loop that stays rolled (its form is not one that
    // unroll.rs unrolls): a literal call per link made the module grow with N², and lavapipe's
    // compile time with it (minutes for 12 joints). Within it `sh.point[jj]` is the one array
    // read by a register.
    var drmsi: real = 0.0;
    for (var jj = 0u; jj + 1u < N; jj++) {
        link_step(jj, &drmsi);
    }
    emit(KIND_DRMSI, 1u, drmsi + sh.mask);
}

// Each joint's position at grid index `idx`: the complex product over the axes of its
// (cos, sin) shares and the sum of its shares, of the axes along which it varies (the others'
// factors are (1, 0), or sample 0's on axis 0, which holds the constant); the limits from the
// tables' flags, or, for a joint that varies along several axes, tested on the sum: sets
// `outside` (the lane loop of `compute_tile_n` in src/engine/cpu/spatial/tile.rs).
fn joint_values(idx: array<u32, MAX_AXES>) -> JointValues {
    var q: JointValues;
    outside = false;
    for (var i = 0u; i < N; i++) {
        var t = joints[i];
        if depends(0u, i) {
            t = joints[idx[0] * N + i];
        }
        var co = t.x;
        var si = t.y;
        var value = t.z;
        var out = t.w != 0.0;
        for (var a = 1u; a < AXES; a++) {
            if depends(a, i) {
                let ta = joints[p.offset[a] + idx[a] * N + i];
                let co_next = co * ta.x - si * ta.y;
                si = si * ta.x + co * ta.y;
                co = co_next;
                value = value + ta.z;
                out = out || ta.w != 0.0;
            }
        }
        if ((LIMITED >> i) & 1u) == 1u {
            out = out || !(value >= chain.lower[i] && value <= chain.upper[i]);
        }
        outside = outside || out;
        q.cos[i] = co;
        q.sin[i] = si;
        q.disp[i] = value;
    }
    return q;
}

// One invocation per configuration: c = its index in the tile (`compute_tile_n` in
// src/engine/cpu/spatial/tile.rs).
@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = invocation(gid);
    evaluate(joint_values(grid_index(c)));
}
