//! The CPU twins of the shaders, SIMD across configurations: [`planar`] ↔ `shaders/planar.wgsl`
//! (the planar closed form), [`spatial`] ↔ `shaders/spatial.wgsl` (any chain), what both share
//! in [`common`] ↔ `shaders/common.wgsl`, and the [`CpuBackend`] that runs a job's tiles on
//! whichever fits.

pub mod common;
pub mod lanes;
pub mod planar;
pub mod spatial;
pub mod subnormal;

use super::{
    Backend, BackendInfo, Block, Job, OwnedBlock, Precision, Sink, Tile, TileData,
    check_closed_form,
};
use crate::error::Result;
pub use common::CHUNK;
use lanes::{LANES, Scalar};

/// f32 or f64 as the values of a [`Block`].
pub trait TileScalar: Sized {
    /// Wraps computed values.
    fn block(values: &[Self]) -> Block<'_>;
    /// Wraps a buffer of them.
    fn owned(values: Vec<Self>) -> OwnedBlock;
    /// The buffer of `owned` where it holds this precision (an empty one where not).
    fn reclaim(owned: OwnedBlock) -> Vec<Self>;
}

macro_rules! tile_scalar {
    ($t:ty, $variant:ident, $other:ident) => {
        impl TileScalar for $t {
            fn block(values: &[$t]) -> Block<'_> {
                Block::$variant(values)
            }
            fn owned(values: Vec<$t>) -> OwnedBlock {
                OwnedBlock::$variant(values)
            }
            fn reclaim(owned: OwnedBlock) -> Vec<$t> {
                match owned {
                    OwnedBlock::$variant(v) => v,
                    OwnedBlock::$other(_) => Vec::new(),
                }
            }
        }
    };
}

tile_scalar!(f32, F32, F64);
tile_scalar!(f64, F64, F32);

/// Hands `buf` to `sink` as the values of `tile`, lent: a sink may keep it and leave another
/// buffer, which becomes `buf` for the next tile.
fn lend<T: TileScalar>(sink: &mut Sink<'_>, tile: Tile, buf: &mut Vec<T>) -> Result<()> {
    let mut lent = T::owned(std::mem::take(buf));
    let result = sink(tile, TileData::Lent(&mut lent));
    *buf = T::reclaim(lent);
    result
}

/// The CPU fast path as a [`Backend`].
#[derive(Debug, Clone)]
pub struct CpuBackend {
    /// f32 or f64.
    pub precision: Precision,
}

/// One of the twins, as the tile loop of [`CpuBackend`] runs it: its constants and tables,
/// made once per job, and its tile computation.
trait Twin<T> {
    /// Whatever the twin reads besides the job: its constants and its tables.
    type Input;
    /// The twin's input for `job`; an error where it cannot compute the job.
    fn input(job: &Job) -> Result<Self::Input>;
    /// Computes `tile` of `job` into `out` (quantity after quantity).
    fn compute(job: &Job, input: &Self::Input, tile: Tile, out: &mut [T]);
}

/// The planar twin ([`planar`]).
struct Planar;

impl<T: Scalar> Twin<T> for Planar {
    type Input = (planar::Params<T>, planar::Tables<T>);
    fn input(job: &Job) -> Result<Self::Input> {
        check_closed_form(job)?;
        Ok((planar::Params::new(job)?, planar::Tables::new(&job.slice)))
    }
    fn compute(job: &Job, (params, tables): &Self::Input, tile: Tile, out: &mut [T]) {
        planar::compute_tile(job, params, tables, tile, out)
    }
}

/// The spatial twin ([`spatial`]): a spatial chain, or a limited arm.
struct Spatial;

impl<T: lanes::Wide> Twin<T> for Spatial {
    type Input = (spatial::ChainParams<T>, spatial::JointTables);
    fn input(job: &Job) -> Result<Self::Input> {
        Ok((
            spatial::ChainParams::new(job)?,
            spatial::JointTables::new(job),
        ))
    }
    fn compute(job: &Job, (params, tables): &Self::Input, tile: Tile, out: &mut [T]) {
        spatial::compute_tile(job, params, tables, tile, out)
    }
}

impl CpuBackend {
    /// The tiles of `job` on twin `W`, each lent to `sink` as soon as it is computed.
    fn run_on<T: TileScalar + Default + Clone, W: Twin<T>>(
        job: &Job,
        tiles: &[Tile],
        sink: &mut Sink<'_>,
    ) -> Result<()> {
        let input = W::input(job)?;
        let mut buf = Vec::new();
        for &tile in tiles {
            // Every value is overwritten: only grow, never re-zero.
            buf.resize(job.quantities.len() * tile.len, T::default());
            W::compute(job, &input, tile, &mut buf);
            lend(sink, tile, &mut buf)?;
        }
        Ok(())
    }
}

impl Backend for CpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "cpu".into(),
            adapter: format!(
                "CPU, {} threads, {LANES}-lane packs",
                rayon::current_num_threads()
            ),
            precision: self.precision,
        }
    }

    fn tile_len(&self, job: &Job) -> usize {
        // About 8 MiB of results per tile: small enough that the map writer's thread, which
        // writes one tile while the next is computed, overlaps all but a tile's worth of work.
        ((8 << 20) / (job.quantities.len() * self.precision.bytes())).max(CHUNK)
    }

    fn run(&mut self, job: &Job, tiles: &[Tile], sink: &mut Sink<'_>) -> Result<()> {
        // A planar arm without limits on the planar twin, every other chain on the spatial one.
        match (self.precision, job.planar.is_some()) {
            (Precision::F32, true) => Self::run_on::<f32, Planar>(job, tiles, sink),
            (Precision::F64, true) => Self::run_on::<f64, Planar>(job, tiles, sink),
            (Precision::F32, false) => Self::run_on::<f32, Spatial>(job, tiles, sink),
            (Precision::F64, false) => Self::run_on::<f64, Spatial>(job, tiles, sink),
        }
    }
}
