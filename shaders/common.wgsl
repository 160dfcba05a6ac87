// common.wgsl — what both shaders need, written once: src/engine/gpu/pipeline.rs prepends this
// text to shaders/planar.wgsl and to shaders/spatial.wgsl, and each of those sets the `const N`
// this text reads (links of the planar arm, joints of the chain). Its CPU twin is
// src/engine/cpu/common.rs: the same steps under the same names (`dot`, `axpy`, `solve`,
// `cholesky`), and the `Results` and stores there that `emit` does here.
//
// Where the twins write `a.mul_add(b, c)`, this writes `fma(a, b, c)`.

// The only line of either shader's text that names the float type: the f64 variant swaps it
// (`REAL_ALIAS_F32` in src/engine/gpu/pipeline.rs).
alias real = f32;

// Links of the longest spatial chain: the stride of `Params.slot_of`.
const MAX_JOINTS: u32 = 12u;
const MAX_AXES: u32 = 3u;
const WORKGROUP_SIZE: u32 = 256u;

// The part of a job's shape both shaders have (`needs_constants` in src/engine/gpu/pipeline.rs):
// the number of slice axes (1…3), the needs of `Needs` in src/engine/mod.rs and the requested
// quantities of each kind, bit j−1 for link j (drmsi: bit 0).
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
override REQUESTED_DRMM_MINSV: u32;
override REQUESTED_DRMM_INVCOND: u32;
override REQUESTED_RMM_MINSV: u32;
override REQUESTED_RMM_INVCOND: u32;
override REQUESTED_MANIP_MINSV: u32;
override REQUESTED_MANIP_INVCOND: u32;
override REQUESTED_DYNMANIP_MINSV: u32;
override REQUESTED_DYNMANIP_INVCOND: u32;

// Output kinds: the order of `Kind::ALL` (`kind_code` in src/engine/gpu/layout.rs).
const KIND_DRMM: u32 = 0u;
const KIND_RMM: u32 = 1u;
const KIND_DRMSI: u32 = 2u;
const KIND_MANIP: u32 = 3u;
const KIND_DYNMANIP: u32 = 4u;
const KIND_REACH: u32 = 5u;
const KIND_DRMM_MINSV: u32 = 6u;
const KIND_DRMM_INVCOND: u32 = 7u;
const KIND_RMM_MINSV: u32 = 8u;
const KIND_RMM_INVCOND: u32 = 9u;
const KIND_MANIP_MINSV: u32 = 10u;
const KIND_MANIP_INVCOND: u32 = 11u;
const KIND_DYNMANIP_MINSV: u32 = 12u;
const KIND_DYNMANIP_INVCOND: u32 = 13u;

// (10⁻²)²: under this share of ‖x‖²_F, x the matrix before a projection, a projected matrix's
// σ_max² makes its invcond NaN (`INVCOND_FLOOR2` in src/engine/cpu/common.rs).
const INVCOND_FLOOR2: real = 1e-4;

// The integer constants of a job. Twin of `GpuParams` in src/engine/gpu/layout.rs (keep in sync).
// A storage buffer like the others: software drivers (lavapipe) recompile a shader on the values
// of a uniform buffer, and with N constant there is nothing left for them to specialise.
struct Params {
    // Samples along each axis.
    dims: vec4<u32>,
    // ⌊(2³² − 1) / dims⌋, for `divide`.
    reciprocal: vec4<u32>,
    // Where each axis' block starts in the shader's table (`trig` or `joints`).
    offset: vec4<u32>,
    // The output slot of each requested (kind, link) (the others are never read): entry
    // k = kind · MAX_JOINTS + link − 1 at [k / 4][k % 4] (drmsi at link 1's place).
    slot_of: array<vec4<u32>, 42>,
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

// Constant for a whole job (bindings 1 and 2 are each shader's own: its real constants and its
// per-axis table).
@group(0) @binding(0) var<storage, read> p: Params;
// Quantity-major results: quantity q of configuration c at [q * tile_len + c].
@group(0) @binding(3) var<storage, read_write> values: array<real>;
@group(0) @binding(4) var<storage, read> tile: Tile;

// One value per link (planar) or joint (spatial).
alias Vector = array<real, N>;
// n×n.
alias Matrix = array<Vector, N>;

// This invocation's configuration: its index in the tile.
var<private> config: u32;
// Whether that is this invocation's own (false past the tile's end: nothing is stored).
var<private> live: bool;
// Whether a joint is outside its limits here, so that every index is NaN (set by the spatial
// shader; the planar arms the planar shader computes have no limits, and it stays false).
var<private> outside: bool;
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
        | select(0u, REQUESTED_REACH, kind == KIND_REACH)
        | select(0u, REQUESTED_DRMM_MINSV, kind == KIND_DRMM_MINSV)
        | select(0u, REQUESTED_DRMM_INVCOND, kind == KIND_DRMM_INVCOND)
        | select(0u, REQUESTED_RMM_MINSV, kind == KIND_RMM_MINSV)
        | select(0u, REQUESTED_RMM_INVCOND, kind == KIND_RMM_INVCOND)
        | select(0u, REQUESTED_MANIP_MINSV, kind == KIND_MANIP_MINSV)
        | select(0u, REQUESTED_MANIP_INVCOND, kind == KIND_MANIP_INVCOND)
        | select(0u, REQUESTED_DYNMANIP_MINSV, kind == KIND_DYNMANIP_MINSV)
        | select(0u, REQUESTED_DYNMANIP_INVCOND, kind == KIND_DYNMANIP_INVCOND);
    return ((bits >> (link - 1u)) & 1u) == 1u;
}

