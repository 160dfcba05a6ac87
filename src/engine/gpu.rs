//! The GPU backend: `shaders/drm.wgsl` run with wgpu, one invocation per configuration.
//!
//! Set-up is kept apart from the work, as in wgpu's examples: [`GpuContext::new`] chooses the
//! adapter and creates the device; [`GpuBackend::new`] sets up a precision on such a context and
//! compiles the shader for each job [`Shape`] on first use; [`Backend::run`] computes tiles. Tiles are
//! double-buffered: tile k + 1 is dispatched before tile k is mapped and handed to the sink in
//! place, so the GPU computes while the CPU reads.
//!
//! Every GPU failure is an [`Error`]: no adapter is [`Error::NoAdapter`]; validation errors,
//! out-of-memory, failed mappings and a lost device are [`Error::Device`]. Nothing panics.

use super::cpu::{Params, TileScalar, singular_tol};
use super::lanes::Scalar;
use super::{
    Backend, BackendInfo, Job, Kind, Needs, Precision, Tile, TileData, TrigTables,
    check_closed_form,
};
use crate::error::{Error, Result};
use crate::robot::MAX_LINKS;
use crate::slice::MAX_AXES;
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// The shader text, f32 variant (`alias real = f32;`) for arms of 4 links (`const N: u32 = 4u;`).
pub const SHADER: &str = include_str!("../../shaders/drm.wgsl");

/// The one line of [`SHADER`] that sets the number of links.
pub const LINKS_LINE: &str = "const N: u32 = 4u;";

/// The one line of [`SHADER`] that names the float type.
pub const REAL_ALIAS_F32: &str = "alias real = f32;";

/// Its replacement in the f64 variant.
pub const REAL_ALIAS_F64: &str = "alias real = f64;";

/// Invocations per workgroup (`WORKGROUP_SIZE` in the shader).
pub const WORKGROUP_SIZE: u32 = 256;

/// Workgroups per dispatch dimension never exceed this (WebGPU's default limit).
pub const MAX_WORKGROUPS_PER_DIMENSION: u32 = 65535;

/// Results of one tile never exceed this many bytes, whatever the adapter allows.
pub const MAX_TILE_BYTES: u64 = 256 << 20;

/// On a software adapter (the CPU's cores, lavapipe) tiles of at most this many bytes of results:
/// they stay in the caches while the sink reads them (an 8192² map of three f32 DRMMs on lavapipe,
/// read through a staging buffer: 1.7 s in tiles of 1 M configurations, 1.9 s in tiles of 11 M).
pub const SOFTWARE_TILE_BYTES: u64 = 16 << 20;

/// `groups` workgroups as a 2-D dispatch of at most `max` per dimension: as few rows as fit, the
/// rows as short as they can be, so that fewer than one row's worth of workgroups (the surplus
/// compute a clamped configuration and store nothing) is wasted.
pub fn fold_dispatch(groups: u32, max: u32) -> (u32, u32) {
    let groups = groups.max(1);
    let y = groups.div_ceil(max.max(1));
    (groups.div_ceil(y), y)
}

/// The shader text for arms of `n` links in a precision: the [`LINKS_LINE`] says `n`, and for
/// f64 the `alias real` line is swapped; nothing else changes.
pub fn shader_source(precision: Precision, n: usize) -> String {
    let source = SHADER.replacen(LINKS_LINE, &format!("const N: u32 = {n}u;"), 1);
    match precision {
        Precision::F32 => source,
        Precision::F64 => source.replacen(REAL_ALIAS_F32, REAL_ALIAS_F64, 1),
    }
}

/// The kind code of the shader's output slots (`KIND_DRMM` …): the position in [`Kind::ALL`].
pub fn kind_code(kind: Kind) -> u32 {
    Kind::ALL
        .iter()
        .position(|&k| k == kind)
        .expect("every kind is in Kind::ALL") as u32
}

/// The integer constants of a job: the shader's `Params`, a read-only storage buffer (not a
/// uniform: lavapipe recompiles a shader on every new content of a uniform buffer it can inline).
///
/// WGSL twin: `struct Params` in `shaders/drm.wgsl` — keep in sync (the layout is tested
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
    /// k = kind_code · MAX_LINKS + link − 1 at `[k / 4][k % 4]` (`drmsi` at link 1's place).
    pub slot_of: [[u32; 4]; Kind::ALL.len() * MAX_LINKS / 4],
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

