//! Running a map job end to end: tiles from a backend streamed into NPY files and `map.json`,
//! with progress and timings. This is where the engines meet the writers: the job is described
//! for map.json here, and the tiles are handed to a writer thread, so that writing the files
//! overlaps computing the next tiles. Memory stays bounded by the tiles in flight.

use crate::engine::{Backend, BackendInfo, Job, Tile, tiles};
use crate::error::{Error, Result};
use crate::export::map::{AxisEntry, MapMeta, MapWriter, Shard, Stats, Timings, entry_at};
use crate::values::{Block, OwnedBlock, Precision};
use std::path::Path;
use std::sync::mpsc;
use std::time::Instant;

/// Tiles queued for the writer thread while the engine computes the next one: enough to ride
/// out the disk's slow moments (a sync that waits, pages the kernel must reclaim) without
/// stalling the engine, few enough that memory stays a few tiles.
const TILES_IN_FLIGHT: usize = 4;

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
    let (tile_list, total) = shard_tiles(backend, job, shard);
    let names: Vec<String> = job.quantities.iter().map(|q| q.name()).collect();
    let shape: Vec<u64> = match shard {
        Some(s) => vec![s.len],
        None => job.slice.dims().iter().map(|&d| d as u64).collect(),
    };
    let mut writer = MapWriter::create(dir, &names, &shape, info.precision)?;
    let (computed, written) = std::thread::scope(|scope| {
        let (send, receive) = mpsc::sync_channel::<(u64, OwnedBlock)>(TILES_IN_FLIGHT);
        // Written blocks come back to be filled again: the same few allocations carry every
        // tile, rather than fresh pages mapped (and faulted in) for each.
        let (give_back, recycled) = mpsc::channel::<OwnedBlock>();
        // The writer thread: owns the files until the engine is done; its busy time is write_s.
        let writing = scope.spawn(move || -> Result<(MapWriter, f64)> {
            let mut busy = 0.0;
            for (start, block) in receive {
                let t = Instant::now();
                writer.write(start, block.as_block())?;
                busy += t.elapsed().as_secs_f64();
                // The engine may be done and gone: then the block is simply freed.
                let _ = give_back.send(block);
            }
            Ok((writer, busy))
        });
        let mut done = 0;
        // Time the engine spent waiting for the writer to take a tile: not computing.
        let mut blocked = 0.0;
        let run_start = Instant::now();
        let computed = backend.run(job, &tile_list, &mut |tile, data| {
            // Here every backend stops on an interrupt: the tiles in flight are dropped, and so
            // is the writer, which removes its temporary files.
            crate::interrupt::check()?;
            // The CPU lends its buffer, which goes to the writer as it is (a written one comes
            // back in its place); a GPU's mapped results are copied.
            let block = data.into_owned(recycled.try_recv().ok());
            let t = Instant::now();
            send.send((tile.start, block))
                .map_err(|_| Error::Argument("the map writer stopped".into()))?;
            blocked += t.elapsed().as_secs_f64();
            done += tile.len as u64;
            progress(done, total);
            Ok(())
        });
        let compute_s = run_start.elapsed().as_secs_f64() - blocked;
        drop(send);
        let written = writing
            .join()
            .unwrap_or_else(|_| Err(Error::Argument("the map writer panicked".into())));
        (computed.map(|()| compute_s), written)
    });
    // The writer's own error (a full disk) explains a stopped channel better than the engine's.
    let (compute_s, (writer, busy)) = match (computed, written) {
        (_, Err(e)) | (Err(e), Ok(_)) => return Err(e),
        (Ok(c), Ok(w)) => (c, w),
    };
    // compute_s: the engine's time on the tiles (less its waits for the writer); write_s: the
    // writer thread's busy time (the final commit of the files is measured inside `finish`);
    // total_s: the wall time of the whole run.
    writer.finish(
        describe_run(backend, job, &info, shard),
        Timings {
            compute_s,
            write_s: busy,
            total_s: start.elapsed().as_secs_f64(),
        },
    )
}

