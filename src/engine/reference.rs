//! The reference backend: the literal f64 formulas of [`crate::indices`] at every configuration,
//! in parallel. Slow by design; the yardstick of `drmap check`.

use super::{Backend, BackendInfo, Job, Kind, Precision, Tile, TileData};
use crate::error::Result;
use crate::indices::{reach, reference};
use nalgebra::Vector2;
use rayon::prelude::*;

/// Every quantity of `job` at joint angles `q` (rad), in the job's order.
pub fn evaluate(job: &Job, q: &[f64]) -> Vec<f64> {
    let idx = reference(&job.robot, q, &job.opts);
    let dir = Vector2::new(job.reach_dir[0], job.reach_dir[1]);
    job.quantities
        .iter()
        .map(|qty| {
            let j = qty.link;
            match qty.kind {
                Kind::Drmm => idx.drmm[j - 1],
                Kind::Rmm => idx.rmm[j - 1],
                Kind::Drmsi => idx.drmsi,
                Kind::Manip => idx.manip[j - 1],
                Kind::Dynmanip => idx.dynmanip[j - 1],
                Kind::Reach => reach(&job.robot, q, j, dir),
            }
        })
        .collect()
}

/// The reference backend.
#[derive(Debug, Default)]
pub struct ReferenceBackend;

impl Backend for ReferenceBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "reference".into(),
            adapter: format!(
                "CPU, {} threads, nalgebra SVD",
                rayon::current_num_threads()
            ),
            precision: Precision::F64,
        }
    }

    fn tile_len(&self, _job: &Job) -> usize {
        1 << 14
    }

    fn run(
        &mut self,
        job: &Job,
        tiles: &[Tile],
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()> {
        let nq = job.quantities.len();
        for &tile in tiles {
            let rows: Vec<Vec<f64>> = (0..tile.len)
                .into_par_iter()
                .map(|c| evaluate(job, &job.slice.config(tile.start + c as u64)))
                .collect();
            let mut planar = vec![0.0; nq * tile.len];
            for (c, row) in rows.iter().enumerate() {
                for (q, v) in row.iter().enumerate() {
                    planar[q * tile.len + c] = *v;
                }
            }
            sink(tile, TileData::F64(&planar))?;
        }
        Ok(())
    }
}
