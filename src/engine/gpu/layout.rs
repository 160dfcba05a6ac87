//! What the shaders read, laid out for them: the Pod twins of their storage-buffer structs
//! (each one's WGSL twin is named in its doc; the layouts are tested against naga's reflection
//! of the shader in `tests/gpu.rs`), the integer division they do by multiplication, and the
//! packing of the trig tables.

use super::super::cpu::TileScalar;
use super::super::cpu::common::singular_tol;
use super::super::cpu::lanes::Scalar;
use super::super::cpu::planar::Params;
use super::super::cpu::spatial::ChainParams;
use super::super::{GridIndex, Job, Kind, Tile, TrigTables, kind_index};
use crate::error::{Error, Result};
use crate::model::MAX_JOINTS;
use crate::model::planar::MAX_LINKS;
use crate::slice::MAX_AXES;

/// The kind code of the shader's output slots (`KIND_DRMM` …): the position in [`Kind::ALL`].
pub fn kind_code(kind: Kind) -> u32 {
    kind_index(kind) as u32
}

/// The integer constants of a job, the same for both shaders: their `Params`, a read-only storage buffer (not a
/// uniform: lavapipe recompiles a shader on every new content of a uniform buffer it can inline).
///
/// WGSL twin: `struct Params` in `shaders/planar.wgsl` and `shaders/spatial.wgsl` — keep in sync (the layout is tested
/// against naga's reflection of the shader in `tests/gpu.rs`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuParams {
    /// Samples along each axis (unused axes 1).
    pub dims: [u32; 4],
    /// [`reciprocal`] of each of `dims`: the shader divides by multiplying.
    pub reciprocal: [u32; 4],
    /// Where each axis' block starts in the trig table.
    pub offset: [u32; 4],
    /// The output slot of each (kind, link), [`NO_SLOT`] where it is not requested: entry
    /// k = kind_code · MAX_JOINTS + link − 1 at `[k / 4][k % 4]` (`drmsi` at link 1's place;
    /// the stride is the longest spatial chain's, the planar shader uses the first 8 links).
    pub slot_of: [[u32; 4]; SLOTS / 4],
    /// The bits of a quiet NaN (0x7fc00000), read by the shader at run time.
    pub nan_bits: u32,
    /// Padding to the struct's 16-byte alignment.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
    /// Padding.
    pub pad2: u32,
}

/// ⌊(2³² − 1) / d⌋, for d ≥ 1: with it the shader's `divide` finds ⌊c / d⌋ for every u32 c by a
/// multiplication and one correction (integer division is a loop over the lanes on SIMD drivers).
pub fn reciprocal(d: u32) -> u32 {
    u32::MAX / d.max(1)
}

/// The shader's `divide` (twin of `mul_hi` and `divide` in shaders/planar.wgsl, step by step):
/// ⌊c / d⌋ and c mod d from m = [`reciprocal`]`(d)`. With m·d > 2³² − 1 − d, the estimate
/// ⌊c·m / 2³²⌋ is ⌊c / d⌋ or one less, which the remainder shows.
pub fn divide(c: u32, d: u32, m: u32) -> (u32, u32) {
    let (a_lo, a_hi) = (c & 0xffff, c >> 16);
    let (b_lo, b_hi) = (m & 0xffff, m >> 16);
    let lo_lo = a_lo * b_lo;
    let hi_lo = a_hi * b_lo;
    let lo_hi = a_lo * b_hi;
    let hi_hi = a_hi * b_hi;
    let cross = (lo_lo >> 16) + (hi_lo & 0xffff) + lo_hi;
    let mut q = hi_hi + (hi_lo >> 16) + (cross >> 16);
    let mut r = c - q * d;
    if r >= d {
        q += 1;
        r -= d;
    }
    (q, r)
}

/// [`GpuParams::slot_of`] of a quantity that is not requested (the shader never reads it: what is
/// not requested compiles away).
pub const NO_SLOT: u32 = u32::MAX;

/// The entry of (kind, link) in [`GpuParams::slot_of`].
pub fn slot_index(kind: Kind, link: usize) -> usize {
    kind_code(kind) as usize * MAX_JOINTS + link.max(1) - 1
}

/// Entries of [`GpuParams::slot_of`]: one per kind and link of the longest chain.
pub const SLOTS: usize = Kind::ALL.len() * MAX_JOINTS;