/// The tiles of `job` (or of one shard of it) for `backend`, and how many cells they hold.
fn shard_tiles(backend: &dyn Backend, job: &Job, shard: Option<Shard>) -> (Vec<Tile>, u64) {
    let (first, total) = shard.map_or((0, job.len()), |s| (s.start, s.len));
    let list = tiles(total, backend.tile_len(job))
        .into_iter()
        .map(|t| Tile {
            start: t.start + first,
            len: t.len,
        })
        .collect();
    (list, total)
}

/// What map.json says of a map that `backend` has just computed: [`describe`], and where a
/// fallback took over, which backend computed which cells.
fn describe_run(
    backend: &dyn Backend,
    job: &Job,
    info: &BackendInfo,
    shard: Option<Shard>,
) -> MapMeta {
    let mut description = describe(job, info, shard);
    if backend.fell_back().is_some() {
        description.sources = backend.sources();
        let mut backends: Vec<&str> = Vec::new();
        for s in description.sources.iter().flatten() {
            if !backends.contains(&s.backend.as_str()) {
                backends.push(&s.backend);
            }
        }
        description.backend = backends.join(",");
    }
    description
}

/// A map computed in memory instead of into files (the Python module's `Arm.map`).
#[derive(Debug, Clone)]
pub struct MapValues {
    /// What map.json would say of it: the description, each map's statistics and peak, and the
    /// timings (`write_s` is 0: nothing is written).
    pub meta: MapMeta,
    /// One vector per quantity, in the job's order, each in the C order of the grid (a shard's
    /// cells only, for a shard), in the backend's precision.
    pub maps: Vec<OwnedBlock>,
}

/// Computes `job` (or one shard of it) with `backend` into memory: the values [`run_map`] would
/// write into NPY files, with the same map.json. `progress(done, total)` is called after every
/// tile; an error it returns stops the map (as does [`crate::interrupt`]) and is returned.
/// Refuses a map whose values would not fit in memory instead of aborting.
pub fn compute_map(
    backend: &mut dyn Backend,
    job: &Job,
    shard: Option<Shard>,
    progress: &mut dyn FnMut(u64, u64) -> Result<()>,
) -> Result<MapValues> {
    let start = Instant::now();
    let info = backend.info();
    let (tile_list, total) = shard_tiles(backend, job, shard);
    let count = job.quantities.len();
    let cells = usize::try_from(total).unwrap_or(usize::MAX);
    let too_big = || {
        Error::Argument(format!(
            "the map needs {:.2} GiB of memory for its {count} × {total} values, more than can \
             be allocated; compute fewer cells (a shard, a coarser grid) or write it to files \
             with drmap map",
            total as f64 * count as f64 * info.precision.bytes() as f64 / (1u64 << 30) as f64
        ))
    };
    let mut maps = Vec::with_capacity(count);
    for _ in 0..count {
        maps.push(match info.precision {
            Precision::F32 => {
                let mut v: Vec<f32> = Vec::new();
                v.try_reserve_exact(cells).map_err(|_| too_big())?;
                OwnedBlock::F32(v)
            }
            Precision::F64 => {
                let mut v: Vec<f64> = Vec::new();
                v.try_reserve_exact(cells).map_err(|_| too_big())?;
                OwnedBlock::F64(v)
            }
        });
    }
    let mut stats = vec![Stats::default(); count];
    let mut done = 0;
    backend.run(job, &tile_list, &mut |tile, data| {
        crate::interrupt::check()?;
        for (q, (map, stats)) in maps.iter_mut().zip(&mut stats).enumerate() {
            let range = q * tile.len..(q + 1) * tile.len;
            match (map, data.block()) {
                (OwnedBlock::F32(map), Block::F32(v)) => {
                    map.extend_from_slice(&v[range.clone()]);
                    stats.push_run(tile.start, &v[range]);
                }
                (OwnedBlock::F64(map), Block::F64(v)) => {
                    map.extend_from_slice(&v[range.clone()]);
                    stats.push_run(tile.start, &v[range]);
                }
                _ => {
                    return Err(Error::Argument(format!(
                        "internal: tile precision differs from the map's {}",
                        info.precision.name()
                    )));
                }
            }
        }
        done += tile.len as u64;
        progress(done, total)
    })?;
    let compute_s = start.elapsed().as_secs_f64();
    let description = describe_run(backend, job, &info, shard);
    let names = job.quantities.iter().map(|q| q.name());
    let meta = MapMeta {
        maps: names
            .zip(&stats)
            .map(|(name, stats)| entry_at(&description.slice, &name, *stats))
            .collect(),
        timings: Timings {
            compute_s,
            write_s: 0.0,
            total_s: start.elapsed().as_secs_f64(),
        },
        ..description
    };
    Ok(MapValues { meta, maps })
}