/// The shader's `divide` (twin of `mul_hi` and `divide` in shaders/drm.wgsl, step by step):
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
    kind_code(kind) as usize * MAX_LINKS + link.max(1) - 1
}

impl GpuParams {
    /// The constants of a job.
    pub fn new(job: &Job, tables: &PairedTrig) -> Result<GpuParams> {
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
            params.offset[a] = u32::try_from(tables.offset[a]).map_err(|_| {
                Error::Slice("the slice's trig tables are too large for the GPU".into())
            })?;
        }
        params.slot_of = [[NO_SLOT; 4]; Kind::ALL.len() * MAX_LINKS / 4];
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
/// WGSL twin: `struct Tile` in `shaders/drm.wgsl` — keep in sync (layout tested in `tests/gpu.rs`).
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
        let idx = job.slice.unravel(tile.start);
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
        /// WGSL twin: `struct Reals` in `shaders/drm.wgsl` — keep in sync (the layout is tested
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

/// The float types the shader runs in.
pub trait GpuScalar: Scalar + TileScalar {
    /// Its `Reals` buffer.
    type Reals: bytemuck::Pod;
    /// The `Reals` of a job's constants.
    fn reals(p: &Params<Self>) -> Self::Reals;
}

impl GpuScalar for f32 {
    type Reals = GpuReals32;
    fn reals(p: &Params<f32>) -> GpuReals32 {
        GpuReals32::new(p)
    }
}

impl GpuScalar for f64 {
    type Reals = GpuReals64;
    fn reals(p: &Params<f64>) -> GpuReals64 {
        GpuReals64::new(p)
    }
}

/// Which adapter to use. Fields left `None` fall back to the environment variables
/// `WGPU_ADAPTER_NAME` and `WGPU_BACKEND` (`vulkan`, `metal`, `dx12`, `gl`, comma-separated).
#[derive(Debug, Clone)]
pub struct GpuSelect {
    /// A case-insensitive substring of the adapter's name (`llvmpipe`, `nvidia`, …).
    pub name: Option<String>,
    /// The graphics APIs to look on.
    pub backend: Option<wgpu::Backends>,
    /// Request `SHADER_F64` where the adapter has it (default true).
    pub shader_f64: bool,
}

impl Default for GpuSelect {
    fn default() -> Self {
        GpuSelect {
            name: None,
            backend: None,
            shader_f64: true,
        }
    }
}

/// Errors the device reported outside error scopes (validation, out of memory, device loss).
type ErrorLog = Arc<Mutex<Vec<String>>>;

fn take_errors(log: &ErrorLog) -> Option<String> {
    let mut log = log.lock().unwrap_or_else(|e| e.into_inner());
    if log.is_empty() {
        None
    } else {
        Some(std::mem::take(&mut *log).join("; "))
    }
}

/// An adapter, its device and queue: what every [`GpuBackend`] on it shares.
#[derive(Debug, Clone)]
pub struct GpuContext {
    /// The adapter chosen.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Name, API and kind of the adapter.
    pub info: wgpu::AdapterInfo,
    /// The device's limits (the adapter's own).
    pub limits: wgpu::Limits,
    errors: ErrorLog,
}

/// Preference among adapters of the same request: real GPUs first, then the API.
fn preference(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    let api = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    (kind, api)
}

impl GpuContext {
    /// Chooses an adapter that can run compute shaders (a name or API in `select` or the
    /// environment narrows the choice; otherwise discrete before integrated before software)
    /// and creates its device with the adapter's own limits, `SHADER_F64` where present and
    /// asked for, and on a software adapter `MAPPABLE_PRIMARY_BUFFERS` where present (its
    /// results are then read where the shader wrote them).
    pub fn new(select: &GpuSelect) -> Result<GpuContext> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        if let Some(backends) = select.backend {
            desc.backends = backends;
        }
        let backends = desc.backends;
        let name = select
            .name
            .clone()
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
            .filter(|s| !s.is_empty());
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let describe = |a: &wgpu::Adapter| {
            let info = a.get_info();
            format!("{} ({})", info.name, info.backend)
        };
        if adapters.is_empty() {
            return Err(Error::NoAdapter(format!(
                "none found on {backends:?}; install a GPU driver (mesa-vulkan-drivers gives the \
                 software Vulkan GPU lavapipe) or use --backend cpu"
            )));
        }
        let available: Vec<String> = adapters.iter().map(describe).collect();
        let mut candidates: Vec<wgpu::Adapter> = adapters
            .into_iter()
            .filter(|a| {
                a.get_downlevel_capabilities()
                    .flags
                    .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
            })
            .filter(|a| match &name {
                Some(want) => a
                    .get_info()
                    .name
                    .to_lowercase()
                    .contains(&want.to_lowercase()),
                None => true,
            })
            .collect();
        candidates.sort_by_key(|a| preference(&a.get_info()));
        let Some(adapter) = candidates.into_iter().next() else {
            let wanted = match name {
                Some(n) => format!("none with compute shaders is named like '{n}'"),
                None => "none can run compute shaders".into(),
            };
            return Err(Error::NoAdapter(format!(
                "{wanted}; found: {}",
                available.join(", ")
            )));
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let mut features = wgpu::Features::empty();
        if select.shader_f64 && adapter.features().contains(wgpu::Features::SHADER_F64) {
            features |= wgpu::Features::SHADER_F64;
        }
        // The kernel's own time, from the device's clock, where it has one.
        if adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        // A software adapter's buffers are host memory: its results are read where the shader
        // wrote them, without a copy to a staging buffer (GpuBackend::run_typed).
        let mappable = wgpu::Features::MAPPABLE_PRIMARY_BUFFERS;
        if info.device_type == wgpu::DeviceType::Cpu && adapter.features().contains(mappable) {
            features |= mappable;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("drmap"),
            required_features: features,
            required_limits: limits.clone(),
            memory_hints: wgpu::MemoryHints::Performance,
            ..Default::default()
        }))
        .map_err(|e| Error::Device(format!("{}: {e}", describe(&adapter))))?;
        let errors: ErrorLog = Arc::default();
        let log = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            log.lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(e.to_string());
        }));
        let log = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            if reason != wgpu::DeviceLostReason::Destroyed {
                log.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push(format!("device lost ({reason:?}): {message}"));
            }
        });
        Ok(GpuContext {
            adapter,
            device,
            queue,
            info,
            limits,
            errors,
        })
    }

    /// `llvmpipe (LLVM 15.0.6, 256 bits) (vulkan)`.
    pub fn describe(&self) -> String {
        format!("{} ({})", self.info.name, self.info.backend)
    }

    /// Whether f64 shaders run on this device.
    pub fn has_f64(&self) -> bool {
        self.device.features().contains(wgpu::Features::SHADER_F64)
    }
}