impl GpuParams {
    /// The constants of a job.
    pub fn new(job: &Job, offset: &[usize; MAX_AXES]) -> Result<GpuParams> {
        let mut params = GpuParams {
            nan_bits: f32::NAN.to_bits(),
            dims: [1; 4],
            ..bytemuck::Zeroable::zeroed()
        };
        for (a, axis) in job.slice.axes.iter().enumerate() {
            // The shader adds grid indices with carry in u32: 2·steps must fit.
            if axis.steps >= 1 << 31 {
                return Err(Error::Slice(format!(
                    "axis {} has {} steps; the GPU takes fewer than 2³¹",
                    axis.name(),
                    axis.steps
                )));
            }
            params.dims[a] = axis.steps as u32;
            params.reciprocal[a] = reciprocal(axis.steps as u32);
        }
        for a in 0..MAX_AXES {
            params.offset[a] = u32::try_from(offset[a]).map_err(|_| {
                Error::Slice("the slice's trig tables are too large for the GPU".into())
            })?;
        }
        params.slot_of = [[NO_SLOT; 4]; SLOTS / 4];
        for (q, qty) in job.quantities.iter().enumerate() {
            let k = slot_index(qty.kind, qty.link);
            params.slot_of[k / 4][k % 4] = q as u32;
        }
        Ok(params)
    }
}

/// The trig tables as the shader reads them: the entries of links 2m + 1 and 2m + 2 side by side,
/// (cos, sin, cos, sin), one vector load per pair (the last pair of an odd arm padded with
/// (1, 0)). Software drivers load a value that differs between invocations lane by lane, one
/// vector at a time: pairs halve those loads.
#[derive(Debug, Clone)]
pub struct PairedTrig {
    /// Pairs, axis after axis, sample after sample.
    pub table: Vec<[f64; 4]>,
    /// Where each axis' block starts in `table`.
    pub offset: [usize; MAX_AXES],
}

impl PairedTrig {
    /// The pairs of `tables` for an arm of `n` links.
    pub fn new(tables: &TrigTables, n: usize) -> PairedTrig {
        let pairs = n.div_ceil(2);
        let mut table = Vec::with_capacity(tables.table.len() / n * pairs);
        let mut offset = [0; MAX_AXES];
        for a in 0..MAX_AXES {
            offset[a] = table.len();
            let end = tables
                .offset
                .get(a + 1)
                .copied()
                .unwrap_or(tables.table.len());
            let rows = (end - tables.offset[a]) / n;
            for k in 0..rows {
                let row = &tables.table[tables.offset[a] + k * n..][..n];
                for m in 0..pairs {
                    let [c0, s0] = row[2 * m];
                    let [c1, s1] = row.get(2 * m + 1).copied().unwrap_or([1.0, 0.0]);
                    table.push([c0, s0, c1, s1]);
                }
            }
        }
        PairedTrig { table, offset }
    }
}

/// Where a tile lies: the shader's per-tile storage buffer, rewritten before each dispatch.
///
/// WGSL twin: `struct Tile` in `shaders/planar.wgsl` — keep in sync (layout tested in `tests/gpu.rs`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuTile {
    /// Grid index along each axis of the tile's first configuration.
    pub start: [u32; 4],
    /// Configurations in this tile.
    pub len: u32,
    /// Workgroups along x of the folded 2-D dispatch.
    pub groups_x: u32,
    /// Padding.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
}

impl GpuTile {
    /// Tile `tile` of `job`, dispatched with `groups_x` workgroups along x.
    pub fn new(job: &Job, tile: Tile, groups_x: u32) -> GpuTile {
        let idx = GridIndex::new(&job.slice, tile.start).idx;
        let mut start = [0; 4];
        for a in 0..MAX_AXES {
            start[a] = idx[a] as u32;
        }
        GpuTile {
            start,
            len: tile.len as u32,
            groups_x,
            pad0: 0,
            pad1: 0,
        }
    }
}

