//! The GPU backend: the shaders run with wgpu, one invocation per configuration.
//!
//! Set-up is kept apart from the work, as in wgpu's examples, and shared by every shader:
//! [`context`] chooses the adapter and creates the device ([`GpuContext::new`]); [`layout`]
//! holds the Pod twins of the shaders' buffers and packs the tables they read; [`pipeline`]
//! templates a shader's text and compiles it once per job shape ([`Shape`] for the planar
//! `shaders/planar.wgsl`, [`ChainShape`] for the spatial `shaders/spatial.wgsl`) on first use; [`run`]
//! dispatches the tiles, double-buffered, times them and reads them back.
//! [`GpuBackend::new`] sets up a precision on a context, [`Backend::run`] computes tiles.
//!
//! Every GPU failure is an [`Error`]: no adapter is [`Error::NoAdapter`]; validation errors,
//! out-of-memory, failed mappings and a lost device are [`Error::Device`]. Nothing panics.

pub mod context;
pub mod layout;
pub mod pipeline;
pub mod run;
pub mod unroll;

pub use context::{Bandwidth, GpuContext, GpuSelect};
pub use layout::{
    ChainTables, GpuChain32, GpuChain64, GpuParams, GpuReals32, GpuReals64, GpuScalar, GpuTile,
    NO_SLOT, PairedTrig, SLOTS, divide, kind_code, reciprocal, slot_index,
};
pub use pipeline::{
    CHAIN, CHAIN_JOINTS_LINE, CHAIN_SHADER, COMMON, ChainShape, LINKS_LINE, PLANAR, PipelineShape,
    REAL_ALIAS_F32, REAL_ALIAS_F64, SHADER, ShaderText, Shape, shader_source,
};
pub use run::{
    GpuTimings, MAX_TILE_BYTES, MAX_WORKGROUPS_PER_DIMENSION, SOFTWARE_TILE_BYTES, fold_dispatch,
};

use super::cpu::planar::Params;
use super::cpu::spatial::ChainParams;
use super::{
    Backend, BackendInfo, Job, Precision, Sink, Tile, TileData, TrigTables, check_closed_form,
};
use crate::error::{Error, Result};
use context::ErrorLog;
use pipeline::Pipelines;
use run::Input;
use std::time::Instant;

/// Invocations per workgroup (`WORKGROUP_SIZE` in every shader).
pub const WORKGROUP_SIZE: u32 = 256;

/// The GPU backend: the shaders compiled for one precision on a [`GpuContext`].
#[derive(Debug)]
pub struct GpuBackend {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    limits: wgpu::Limits,
    /// A software adapter: it runs on the CPU's cores.
    software: bool,
    precision: Precision,
    /// The planar shader's modules and pipelines, made on first use.
    planar: Pipelines<Shape>,
    /// The spatial shader's.
    chain: Pipelines<ChainShape>,
    errors: ErrorLog,
    tile_len: Option<usize>,
    /// Copy the results to a staging buffer even where the output itself can be mapped.
    staged: bool,
    timings: GpuTimings,
    /// Test hook: report the device lost after this many tiles.
    lose_after: Option<usize>,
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
            planar: Pipelines::default(),
            chain: Pipelines::default(),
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

    /// A job on its kind's pipeline: a planar arm on the planar shader (the trig tables and the
    /// arm's constants), any other chain on `shaders/spatial.wgsl`, the twin of
    /// [`super::cpu::spatial`] (the joint tables and the chain's constants).
    fn run_job<T: GpuScalar>(
        &mut self,
        job: &Job,
        tiles: &[Tile],
        sink: &mut Sink<'_>,
    ) -> Result<()> {
        let started = Instant::now();
        let chain = match job.planar {
            Some(_) => None,
            None => Some(ChainParams::<T>::new(job)?),
        };
        let Some(longest) = self.begin(job, tiles)? else {
            return Ok(());
        };
        // The job's constants (bound as `reals` or `chain`), its per-axis table (`trig` or
        // `joints`) and the pipeline.
        let (params, constants, table, pipeline) = match &chain {
            None => {
                let trig = PairedTrig::new(&TrigTables::new(&job.slice), job.planar()?.n());
                let reals = T::reals(&Params::<T>::new(job)?);
                let pipeline = self
                    .planar
                    .get(&self.device, self.precision, Shape::of(job))?;
                let constants = ("reals", bytemuck::bytes_of(&reals).to_vec());
                (
                    GpuParams::new(job, &trig.offset)?,
                    constants,
                    ("trig", trig.table),
                    pipeline,
                )
            }
            Some(constants) => {
                let tables = ChainTables::new(job);
                let shape = ChainShape::of(job, &tables);
                let pipeline = self.chain.get(&self.device, self.precision, shape)?;
                let constants = ("chain", bytemuck::bytes_of(&T::chain(constants)).to_vec());
                (
                    GpuParams::new(job, &tables.offset)?,
                    constants,
                    ("joints", tables.table),
                    pipeline,
                )
            }
        };
        let (table_name, rows) = table;
        let table: Vec<[T; 4]> = rows.iter().map(|e| e.map(T::of)).collect();
        let inputs = [
            Input::new("params", bytemuck::bytes_of(&params)),
            Input::new(constants.0, &constants.1),
            Input::new(table_name, bytemuck::cast_slice(&table)),
        ];
        self.run_tiles::<T>(job, tiles, longest, started, &pipeline, &inputs, sink)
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

    fn run(&mut self, job: &Job, tiles: &[Tile], sink: &mut Sink<'_>) -> Result<()> {
        // A planar arm without limits on the planar shader, every other chain on the spatial one.
        if job.planar.is_some() {
            check_closed_form(job)?;
        }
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
            Precision::F32 => self.run_job::<f32>(job, tiles, &mut sink),
            Precision::F64 => self.run_job::<f64>(job, tiles, &mut sink),
        }
    }
}
