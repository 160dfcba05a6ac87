//! Running a map job end to end: tiles from a backend streamed into NPY files and `map.json`,
//! with progress and timings. Memory stays bounded by the tiles in flight, however large the map.

use crate::engine::{Backend, Job, Tile, tiles};
use crate::error::Result;
use crate::export::map::{MapMeta, MapWriter, Shard, Timings};
use std::path::Path;
use std::time::Instant;

/// Computes `job` (or one shard of it) with `backend` into `dir`. `progress(done, total)` is
/// called after every tile.
pub fn run_map(
    backend: &mut dyn Backend,
    job: &Job,
    dir: &Path,
    shard: Option<Shard>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<MapMeta> {
    let start = Instant::now();
    let info = backend.info();
    let (first, total) = shard.map_or((0, job.len()), |s| (s.start, s.len));
    let tile_list: Vec<Tile> = tiles(total, backend.tile_len(job))
        .into_iter()
        .map(|t| Tile {
            start: t.start + first,
            len: t.len,
        })
        .collect();
    let mut writer = MapWriter::create(dir, job, info.precision, shard)?;
    let mut write_s = 0.0;
    let mut done = 0;
    backend.run(job, &tile_list, &mut |tile, data| {
        // Here every backend stops on an interrupt: the tiles in flight are dropped, and so is
        // the writer, which removes its temporary files.
        crate::interrupt::check()?;
        let t = Instant::now();
        writer.write(tile, data)?;
        write_s += t.elapsed().as_secs_f64();
        done += tile.len as u64;
        progress(done, total);
        Ok(())
    })?;
    let t = Instant::now();
    let total_s = start.elapsed().as_secs_f64();
    let timings = Timings {
        compute_s: total_s - write_s,
        write_s: write_s + t.elapsed().as_secs_f64(),
        total_s,
    };
    writer.finish(job, &info, timings)
}