/// The arm as map.json describes it: a planar arm's TOML fields; a URDF (MJCF) arm's name, file
/// (under `urdf` or `mjcf`), chain, task and joints (name, kind, limits in degrees or metres).
pub fn describe_model(model: &crate::model::Model) -> serde_json::Value {
    match &model.source {
        crate::model::Source::Planar(robot) => serde_json::json!(robot),
        crate::model::Source::Urdf { file, base, tip }
        | crate::model::Source::Mjcf { file, base, tip } => {
            let mut arm = serde_json::json!({
                "name": model.name,
                "base": base,
                "tip": tip,
                "task": model.task,
                "joints": model.joints.iter().map(|j| serde_json::json!({
                    "name": j.name,
                    "kind": j.kind,
                    "unit": j.unit(),
                    "limits": j.limits.map(|l| l.map(|x| j.to_user(x))),
                })).collect::<Vec<_>>(),
            });
            // The file, under its format's name: "urdf" or "mjcf".
            let format = match model.source {
                crate::model::Source::Mjcf { .. } => "mjcf",
                _ => "urdf",
            };
            arm[format] = serde_json::json!(file);
            arm
        }
    }
}

/// How many cells of `job` lie outside the arm's joint limits (the cells the engines mark NaN).
/// Where every joint depends on one axis at most (the axes themselves, constants, `q3=q2/2`),
/// a cell is inside exactly when each axis' sample is inside for the joints that follow it, so
/// the count is the product of the axes' inside counts: a sum over the axes' samples instead of
/// a pass over millions of cells. Joints that mix axes are counted cell by cell.
fn outside_limits(job: &Job) -> u64 {
    let slice = &job.slice;
    let joints = &job.model.joints;
    let used = slice.axes.len();
    let deps: Vec<Vec<usize>> = slice
        .joints
        .iter()
        .map(|j| (0..used).filter(|&a| j.gain[a] != 0.0).collect())
        .collect();
    if deps.iter().any(|d| d.len() > 1) {
        return outside_limits_by_cell(job);
    }
    // A joint's value with one axis at `x` and the others at 0: user_config_into's sum, whose
    // other terms are exact zeros.
    let value = |j: usize, axis: Option<(usize, f64)>| {
        let affine = &slice.joints[j];
        let mut u = [0.0; crate::slice::MAX_AXES];
        if let Some((a, x)) = axis {
            u[a] = x;
        }
        affine.constant
            + u[..used]
                .iter()
                .zip(&affine.gain)
                .map(|(x, k)| x * k)
                .sum::<f64>()
    };
    let within = |j: usize, v: f64| match joints[j].limits {
        Some([lo, hi]) => {
            let x = joints[j].from_user(v);
            x >= lo && x <= hi
        }
        None => true,
    };
    if (0..joints.len()).any(|j| deps[j].is_empty() && !within(j, value(j, None))) {
        return job.len();
    }
    let inside: u64 = (0..used)
        .map(|a| {
            let axis = &slice.axes[a];
            let followers: Vec<usize> = (0..joints.len()).filter(|&j| deps[j] == [a]).collect();
            (0..axis.steps)
                .filter(|&k| {
                    let x = axis.value(k);
                    followers.iter().all(|&j| within(j, value(j, Some((a, x)))))
                })
                .count() as u64
        })
        .product();
    job.len() - inside
}