macro_rules! gpu_reals {
    ($name:ident, $t:ty, $doc:literal) => {
        #[doc = $doc]
        ///
        /// WGSL twin: `struct Reals` in `shaders/planar.wgsl` — keep in sync (the layout is tested
        /// against naga's reflection of both shader variants in `tests/gpu.rs`).
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            /// lᵢ.
            pub length: [$t; MAX_LINKS],
            /// The composite-body constants of M: [`Params::arm`].
            pub arm: [$t; MAX_LINKS],
            /// [`Params::own`].
            pub own: [$t; MAX_LINKS],
            /// DRMSI weights aⱼ.
            pub weight: [$t; MAX_LINKS],
            /// DRMSI singular-value scale s.
            pub scale: $t,
            /// 64 ε: the Gram–Schmidt residual under which the hand is singular.
            pub tol: $t,
            /// Unit direction (y, z) of `reach_j(u)`.
            pub reach_dir: [$t; 2],
        }

        impl $name {
            /// From the CPU twin's constants (the same conversions, so both see the same numbers).
            pub fn new(p: &Params<$t>) -> $name {
                $name {
                    length: p.length,
                    arm: p.arm,
                    own: p.own,
                    weight: p.weight,
                    scale: p.scale,
                    tol: singular_tol::<$t>(),
                    reach_dir: p.reach_dir,
                }
            }
        }
    };
}

gpu_reals!(
    GpuReals32,
    f32,
    "The real constants of a job in f32: the shader's `Reals` storage buffer."
);
gpu_reals!(
    GpuReals64,
    f64,
    "The real constants of a job in f64: the `Reals` storage buffer of the f64 variant."
);

macro_rules! gpu_chain {
    ($name:ident, $t:ty, $doc:literal) => {
        #[doc = $doc]
        ///
        /// WGSL twin: `struct Chain` in `shaders/spatial.wgsl` — keep in sync (the layout is
        /// tested against naga's reflection of both shader variants in `tests/gpu_spatial.rs`).
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            /// [`ChainParams::rot`].
            pub rot: [[$t; 9]; MAX_JOINTS],
            /// [`ChainParams::shift`].
            pub shift: [[$t; 3]; MAX_JOINTS],
            /// [`ChainParams::com`].
            pub com: [[$t; 3]; MAX_JOINTS],
            /// [`ChainParams::inertia`].
            pub inertia: [[$t; 6]; MAX_JOINTS],
            /// [`ChainParams::total`].
            pub total: [$t; MAX_JOINTS],
            /// [`ChainParams::share`].
            pub share: [$t; MAX_JOINTS],
            /// [`ChainParams::reduced`].
            pub reduced: [$t; MAX_JOINTS],
            /// [`ChainParams::drmsi_coef`].
            pub drmsi_coef: [$t; MAX_JOINTS],
            /// [`ChainParams::armature`].
            pub armature: [$t; MAX_JOINTS],
            /// Lower limits of the joints the shader tests itself ([`ChainParams::limits`]).
            pub lower: [$t; MAX_JOINTS],
            /// Their upper limits.
            pub upper: [$t; MAX_JOINTS],
            /// [`ChainParams::tip`].
            pub tip: [$t; 3],
            /// [`ChainParams::reach_dir`].
            pub reach_dir: [$t; 3],
            /// 64 ε: [`singular_tol`].
            pub tol: $t,
        }

        impl $name {
            /// From the CPU twin's constants (the same conversions, so both see the same
            /// numbers); the integer ones go to the pipeline ([`super::ChainShape`]).
            pub fn new(p: &ChainParams<$t>) -> $name {
                let limit = |k: usize| {
                    let mut out = [0.0; MAX_JOINTS];
                    for (o, l) in out.iter_mut().zip(&p.limits) {
                        // ±∞ (no limit) stays ±∞ in the shader's precision.
                        *o = l[k] as $t;
                    }
                    out
                };
                $name {
                    rot: p.rot,
                    shift: p.shift,
                    com: p.com,
                    inertia: p.inertia,
                    total: p.total,
                    share: p.share,
                    reduced: p.reduced,
                    drmsi_coef: p.drmsi_coef,
                    armature: p.armature,
                    lower: limit(0),
                    upper: limit(1),
                    tip: p.tip,
                    reach_dir: p.reach_dir,
                    tol: singular_tol::<$t>(),
                }
            }
        }
    };
}

gpu_chain!(
    GpuChain32,
    f32,
    "The real constants of a spatial job in f32: the `Chain` storage buffer of `shaders/spatial.wgsl`."
);
gpu_chain!(
    GpuChain64,
    f64,
    "The real constants of a spatial job in f64: the `Chain` buffer of the f64 variant."
);

