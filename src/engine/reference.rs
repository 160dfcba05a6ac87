//! The reference backend: the literal f64 formulas of [`crate::indices`] at every configuration,
//! in parallel. Slow by design; the yardstick of `drmap check`.

use super::{Backend, BackendInfo, Block, Job, Precision, Sink, Tile, TileData};
use crate::error::Result;
use crate::indices::Workspace;
use nalgebra::Vector3;
use rayon::prelude::*;

/// The configuration of flat index `flat` in model units (rad or m).
pub fn config(job: &Job, flat: u64) -> Vec<f64> {
    job.model.from_user(&job.slice.user_config(flat))
}

/// Every quantity of `job` at `q` (model units), in the job's order; NaN outside the joint
/// limits unless the job ignores them.
pub fn evaluate(job: &Job, q: &[f64]) -> Result<Vec<f64>> {
    if !job.ignore_limits && !job.model.within_limits(q) {
        return Ok(vec![f64::NAN; job.quantities.len()]);
    }
    let ws = Workspace::new(&job.model, q)?;
    let indices = ws.indices(&job.opts);
    let dir = Vector3::from(job.reach_dir);
    Ok(job
        .quantities
        .iter()
        .map(|&qty| ws.value(&indices, qty, &dir))
        .collect())
}

/// The reference backend.
#[derive(Debug, Default)]
pub struct ReferenceBackend;

impl Backend for ReferenceBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "reference".into(),
            adapter: format!("CPU, {} threads, Jacobi SVD", rayon::current_num_threads()),
            precision: Precision::F64,
        }
    }

    fn tile_len(&self, _job: &Job) -> usize {
        1 << 14
    }

    fn run(&mut self, job: &Job, tiles: &[Tile], sink: &mut Sink<'_>) -> Result<()> {
        let nq = job.quantities.len();
        for &tile in tiles {
            let rows: Vec<Vec<f64>> = (0..tile.len)
                .into_par_iter()
                .map(|c| evaluate(job, &config(job, tile.start + c as u64)))
                .collect::<Result<_>>()?;
            let mut by_quantity = vec![0.0; nq * tile.len];
            for (c, row) in rows.iter().enumerate() {
                for (q, v) in row.iter().enumerate() {
                    by_quantity[q * tile.len + c] = *v;
                }
            }
            sink(tile, TileData::Borrowed(Block::F64(&by_quantity)))?;
        }
        Ok(())
    }
}