// Writes the value of (kind, link) to its output slot, if it was requested, NaN outside the
// limits (`Results` and `Results::get` in src/engine/cpu/common.rs, and the stores of each twin's
// `compute_tile_n`; written at once, so that no array is indexed at run time). Called with
// literal kinds and links: what is not requested, and its value, compiles away.
fn emit(kind: u32, link: u32, v: real) {
    if requested(kind, link) {
        let k = kind * MAX_JOINTS + link - 1u;
        let at = p.slot_of[k / 4u][k % 4u] * tile_len + config;
        if live {
            values[at] = select(v, nan_value, outside);
        }
    }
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

// An invocation's start: the tile's length and a NaN read once, whether the invocation is
// within the tile, and its configuration c (an invocation past the tile's end computes its
// neighbour's, c = tile_len − 1, without storing it, rather than returning early).
fn invocation(gid: vec3<u32>) -> u32 {
    tile_len = tile.len;
    let own = gid.y * (tile.groups_x * WORKGROUP_SIZE) + gid.x;
    live = own < tile_len;
    config = min(own, tile_len - 1u);
    nan_value = real(bitcast<f32>(p.nan_bits));
    return config;
}

// The grid index of each axis of flat index (tile start + c), unravelled in C order
// (`GridIndex` in src/engine/mod.rs): the tile's start (unravelled on the CPU, in 64 bits) plus
// c, added digit by digit with carry, so maps of more than 2³² configurations need no 64-bit
// integers here. The first axis needs no division: tile start + c lies inside the grid.
fn grid_index(c: u32) -> array<u32, MAX_AXES> {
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
    return idx;
}

// a · b.
fn dot(a: Vector, b: Vector) -> real {
    var s = a[0] * b[0];
    for (var i = 1u; i < N; i++) {
        s = fma(a[i], b[i], s);
    }
    return s;
}

// y − α x.
fn axpy(y: Vector, alpha: real, x: Vector) -> Vector {
    var out = y;
    for (var i = 0u; i < N; i++) {
        out[i] = fma(-alpha, x[i], y[i]);
    }
    return out;
}

// The Cholesky factor L (lower) of a symmetric positive definite M, and the inverses of its
// diagonal. M is read in its upper triangle (the planar shader fills no other).
struct Cholesky {
    l: Matrix,
    inv_diag: Vector,
}

// M = L Lᵀ (never invert M). The loops run over all N entries with a test (`if q < j`) rather
// than over a shorter range, so that they unroll.
fn cholesky(m: Matrix) -> Cholesky {
    let one: real = 1.0;
    var f: Cholesky;
    for (var j = 0u; j < N; j++) {
        var d = m[j][j];
        for (var q = 0u; q < N; q++) {
            if q < j {
                d = fma(-f.l[j][q], f.l[j][q], d);
            }
        }
        let ljj = sqrt(d);
        f.l[j][j] = ljj;
        f.inv_diag[j] = one / ljj;
        for (var i = 0u; i < N; i++) {
            if i > j {
                var s = m[j][i];
                for (var q = 0u; q < N; q++) {
                    if q < j {
                        s = fma(-f.l[i][q], f.l[j][q], s);
                    }
                }
                f.l[i][j] = s * f.inv_diag[j];
            }
        }
    }
    return f;
}

// Solves M x = v with M's Cholesky factor L and its inverse diagonal: two triangular solves, M
// never inverted.
fn solve(l: Matrix, inv_diag: Vector, v: Vector) -> Vector {
    var y = v;
    for (var i = 0u; i < N; i++) {
        var s = v[i];
        for (var q = 0u; q < N; q++) {
            if q < i {
                s = fma(-l[i][q], y[q], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    for (var k = 0u; k < N; k++) {
        let i = N - 1u - k;
        var s = y[i];
        for (var q = 0u; q < N; q++) {
            if q > i {
                s = fma(-l[q][i], y[q], s);
            }
        }
        y[i] = s * inv_diag[i];
    }
    return y;
}