/// The joint tables of a spatial job as `shaders/spatial.wgsl` reads them: per axis a, sample k
/// and joint i, at `[offset[a] + k · n + i]`, (cos, sin, value, outside) of joint i's share
/// of its position along that axis — cos and sin of a revolute joint's share, the share in model
/// units (rad or m; the constant folded into axis 0), and 1 where the joint is outside its
/// limits at this sample, for a joint whose position varies along this axis alone (or along
/// none, on axis 0). That flag is decided here in f64, on the position exactly as
/// [`crate::slice::Slice::user_config`] and the reference compute it, so that the GPU's NaN cells
/// are the reference's; a limited joint that varies along several axes is tested by the shader
/// on the sum of its shares ([`ChainTables::tested_in_shader`]).
#[derive(Debug, Clone)]
pub struct ChainTables {
    /// The entries, axis after axis, sample after sample, joint after joint.
    pub table: Vec<[f64; 4]>,
    /// Where each axis' block starts in `table`.
    pub offset: [usize; MAX_AXES],
    /// Bit i: joint i is limited and varies along two or more axes (`LIMITED` in the shader).
    pub tested_in_shader: u32,
}

/// The axes along which joint i's position varies in `job`'s slice, as bits.
pub fn joint_axes(job: &Job, i: usize) -> u32 {
    let joint = &job.slice.joints[i];
    (0..job.slice.axes.len())
        .filter(|&a| joint.gain[a] != 0.0)
        .fold(0, |bits, a| bits | 1 << a)
}

impl ChainTables {
    /// The tables of a spatial job.
    pub fn new(job: &Job) -> ChainTables {
        let slice = &job.slice;
        let n = slice.n;
        let limited = |i: usize| !job.ignore_limits && job.model.joints[i].limits.is_some();
        let mut tested_in_shader = 0;
        // The one axis whose samples carry joint i's limit flag, if any.
        let flag_axis: Vec<Option<usize>> = (0..n)
            .map(|i| {
                let axes = joint_axes(job, i);
                if !limited(i) {
                    None
                } else if axes == 0 {
                    Some(0)
                } else if axes.count_ones() == 1 {
                    Some(axes.trailing_zeros() as usize)
                } else {
                    tested_in_shader |= 1 << i;
                    None
                }
            })
            .collect();
        let mut table = Vec::new();
        let mut offset = [0; MAX_AXES];
        for (a, axis) in slice.axes.iter().enumerate() {
            offset[a] = table.len();
            for k in 0..axis.steps {
                let u = axis.value(k);
                for (i, joint) in slice.joints.iter().enumerate() {
                    let model_joint = &job.model.joints[i];
                    let part = joint.gain[a] * u + if a == 0 { joint.constant } else { 0.0 };
                    let share = model_joint.from_user(part);
                    let (sin, cos) = share.sin_cos();
                    let outside = flag_axis[i] == Some(a) && {
                        let value = model_joint.from_user(joint.constant + joint.gain[a] * u);
                        let [lo, hi] = model_joint.limits.unwrap_or([f64::NEG_INFINITY; 2]);
                        !(value >= lo && value <= hi)
                    };
                    table.push([cos, sin, share, if outside { 1.0 } else { 0.0 }]);
                }
            }
        }
        for a in slice.axes.len()..MAX_AXES {
            offset[a] = table.len();
        }
        ChainTables {
            table,
            offset,
            tested_in_shader,
        }
    }
}

/// The float types the shaders run in.
pub trait GpuScalar: Scalar + TileScalar {
    /// Its `Reals` buffer (the planar shader).
    type Reals: bytemuck::Pod;
    /// Its `Chain` buffer (the spatial shader).
    type Chain: bytemuck::Pod;
    /// The `Reals` of a job's constants.
    fn reals(p: &Params<Self>) -> Self::Reals;
    /// The `Chain` of a spatial job's constants.
    fn chain(p: &ChainParams<Self>) -> Self::Chain;
}

macro_rules! gpu_scalar {
    ($t:ty, $reals:ident, $chain:ident) => {
        impl GpuScalar for $t {
            type Reals = $reals;
            type Chain = $chain;
            fn reals(p: &Params<$t>) -> $reals {
                $reals::new(p)
            }
            fn chain(p: &ChainParams<$t>) -> $chain {
                $chain::new(p)
            }
        }
    };
}

gpu_scalar!(f32, GpuReals32, GpuChain32);
gpu_scalar!(f64, GpuReals64, GpuChain64);