/// The copy bandwidths of a GPU, bytes per second: the limit a map's readback runs against.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Bandwidth {
    /// Buffer to buffer on the device.
    pub device_copy: f64,
    /// Device to a mapped host buffer, mapping included.
    pub readback: f64,
}

impl GpuContext {
    /// Measures [`Bandwidth`] with buffers of `bytes` (best of three of each copy).
    pub fn bandwidth(&self, bytes: u64) -> Result<Bandwidth> {
        let bytes = bytes.min(self.limits.max_buffer_size) & !3;
        let buffer = |usage, label| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage,
                mapped_at_creation: false,
            })
        };
        let src = buffer(
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            "src",
        );
        let dst = buffer(
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            "dst",
        );
        let host = buffer(
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            "host",
        );
        let copy = |to: &wgpu::Buffer| -> Result<f64> {
            let started = Instant::now();
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("copy"),
                });
            encoder.copy_buffer_to_buffer(&src, 0, to, 0, bytes);
            let index = self.queue.submit([encoder.finish()]);
            self.device
                .poll(wgpu::PollType::Wait {
                    submission_index: Some(index),
                    timeout: None,
                })
                .map_err(|e| Error::Device(format!("measuring bandwidth: {e}")))?;
            if std::ptr::eq(to, &host) {
                let (tx, rx) = mpsc::channel();
                host.map_async(wgpu::MapMode::Read, .., move |r| {
                    let _ = tx.send(r);
                });
                self.device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .map_err(|e| Error::Device(format!("measuring bandwidth: {e}")))?;
                rx.recv()
                    .map_err(|_| Error::Device("the buffer was never mapped".into()))?
                    .map_err(|e| Error::Device(format!("mapping: {e}")))?;
                {
                    let view = host
                        .get_mapped_range(..)
                        .map_err(|e| Error::Device(format!("reading: {e}")))?;
                    std::hint::black_box(view[view.len() - 1]);
                }
                host.unmap();
            }
            Ok(started.elapsed().as_secs_f64())
        };
        let best = |to: &wgpu::Buffer| -> Result<f64> {
            let mut t = f64::INFINITY;
            for _ in 0..3 {
                t = t.min(copy(to)?);
            }
            Ok(bytes as f64 / t)
        };
        Ok(Bandwidth {
            device_copy: best(&dst)?,
            readback: best(&host)?,
        })
    }
}