/// [`outside_limits`] cell by cell: each cell's configuration as `reference::config` makes it,
/// into one buffer per thread (a map has millions of cells).
fn outside_limits_by_cell(job: &Job) -> u64 {
    use rayon::prelude::*;
    let joints = &job.model.joints;
    (0..job.len())
        .into_par_iter()
        .map_init(
            || vec![0.0; joints.len()],
            |q, c| {
                job.slice.user_config_into(c, q);
                for (v, joint) in q.iter_mut().zip(joints) {
                    *v = joint.from_user(*v);
                }
                !job.model.within_limits(q)
            },
        )
        .filter(|&outside| outside)
        .count() as u64
}

/// What map.json says of a map of `job` before its results exist (no maps, no timings yet):
/// the arm, its ranks, the slice and axes, the options, the backend and the shard.
pub fn describe(job: &Job, info: &BackendInfo, shard: Option<Shard>) -> MapMeta {
    let axes = job
        .slice
        .axes
        .iter()
        .map(|a| AxisEntry {
            name: a.name(),
            from: a.from,
            to: a.to,
            steps: a.steps,
            unit: job.model.joints[a.joint].unit().into(),
        })
        .collect();
    let limited = job.model.joints.iter().any(|j| j.limits.is_some());
    let outside_limits = limited.then(|| outside_limits(job));
    MapMeta {
        sources: None,
        outside_limits,
        drmap_version: env!("CARGO_PKG_VERSION").into(),
        robot: describe_model(&job.model),
        // The hand's ranks those of the rows `--axes` takes (the units of its maps follow).
        ranks: Some(job.model.ranks().for_axes(job.opts.hand_axes)),
        axes,
        slice: job.slice.clone(),
        shape: job.slice.dims().iter().map(|&d| d as u64).collect(),
        options: serde_json::json!({
            "index": job.opts,
            "reach_dir": job.reach_dir,
            "ignore_limits": job.ignore_limits,
        }),
        backend: info.backend.clone(),
        adapter: info.adapter.clone(),
        precision: info.precision,
        shard,
        maps: Vec::new(),
        timings: Timings::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outside_count_by_axes_is_the_count_cell_by_cell() {
        use crate::run::select::JobSpec;
        let model = crate::testing::preset("panda");
        let cases: [(&[&str], &[&str]); 6] = [
            (&["q2=-10:10:5", "q4=-100:-90:4"], &["q6=90"]),
            (&["q2=-120:120:37", "q4=-190:10:23"], &["q6=90"]),
            (
                &["q2=-120:120:37", "q4=-190:10:23"],
                &["q6=q2*2", "q3=-q4/3+40"],
            ),
            (&["q1=-200:200:11", "q7=-10:10:3", "q5=0:5:2"], &["q4=-100"]),
            (&["q2=-10:10:5", "q4=-100:-90:4"], &["q6=300"]),
            (&["q2=-120:120:37", "q4=-190:10:23"], &["q6=q2+q4+200"]),
        ];
        let mut seen = Vec::new();
        for (axes, set) in cases {
            let spec = JobSpec {
                axes: axes.iter().map(|s| s.to_string()).collect(),
                set: set.iter().map(|s| s.to_string()).collect(),
                index: vec!["manip".into()],
                ..JobSpec::default()
            };
            let job = spec.job(model.clone()).unwrap();
            let count = outside_limits(&job);
            assert_eq!(count, outside_limits_by_cell(&job), "{axes:?} {set:?}");
            seen.push(count * 3 / job.len());
        }
        // the cases run from some cells outside to all of them
        assert!(seen.contains(&0) && seen.contains(&3), "{seen:?}");
    }
    use crate::engine::cpu::CpuBackend;
    use crate::engine::reference::ReferenceBackend;
    use crate::export::map::Shard;
    use crate::slice::Slice;

    /// A map of drmm and rmm over `a` × `b` cells of the paper's slice.
    fn job(a: usize, b: usize) -> Job {
        let model = crate::testing::preset("paper");
        let slice = Slice::parse(
            4,
            &[format!("q2=1:179:{a}"), format!("q4=-30:150:{b}")],
            &["q1=-q2/2".into(), "q3=-(q2+q4)/2".into()],
        )
        .unwrap();
        let quantities = crate::indices::Quantity::select(
            model.ranks(),
            &[crate::indices::Kind::Drmm, crate::indices::Kind::Rmm],
            &[],
        )
        .unwrap();
        Job::builder(model, slice)
            .quantities(quantities)
            .build()
            .unwrap()
    }

    /// The CPU twin in tiles of 37 configurations: many tiles, the last one shorter, so that
    /// the buffers the writer gives back are filled again.
    struct SmallTiles(CpuBackend);

    impl Backend for SmallTiles {
        fn info(&self) -> BackendInfo {
            self.0.info()
        }
        fn tile_len(&self, _: &Job) -> usize {
            37
        }
        fn run(
            &mut self,
            job: &Job,
            tiles: &[Tile],
            sink: &mut dyn FnMut(Tile, crate::engine::TileData<'_>) -> Result<()>,
        ) -> Result<()> {
            self.0.run(job, tiles, sink)
        }
    }

    /// The values of a map on disk, as f64.
    fn npy(path: &Path) -> Vec<f64> {
        let npy = npyz::NpyFile::new(std::fs::File::open(path).unwrap()).unwrap();
        match npy.dtype() {
            npyz::DType::Plain(t) if t.size_field() == 4 => npy
                .into_vec::<f32>()
                .unwrap()
                .into_iter()
                .map(f64::from)
                .collect(),
            _ => npy.into_vec::<f64>().unwrap(),
        }
    }

    #[test]
    fn a_map_in_memory_is_the_map_on_disk() {
        let job = job(13, 11);
        let dir = tempfile::tempdir().unwrap();
        let cpu = CpuBackend {
            precision: Precision::F32,
        };
        let shards = [None, Some(Shard::new(2, 3, job.len()).unwrap())];
        for k in 0..4 {
            let (mut one, mut small) = (cpu.clone(), SmallTiles(cpu.clone()));
            let backend: &mut dyn Backend = if k < 2 { &mut one } else { &mut small };
            let shard = shards[k % 2];
            let out = dir.path().join(k.to_string());
            let on_disk = run_map(backend, &job, &out, shard, &mut |_, _| {}).unwrap();
            let mut calls = Vec::new();
            let in_memory = compute_map(backend, &job, shard, &mut |done, total| {
                calls.push((done, total));
                Ok(())
            })
            .unwrap();
            let cells = shard.map_or(job.len(), |s| s.len);
            assert_eq!(calls.last(), Some(&(cells, cells)));
            assert_eq!(in_memory.maps.len(), job.quantities.len());
            for (entry, values) in on_disk.maps.iter().zip(&in_memory.maps) {
                let OwnedBlock::F32(values) = values else {
                    panic!("the CPU twin in f32 gives f32 values")
                };
                let from_file = npy(&out.join(&entry.file));
                assert_eq!(values.len() as u64, cells);
                let same = values
                    .iter()
                    .zip(&from_file)
                    .all(|(&a, &b)| (a as f64 == b) || (a.is_nan() && b.is_nan()));
                assert!(same, "{}", entry.name);
            }
            // the same map.json, timings aside
            let strip = |m: &MapMeta| MapMeta {
                timings: Timings::default(),
                ..m.clone()
            };
            assert_eq!(strip(&in_memory.meta), strip(&on_disk));
        }
    }

    #[test]
    fn a_progress_error_stops_the_map_and_is_returned() {
        // several tiles of the reference's 2^14 configurations
        let job = job(200, 200);
        let mut seen = 0;
        let e = compute_map(&mut ReferenceBackend, &job, None, &mut |done, _| {
            seen = done;
            Err(Error::Interrupted)
        })
        .unwrap_err();
        assert!(matches!(e, Error::Interrupted), "{e}");
        assert!(
            seen > 0 && seen < job.len(),
            "stopped after the first tile: {seen}"
        );
    }
}
