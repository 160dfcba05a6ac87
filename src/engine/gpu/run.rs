//! The work: tiles dispatched one after another, double-buffered (tile k + 1 is dispatched
//! before tile k is mapped and handed to the sink in place, so that the GPU computes while the
//! CPU reads), timed by the device's timestamps where it has them, and read back. Shared by
//! every shader: each binds its job's constant buffers first, then the results
//! (`values`) and the tile's place (`tile`, a [`GpuTile`]).

use super::context::{scoped, take_errors};
use super::layout::{GpuScalar, GpuTile};
use super::{GpuBackend, WORKGROUP_SIZE};
use crate::engine::{Job, Sink, Tile, TileData};
use crate::error::{Error, Result};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// Results of one tile never exceed this many bytes, whatever the adapter allows.
pub const MAX_TILE_BYTES: u64 = 256 << 20;

/// On a software adapter (the CPU's cores, lavapipe) tiles of at most this many bytes of
/// results: they stay in the caches while the sink reads them.
pub const SOFTWARE_TILE_BYTES: u64 = 16 << 20;

/// Workgroups per dispatch dimension never exceed this (WebGPU's default limit).
pub const MAX_WORKGROUPS_PER_DIMENSION: u32 = 65535;

/// `groups` workgroups as a 2-D dispatch of at most `max` per dimension: as few rows as fit, the
/// rows as short as they can be, so that fewer than one row's worth of workgroups (the surplus
/// compute a clamped configuration and store nothing) is wasted.
pub fn fold_dispatch(groups: u32, max: u32) -> (u32, u32) {
    let groups = groups.max(1);
    let y = groups.div_ceil(max.max(1));
    (groups.div_ceil(y), y)
}

/// A storage buffer that is constant over a job, bound at its place in the list given to
/// [`GpuBackend::run_tiles`].
pub(super) struct Input<'a> {
    /// The buffer's label.
    pub label: &'static str,
    /// Its contents.
    pub bytes: &'a [u8],
}

impl<'a> Input<'a> {
    /// The buffer `label` holding `bytes`.
    pub fn new(label: &'static str, bytes: &'a [u8]) -> Input<'a> {
        Input { label, bytes }
    }
}

/// Where the time of the last [`Backend::run`](crate::engine::Backend::run) went (wall clock, on the CPU side).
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

    /// The two slots of a run of `pipeline`: its constant `inputs`, made once and bound at 0,
    /// 1, … in both, then each slot's results (`out_bytes`, mapped where they lie if
    /// `in_place`, else copied to a staging buffer) and its tile's place.
    fn pair(
        device: &wgpu::Device,
        pipeline: &wgpu::ComputePipeline,
        inputs: &[Input<'_>],
        out_bytes: u64,
        in_place: bool,
    ) -> [Slot; 2] {
        let constants: Vec<wgpu::Buffer> = inputs
            .iter()
            .map(|input| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(input.label),
                    contents: input.bytes,
                    usage: wgpu::BufferUsages::STORAGE,
                })
            })
            .collect();
        let layout = pipeline.get_bind_group_layout(0);
        let timed = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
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
            let mut entries: Vec<wgpu::BindGroupEntry<'_>> = constants
                .iter()
                .enumerate()
                .map(|(b, buffer)| wgpu::BindGroupEntry {
                    binding: b as u32,
                    resource: buffer.as_entire_binding(),
                })
                .collect();
            entries.push(wgpu::BindGroupEntry {
                binding: constants.len() as u32,
                resource: output.as_entire_binding(),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: constants.len() as u32 + 1,
                resource: tile.as_entire_binding(),
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("job"),
                layout: &layout,
                entries: &entries,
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
                    label: Some("tile"),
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
        sink: &mut Sink<'_>,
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
            let result = sink(tile, TileData::Borrowed(T::block(values)));
            self.timings.sink += ready.elapsed();
            result
        };
        slot.readable().unmap();
        result
    }

    /// The start of a run: the timings reset, the longest tile checked against the device's
    /// limit and errors the device reported since the last run. `None`: there is nothing to do.
    pub(super) fn begin(&mut self, job: &Job, tiles: &[Tile]) -> Result<Option<usize>> {
        self.timings = GpuTimings::default();
        let Some(longest) = tiles.iter().map(|t| t.len).max() else {
            return Ok(None);
        };
        let max = self.max_tile_len(job);
        if longest > max {
            return Err(Error::Argument(format!(
                "a tile of {longest} configurations exceeds this GPU's limit of {max}"
            )));
        }
        self.device_errors("before the run")?;
        Ok(Some(longest))
    }

    /// Runs `pipeline` on `tiles` of `job` (the longest `longest` configurations), its constant
    /// `inputs` bound at 0, 1, … and then the results and the tile's place; each tile's results
    /// go to `sink` as soon as they are mapped. `started` is when the run began (its set-up
    /// counts from there).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run_tiles<T: GpuScalar>(
        &mut self,
        job: &Job,
        tiles: &[Tile],
        longest: usize,
        started: Instant,
        pipeline: &wgpu::ComputePipeline,
        inputs: &[Input<'_>],
        sink: &mut Sink<'_>,
    ) -> Result<()> {
        let nq = job.quantities.len();
        let out_bytes = (nq * longest * self.precision.bytes()) as u64;
        // Where the device allows it (software adapters: GpuContext::new), the host maps the
        // shader's output itself.
        let in_place = !self.staged
            && self
                .device
                .features()
                .contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
        let slots = scoped(&self.device, "creating the buffers", || {
            Slot::pair(&self.device, pipeline, inputs, out_bytes, in_place)
        })?;
        self.timings.setup = started.elapsed();
        self.timings.staged = !in_place;

        // Tile k + 1 is on the GPU while tile k is mapped and handed to the sink where it lies.
        let mut host: Vec<T> = Vec::new();
        let mut pending = self.submit(job, pipeline, &slots[0], tiles[0])?;
        for (k, &tile) in tiles.iter().enumerate() {
            let next = match tiles.get(k + 1) {
                Some(&t) => Some(self.submit(job, pipeline, &slots[(k + 1) % 2], t)?),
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