/// Where the time of the last [`Backend::run`] went (wall clock, on the CPU side).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GpuTimings {
    /// Tiles computed.
    pub tiles: usize,
    /// Configurations computed.
    pub configs: u64,
    /// Creating and filling the buffers.
    pub setup: Duration,
    /// Blocked waiting for the GPU to finish a tile (its compute and any copy to the staging
    /// buffer, less what overlapped with the CPU's work on the previous tile).
    pub compute: Duration,
    /// Getting the mapped results ready for the sink: a view of the mapped buffer, which the
    /// sink reads in place (a copy into host memory only where the mapping is misaligned).
    pub readback: Duration,
    /// Inside the caller's sink.
    pub sink: Duration,
    /// Whether the results went through a staging buffer (else the output itself was mapped).
    pub staged: bool,
    /// The dispatches alone, by the device's timestamps (where it has `TIMESTAMP_QUERY`).
    pub kernel: Option<Duration>,
    /// The whole run.
    pub total: Duration,
}

/// Two timestamps of the device, before and after a dispatch: written into `set`, resolved into
/// `resolved` and copied to `read` to be mapped.
struct Timer {
    set: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    read: wgpu::Buffer,
}

impl Timer {
    fn new(device: &wgpu::Device) -> Timer {
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        Timer {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("dispatch timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolved: buffer(
                "timestamps",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            read: buffer(
                "timestamps read",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
        }
    }
}

/// One of the two sets of per-tile buffers.
struct Slot {
    tile: wgpu::Buffer,
    output: wgpu::Buffer,
    /// Where the results are copied to be mapped; none where `output` itself is mapped.
    staging: Option<wgpu::Buffer>,
    /// Timestamps around the dispatch, where the device has them.
    timer: Option<Timer>,
    bind_group: wgpu::BindGroup,
}

impl Slot {
    /// The buffer the host maps to read the results.
    fn readable(&self) -> &wgpu::Buffer {
        self.staging.as_ref().unwrap_or(&self.output)
    }
}

/// The GPU backend: the shader compiled for one precision on a [`GpuContext`].
#[derive(Debug)]
pub struct GpuBackend {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    limits: wgpu::Limits,
    /// A software adapter: it runs on the CPU's cores.
    software: bool,
    precision: Precision,
    /// One module per link count (the shader's `const N`), made on first use.
    modules: [Option<wgpu::ShaderModule>; MAX_LINKS + 1],
    /// One pipeline per job shape, made on first use.
    pipelines: Vec<(Shape, wgpu::ComputePipeline)>,
    errors: ErrorLog,
    tile_len: Option<usize>,
    /// Copy the results to a staging buffer even where the output itself can be mapped.
    staged: bool,
    timings: GpuTimings,
    /// Test hook: report the device lost after this many tiles.
    lose_after: Option<usize>,
}

/// What one pipeline is specialised for: the arm's number of links (the shader's `const N`, one
/// module per value) and the shader's `override` constants, the number of slice axes, the job's
/// [`Needs`] and its requested quantities. With them fixed every loop of the shader has a
/// constant trip count, every branch but the stores is decided when the pipeline is compiled,
/// and what is not requested is not computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Links of the arm.
    pub n: usize,
    /// Axes of the slice.
    pub axes: usize,
    /// Which links need which intermediate results.
    pub needs: Needs,
    /// Per kind (in [`Kind::ALL`] order), bit j−1 set where link j is requested (`drmsi`: bit 0).
    pub requested: [u32; Kind::ALL.len()],
    /// Bit a · MAX_LINKS + i − 1 set where the angle of link i varies along axis a (its entries
    /// in the trig tables along other axes are constant and need no loading per configuration).
    pub depends: u32,
}

impl Shape {
    /// The shape of a job.
    pub fn of(job: &Job) -> Shape {
        let mut requested = [0; Kind::ALL.len()];
        for q in &job.quantities {
            requested[kind_code(q.kind) as usize] |= 1 << (q.link.max(1) - 1);
        }
        let mut depends = 0;
        for (i, (_, gain)) in super::link_angles(&job.slice).iter().enumerate() {
            for a in 0..job.slice.axes.len() {
                if gain[a] != 0.0 {
                    depends |= 1 << (a * MAX_LINKS + i);
                }
            }
        }
        Shape {
            n: job.model.n(),
            axes: job.slice.axes.len(),
            needs: Needs::of(job),
            requested,
            depends,
        }
    }

