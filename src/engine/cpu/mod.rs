//! The CPU twins of the shaders, SIMD across configurations: [`planar`] ↔ `shaders/planar.wgsl`
//! (the planar closed form), [`spatial`] ↔ `shaders/spatial.wgsl` (any chain), and the
//! [`CpuBackend`] that runs a job's tiles on whichever fits.

pub mod lanes;
pub mod planar;
pub mod spatial;
pub mod subnormal;

use super::{
    Backend, BackendInfo, Block, Job, OwnedBlock, Precision, Tile, TileData, check_closed_form,
};
use crate::error::Result;
use lanes::{LANES, Scalar};

/// Configurations a worker takes at a time (a multiple of [`LANES`]).
pub const CHUNK: usize = 1024;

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
fn lend<T: TileScalar>(
    sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    tile: Tile,
    buf: &mut Vec<T>,
) -> Result<()> {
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

impl CpuBackend {
    /// A spatial chain (or a limited arm) on the spatial closed form ([`spatial`]).
    fn run_chain<T: lanes::Wide + TileScalar>(
        job: &Job,
        tiles: &[Tile],
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()> {
        let params = spatial::ChainParams::<T>::new(job)?;
        let tables = spatial::JointTables::new(job);
        let mut buf = Vec::new();
        for &tile in tiles {
            buf.resize(job.quantities.len() * tile.len, T::default());
            spatial::compute_tile(job, &params, &tables, tile, &mut buf);
            lend(sink, tile, &mut buf)?;
        }
        Ok(())
    }

    fn run_typed<T: Scalar + TileScalar>(
        job: &Job,
        tiles: &[Tile],
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()> {
        let params = planar::Params::<T>::new(job)?;
        let tables = planar::Tables::<T>::new(&job.slice);
        let mut buf = Vec::new();
        for &tile in tiles {
            // Every value is overwritten: only grow, never re-zero.
            buf.resize(job.quantities.len() * tile.len, T::default());
            planar::compute_tile(job, &params, &tables, tile, &mut buf);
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

    fn run(
        &mut self,
        job: &Job,
        tiles: &[Tile],
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()> {
        if job.planar.is_none() {
            return match self.precision {
                Precision::F32 => Self::run_chain::<f32>(job, tiles, sink),
                Precision::F64 => Self::run_chain::<f64>(job, tiles, sink),
            };
        }
        check_closed_form(job)?;
        match self.precision {
            Precision::F32 => Self::run_typed::<f32>(job, tiles, sink),
            Precision::F64 => Self::run_typed::<f64>(job, tiles, sink),
        }
    }
}