    /// The values of the shader's `override` constants, by name (`REQUESTED_DRMM`, …).
    pub fn constants(&self) -> Vec<(String, f64)> {
        let Needs {
            y_dyn,
            y_kin,
            manip,
            dynmanip,
        } = self.needs;
        let mut constants = vec![
            ("AXES".to_string(), self.axes as f64),
            ("NEEDS_Y_DYN".to_string(), y_dyn.into()),
            ("NEEDS_Y_KIN".to_string(), y_kin.into()),
            ("NEEDS_MANIP".to_string(), manip.into()),
            ("NEEDS_DYNMANIP".to_string(), dynmanip.into()),
            ("DEPENDS".to_string(), self.depends.into()),
        ];
        for kind in Kind::ALL {
            let bits = self.requested[kind_code(kind) as usize];
            constants.push((
                format!("REQUESTED_{}", kind.name().to_uppercase()),
                bits.into(),
            ));
        }
        constants
    }
}

/// The shader compiled for arms of `n` links.
fn create_module(device: &wgpu::Device, precision: Precision, n: usize) -> wgpu::ShaderModule {
    let descriptor = wgpu::ShaderModuleDescriptor {
        label: Some("drm.wgsl"),
        source: wgpu::ShaderSource::Wgsl(shader_source(precision, n).into()),
    };
    // wgpu's bound on every loop (a counter that ends a loop after 2⁶⁴ turns) keeps drivers from
    // unrolling the shader's loops, so that its arrays go to memory: on lavapipe the shader runs
    // 1.7 times slower with it. Bounds checks stay on.
    let mut checks = wgpu::ShaderRuntimeChecks::checked();
    checks.force_loop_bounding = false;
    // SAFETY: `force_loop_bounding` may be off for shaders without infinite loops. Every loop of
    // shaders/drm.wgsl runs over a range fixed by a constant or an override (N, PAIRS, AXES)
    // and changes its counter only in its update step.
    #[allow(unsafe_code)]
    unsafe {
        device.create_shader_module_trusted(descriptor, checks)
    }
}

fn create_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    shape: &Shape,
) -> wgpu::ComputePipeline {
    let named = shape.constants();
    let constants: Vec<(&str, f64)> = named.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("drm"),
        layout: None,
        module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            zero_initialize_workgroup_memory: false,
        },
        cache: None,
    })
}

/// Runs `f` inside validation and out-of-memory error scopes; the first error becomes
/// [`Error::Device`], prefixed with `what`.
fn scoped<R>(device: &wgpu::Device, what: &str, f: impl FnOnce() -> R) -> Result<R> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let r = f();
    let invalid = pollster::block_on(validation.pop());
    let out_of_memory = pollster::block_on(oom.pop());
    match invalid.or(out_of_memory) {
        Some(e) => Err(Error::Device(format!("{what}: {e}"))),
        None => Ok(r),
    }
}

/// The ticks between a finished dispatch's two timestamps, from its mapped `read` buffer
/// (unmapped afterwards).
fn read_timestamps(timer: &Timer) -> Result<u64> {
    let ticks = {
        let view = timer
            .read
            .get_mapped_range(..)
            .map_err(|e| Error::Device(format!("reading the timestamps: {e}")))?;
        let stamps: [u64; 2] = bytemuck::pod_read_unaligned(&view[..16]);
        stamps[1].saturating_sub(stamps[0])
    };
    timer.read.unmap();
    Ok(ticks)
}

impl GpuBackend {
    /// The backend in `precision` on `ctx`'s device (f64 needs `SHADER_F64`). The shader is
    /// compiled for each arm size, and a pipeline made for each job [`Shape`], the first time a
    /// job of that shape runs; compile errors are [`Error::Device`] then.
    pub fn new(ctx: &GpuContext, precision: Precision) -> Result<GpuBackend> {
        if precision == Precision::F64 && !ctx.has_f64() {
            let why = if ctx.adapter.features().contains(wgpu::Features::SHADER_F64) {
                "its device was created without SHADER_F64 (GpuSelect::shader_f64 is false)"
            } else {
                "the adapter has no SHADER_F64"
            };
            return Err(Error::Argument(format!(
                "f64 is not available on the GPU {}: {why}; use --precision f32 or --backend cpu",
                ctx.describe()
            )));
        }
        Ok(GpuBackend {
            device: ctx.device.clone(),
            queue: ctx.queue.clone(),
            adapter: ctx.describe(),
            limits: ctx.limits.clone(),
            software: ctx.info.device_type == wgpu::DeviceType::Cpu,
            precision,
            modules: Default::default(),
            pipelines: Vec::new(),
            errors: ctx.errors.clone(),
            tile_len: None,
            staged: false,
            timings: GpuTimings::default(),
            lose_after: None,
        })
    }

    /// Copies the results to a staging buffer before mapping them, as on a GPU with memory of its
    /// own, even where the output buffer could be mapped itself (a software adapter).
    pub fn with_staging(mut self) -> Self {
        self.staged = true;
        self
    }

    /// A test hook: the device is reported lost (an [`Error::Device`]) when the tile after the
    /// first `tiles` would be handed over, as a GPU that goes away mid-map would.
    pub fn with_lost_device_after(mut self, tiles: usize) -> Self {
        self.lose_after = Some(tiles);
        self
    }

    /// Forces tiles of at most `n` configurations (at least 1; never above [`Self::max_tile_len`]).
    pub fn with_tile_len(mut self, n: usize) -> Self {
        self.tile_len = Some(n.max(1));
        self
    }

    /// The precision it computes in.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// The timings of the last run.
    pub fn timings(&self) -> GpuTimings {
        self.timings
    }

    /// Workgroups per dispatch dimension on this device.
    fn max_groups(&self) -> u32 {
        self.limits
            .max_compute_workgroups_per_dimension
            .min(MAX_WORKGROUPS_PER_DIMENSION)
    }

    /// The largest tile: its results (quantities × tile × bytes) fit the storage binding, the
    /// buffer size and [`MAX_TILE_BYTES`] ([`SOFTWARE_TILE_BYTES`] on a software adapter), and
    /// its workgroups a 2-D dispatch.
    pub fn max_tile_len(&self, job: &Job) -> usize {
        let per_config = (job.quantities.len().max(1) * self.precision.bytes()) as u64;
        let cap = if self.software {
            SOFTWARE_TILE_BYTES
        } else {
            MAX_TILE_BYTES
        };
        let bytes = self
            .limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
            .min(cap);
        let groups = self.max_groups() as u64;
        let by_dispatch = groups * groups * WORKGROUP_SIZE as u64;
        let len = (bytes / per_config).min(by_dispatch).min(u32::MAX as u64);
        let rounded = len / WORKGROUP_SIZE as u64 * WORKGROUP_SIZE as u64;
        if rounded == 0 {
            len.max(1) as usize
        } else {
            rounded as usize
        }
    }

    /// The pipeline for jobs of `shape`.
    fn pipeline(&mut self, shape: Shape) -> Result<wgpu::ComputePipeline> {
        if let Some((_, p)) = self.pipelines.iter().find(|(s, _)| *s == shape) {
            return Ok(p.clone());
        }
        let (device, precision) = (&self.device, self.precision);
        let module = match &self.modules[shape.n] {
            Some(m) => m.clone(),
            None => {
                let m = scoped(device, "compiling shaders/drm.wgsl", || {
                    create_module(device, precision, shape.n)
                })?;
                self.modules[shape.n] = Some(m.clone());
                m
            }
        };
        let p = scoped(device, "compiling shaders/drm.wgsl", || {
            create_pipeline(device, &module, &shape)
        })?;
        self.pipelines.push((shape, p.clone()));
        Ok(p)
    }

    fn device_errors(&self, what: &str) -> Result<()> {
        match take_errors(&self.errors) {
            Some(e) => Err(Error::Device(format!("{what}: {e}"))),
            None => Ok(()),
        }
    }

    /// Writes the tile's place and submits its dispatch and its copy to the staging buffer (if
    /// the slot has one).
    fn submit(
        &self,
        job: &Job,
        pipeline: &wgpu::ComputePipeline,
        slot: &Slot,
        tile: Tile,
    ) -> Result<wgpu::SubmissionIndex> {
        let groups = (tile.len as u64).div_ceil(WORKGROUP_SIZE as u64) as u32;
        let (groups_x, groups_y) = fold_dispatch(groups, self.max_groups());
        let place = GpuTile::new(job, tile, groups_x);
        let bytes = (job.quantities.len() * tile.len * self.precision.bytes()) as u64;
        scoped(&self.device, "dispatching a tile", || {
            self.queue
                .write_buffer(&slot.tile, 0, bytemuck::bytes_of(&place));
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("tile"),
                });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("drm"),
                    timestamp_writes: slot.timer.as_ref().map(|t| {
                        wgpu::ComputePassTimestampWrites {
                            query_set: &t.set,
                            beginning_of_pass_write_index: Some(0),
                            end_of_pass_write_index: Some(1),
                        }
                    }),
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &slot.bind_group, &[]);
                pass.dispatch_workgroups(groups_x, groups_y, 1);
            }
            if let Some(t) = &slot.timer {
                encoder.resolve_query_set(&t.set, 0..2, &t.resolved, 0);
                encoder.copy_buffer_to_buffer(&t.resolved, 0, &t.read, 0, 16);
            }
            if let Some(staging) = &slot.staging {
                encoder.copy_buffer_to_buffer(&slot.output, 0, staging, 0, bytes);
            }
            self.queue.submit([encoder.finish()])
        })
    }

    /// Waits for `index` and maps the first `bytes` of the slot's results.
    fn map(&mut self, slot: &Slot, index: wgpu::SubmissionIndex, bytes: u64) -> Result<()> {
        let started = Instant::now();
        let (tx, rx) = mpsc::channel();
        let send = |what| {
            let tx = tx.clone();
            // The receiver lives until the results arrive; a send error cannot happen.
            move |r| {
                let _ = tx.send((what, r));
            }
        };
        slot.readable()
            .map_async(wgpu::MapMode::Read, ..bytes, send("results"));
        // The timestamps were copied in the same submission: one wait serves both (a wait for
        // everything would also wait for the next tile, which is meant to run meanwhile).
        if let Some(t) = &slot.timer {
            t.read
                .map_async(wgpu::MapMode::Read, .., send("timestamps"));
        }
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| Error::Device(format!("waiting for a tile: {e}")))?;
        // The wait has run the callbacks of this submission's mappings.
        let mut mapped = 0;
        for (what, r) in rx.try_iter() {
            r.map_err(|e| Error::Device(format!("mapping the {what}: {e}")))?;
            mapped += 1;
        }
        self.device_errors("computing a tile")?;
        if mapped != 1 + slot.timer.is_some() as usize {
            return Err(Error::Device("the results were never mapped".into()));
        }
        self.timings.compute += started.elapsed();
        if let Some(t) = &slot.timer {
            let ticks = read_timestamps(t)?;
            let seconds = ticks as f64 * self.queue.get_timestamp_period() as f64 * 1e-9;
            *self.timings.kernel.get_or_insert(Duration::ZERO) += Duration::from_secs_f64(seconds);
        }
        Ok(())
    }

    /// Hands the mapped results of `tile` to `sink` where they lie (copied to `host` only if the
    /// mapping is not aligned for T), then unmaps them.
    fn hand_over<T: GpuScalar>(
        &mut self,
        slot: &Slot,
        tile: Tile,
        bytes: u64,
        host: &mut Vec<T>,
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()> {
        let started = Instant::now();
        let result = {
            let view = slot
                .readable()
                .get_mapped_range(..bytes)
                .map_err(|e| Error::Device(format!("reading the results: {e}")))?;
            let values: &[T] = match bytemuck::try_cast_slice(&view) {
                Ok(values) => values,
                Err(_) => {
                    host.clear();
                    host.resize(view.len() / std::mem::size_of::<T>(), T::default());
                    bytemuck::cast_slice_mut::<T, u8>(host.as_mut_slice()).copy_from_slice(&view);
                    host
                }
            };
            let ready = Instant::now();
            self.timings.readback += ready - started;
            let result = sink(tile, T::tile_data(values));
            self.timings.sink += ready.elapsed();
            result
        };
        slot.readable().unmap();
        result
    }

    fn run_typed<T: GpuScalar>(
        &mut self,
        job: &Job,
        tiles: &[Tile],
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()> {
        let started = Instant::now();
        self.timings = GpuTimings::default();
        let Some(longest) = tiles.iter().map(|t| t.len).max() else {
            return Ok(());
        };
        let max = self.max_tile_len(job);
        if longest > max {
            return Err(Error::Argument(format!(
                "a tile of {longest} configurations exceeds this GPU's limit of {max}"
            )));
        }
        self.device_errors("before the run")?;
        let nq = job.quantities.len();
        let trig = PairedTrig::new(&TrigTables::new(&job.slice), job.planar()?.n());
        let params = GpuParams::new(job, &trig)?;
        let table: Vec<[T; 4]> = trig.table.iter().map(|p| p.map(T::of)).collect();
        let reals = T::reals(&Params::<T>::new(job)?);
        let out_bytes = (nq * longest * self.precision.bytes()) as u64;
        let pipeline = self.pipeline(Shape::of(job))?;
        let device = &self.device;
        // Where the device allows it (software adapters: GpuContext::new), the host maps the
        // shader's output itself.
        let in_place = !self.staged
            && device
                .features()
                .contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
        let timed = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let slots = scoped(device, "creating the buffers", || {
            let storage = |label, contents: &[u8]| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: wgpu::BufferUsages::STORAGE,
                })
            };
            let params_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("params"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let reals_buffer = storage("reals", bytemuck::bytes_of(&reals));
            let trig_buffer = storage("trig", bytemuck::cast_slice(&table));
            let layout = pipeline.get_bind_group_layout(0);
            let slot = |k: usize| {
                let tile = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(["tile 0", "tile 1"][k]),
                    size: std::mem::size_of::<GpuTile>() as u64,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let output = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(["output 0", "output 1"][k]),
                    size: out_bytes,
                    usage: wgpu::BufferUsages::STORAGE
                        | if in_place {
                            wgpu::BufferUsages::MAP_READ
                        } else {
                            wgpu::BufferUsages::COPY_SRC
                        },
                    mapped_at_creation: false,
                });
                let staging = (!in_place).then(|| {
                    device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(["staging 0", "staging 1"][k]),
                        size: out_bytes,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    })
                });
                let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("drm"),
                    layout: &layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: params_buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: reals_buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: trig_buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: output.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 4,
                            resource: tile.as_entire_binding(),
                        },
                    ],
                });
                Slot {
                    tile,
                    output,
                    staging,
                    timer: timed.then(|| Timer::new(device)),
                    bind_group,
                }
            };
            [slot(0), slot(1)]
        })?;
        self.timings.setup = started.elapsed();
        self.timings.staged = !in_place;

        // Tile k + 1 is on the GPU while tile k is mapped and handed to the sink where it lies.
        let mut host: Vec<T> = Vec::new();
        let mut pending = self.submit(job, &pipeline, &slots[0], tiles[0])?;
        for (k, &tile) in tiles.iter().enumerate() {
            let next = match tiles.get(k + 1) {
                Some(&t) => Some(self.submit(job, &pipeline, &slots[(k + 1) % 2], t)?),
                None => None,
            };
            let bytes = (nq * tile.len * self.precision.bytes()) as u64;
            self.map(&slots[k % 2], pending, bytes)?;
            self.hand_over(&slots[k % 2], tile, bytes, &mut host, sink)?;
            self.timings.tiles += 1;
            self.timings.configs += tile.len as u64;
            match next {
                Some(index) => pending = index,
                None => break,
            }
        }
        self.timings.total = started.elapsed();
        Ok(())
    }
}

impl Backend for GpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "gpu".into(),
            adapter: self.adapter.clone(),
            precision: self.precision,
        }
    }

    fn readback_seconds(&self) -> Option<f64> {
        Some(self.timings.readback.as_secs_f64())
    }

    fn kernel_seconds(&self) -> Option<f64> {
        self.timings.kernel.map(|d| d.as_secs_f64())
    }

    fn tile_len(&self, job: &Job) -> usize {
        let max = self.max_tile_len(job);
        self.tile_len.map_or(max, |n| n.min(max))
    }

    fn run(
        &mut self,
        job: &Job,
        tiles: &[Tile],
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()> {
        check_closed_form(job)?;
        let mut handed = 0;
        let lose_after = self.lose_after;
        let mut sink = |tile: Tile, data: TileData<'_>| -> Result<()> {
            if lose_after == Some(handed) {
                return Err(Error::Device(format!(
                    "device lost (injected after {handed} tiles)"
                )));
            }
            handed += 1;
            sink(tile, data)
        };
        match self.precision {
            Precision::F32 => self.run_typed::<f32>(job, tiles, &mut sink),
            Precision::F64 => self.run_typed::<f64>(job, tiles, &mut sink),
        }
    }
}
