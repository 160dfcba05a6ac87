//! A map on disk (docs/outputs.md#maps): one NPY per quantity, C order, dimensions in axis order, and
//! `map.json` describing the robot, the slice, the backend and each map's min, max, NaN count
//! and peak. Tiles stream in; every file appears only once complete.

use super::atomic::write_bytes;
use super::npy::NpyStream;
use crate::error::{Error, Result};
use crate::slice::Slice;
use crate::values::{Block, Precision};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A map's cell value as [`Stats::push_run`] reads it: f32 or f64.
pub trait Cell: Copy + PartialOrd + Into<f64> {
    /// +∞.
    const INFINITY: Self;
    /// −∞.
    const NEG_INFINITY: Self;
    /// Whether the value is NaN (an undefined cell).
    fn is_nan(self) -> bool;
}

impl Cell for f32 {
    const INFINITY: f32 = f32::INFINITY;
    const NEG_INFINITY: f32 = f32::NEG_INFINITY;
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
}

impl Cell for f64 {
    const INFINITY: f64 = f64::INFINITY;
    const NEG_INFINITY: f64 = f64::NEG_INFINITY;
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
}

/// Running statistics of one map, combinable across tiles and shards in flat-index order.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Smallest finite value (None if there is none).
    pub min: Option<f64>,
    /// Largest finite value.
    pub max: Option<f64>,
    /// Number of NaN (undefined) cells.
    pub nan_count: u64,
    /// Flat index of the first cell holding the maximum.
    pub peak_index: Option<u64>,
}

impl Stats {
    /// Takes value `v` at flat index `i` (indices must arrive in increasing order).
    pub fn push(&mut self, i: u64, v: f64) {
        if v.is_nan() {
            self.nan_count += 1;
            return;
        }
        if self.min.is_none_or(|m| v < m) {
            self.min = Some(v);
        }
        if self.max.is_none_or(|m| v > m) {
            self.max = Some(v);
            self.peak_index = Some(i);
        }
    }

    /// Takes the values of a run of cells from flat index `start` on (the same as `push` for
    /// each in turn). The fold runs in independent lanes without branches, so that it
    /// vectorises: the map writer passes every value of a map through here.
    pub fn push_run<T: Cell>(&mut self, start: u64, values: &[T]) {
        const LANES: usize = 16;
        let mut lo = [T::INFINITY; LANES];
        let mut hi = [T::NEG_INFINITY; LANES];
        let mut nan = [0u64; LANES];
        let chunks = values.chunks_exact(LANES);
        let rest = chunks.remainder();
        // A NaN fails both comparisons, so it moves neither bound; it is counted instead.
        let mut take = |k: usize, v: T| {
            lo[k] = if v < lo[k] { v } else { lo[k] };
            hi[k] = if v > hi[k] { v } else { hi[k] };
            nan[k] += u64::from(v.is_nan());
        };
        for chunk in chunks {
            for (k, &v) in chunk.iter().enumerate() {
                take(k, v);
            }
        }
        for (k, &v) in rest.iter().enumerate() {
            take(k, v);
        }
        let nan_count: u64 = nan.iter().sum();
        let mut run = Stats {
            nan_count,
            ..Stats::default()
        };
        if nan_count < values.len() as u64 {
            let fold = |a: T, b: T| if b < a { b } else { a };
            let min = lo.into_iter().fold(T::INFINITY, fold);
            let max = hi
                .into_iter()
                .fold(T::NEG_INFINITY, |a, b| if b > a { b } else { a });
            run.min = Some(min.into());
            run.max = Some(max.into());
            run.peak_index = values
                .iter()
                .position(|&v| v == max)
                .map(|c| start + c as u64);
        }
        *self = self.then(run);
    }

    /// Combines with the statistics of the cells that follow.
    pub fn then(self, later: Stats) -> Stats {
        let later_wins = match (self.max, later.max) {
            (_, None) => false,
            (None, Some(_)) => true,
            (Some(a), Some(b)) => b > a,
        };
        Stats {
            min: match (self.min, later.min) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            },
            max: if later_wins { later.max } else { self.max },
            nan_count: self.nan_count + later.nan_count,
            peak_index: if later_wins {
                later.peak_index
            } else {
                self.peak_index
            },
        }
    }
}

/// The peak of a map: its value and where it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// The largest value.
    pub value: f64,
    /// Its flat (C-order) index.
    pub index: u64,
    /// Axis coordinates, degrees, in axis order.
    pub at: Vec<f64>,
}

/// One map's entry in `map.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapEntry {
    /// `drmm_2`.
    pub name: String,
    /// The NPY file beside `map.json`.
    pub file: String,
    /// Running statistics.
    pub stats: Stats,
    /// The peak, if any cell is finite.
    pub peak: Option<Peak>,
}

/// A swept axis as `map.json` describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisEntry {
    /// `q2`.
    pub name: String,
    /// First sample.
    pub from: f64,
    /// Last sample.
    pub to: f64,
    /// Samples.
    pub steps: usize,
    /// Always `deg`.
    pub unit: String,
}

/// The part of the grid a shard holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K of K/N, 1-based.
    pub index: u64,
    /// N.
    pub count: u64,
    /// First flat index it holds.
    pub start: u64,
    /// How many cells.
    pub len: u64,
}

impl Shard {
    /// Shard K of N of `total` cells: the K-th of N near-equal contiguous ranges.
    pub fn new(index: u64, count: u64, total: u64) -> Result<Shard> {
        if count == 0 || index == 0 || index > count {
            return Err(Error::Argument(format!(
                "shard {index}/{count}: expected K/N with 1 ≤ K ≤ N"
            )));
        }
        let start = (index - 1) * total / count;
        let end = index * total / count;
        Ok(Shard {
            index,
            count,
            start,
            len: end - start,
        })
    }

    /// Parses `K/N` (`--shard 2/4`) for a grid of `total` cells.
    pub fn parse(text: &str, total: u64) -> Result<Shard> {
        let bad = |why: &str| Error::Argument(format!("--shard {text}: {why}"));
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. 2/4"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        Shard::new(k, n, total)
    }
}

/// Seconds spent, for `map.json`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Computing (and, on a GPU, reading back), seconds.
    pub compute_s: f64,
    /// Writing files, seconds.
    pub write_s: f64,
    /// Wall time of the whole map, seconds.
    pub total_s: f64,
}

/// `map.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapMeta {
    /// drmap's version.
    pub drmap_version: String,
    /// The robot: a planar arm's TOML fields, or a URDF arm's file, chain and joints.
    pub robot: serde_json::Value,
    /// The generic rank of every index (absent in files of drmap 0.1, which were planar).
    #[serde(default)]
    pub ranks: Option<crate::ranks::Ranks>,
    /// Which backend computed which flat indices, where more than one did (a GPU lost mid-map
    /// under `--backend auto`, the rest on the CPU); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sources: Option<Vec<crate::values::TileSource>>,
    /// Cells of the whole grid outside the joint limits (NaN in every map unless the limits
    /// were ignored); absent for arms without limits.
    #[serde(default)]
    pub outside_limits: Option<u64>,
    /// The axes.
    pub axes: Vec<AxisEntry>,
    /// The whole slice: axes, every joint as an affine function of the axes (degrees), and the
    /// expressions as given.
    pub slice: Slice,
    /// Dimensions of every NPY (the whole grid; a shard's NPY is 1-D, its `len`).
    pub shape: Vec<u64>,
    /// Index options (rank rule, DRMSI weights and scale) and the reach direction.
    pub options: serde_json::Value,
    /// `gpu`, `cpu`, `reference`.
    pub backend: String,
    /// Adapter or CPU description.
    pub adapter: String,
    /// `f32` or `f64`.
    pub precision: Precision,
    /// Set when this is one shard of a map.
    pub shard: Option<Shard>,
    /// The maps.
    pub maps: Vec<MapEntry>,
    /// Where the time went.
    pub timings: Timings,
}

impl MapMeta {
    /// Reads `DIR/map.json`.
    pub fn load(dir: &Path) -> Result<MapMeta> {
        let path = dir.join("map.json");
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        serde_json::from_str(&text).map_err(|e| {
            Error::io(
                &path,
                std::io::Error::new(std::io::ErrorKind::InvalidData, e),
            )
        })
    }

    /// Writes `DIR/map.json` atomically.
    pub fn save(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("map metadata serialises");
        write_bytes(&dir.join("map.json"), text.as_bytes())
    }
}

/// A folder that a [`MapWriter`] created: removed again, if empty, unless the map was finished.
struct CreatedFolder(Option<PathBuf>);

impl Drop for CreatedFolder {
    fn drop(&mut self) {
        if let Some(dir) = &self.0 {
            // Fails, as it should, where anything is left in it.
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// Writes a map tile by tile. Dropped before [`MapWriter::finish`] (an error, an interrupt), it
/// removes its temporary files, and the folder too if it created it (its parents stay).
pub struct MapWriter {
    dir: PathBuf,
    streams: Vec<NpyStream>,
    stats: Vec<Stats>,
    precision: Precision,
    names: Vec<String>,
    /// Declared last, so that it is dropped after the streams' temporary files are gone.
    created: CreatedFolder,
}

impl MapWriter {
    /// Starts one NPY file per name in `dir` (created if missing), each of `shape` (the whole
    /// grid, or `[len]` for a shard).
    pub fn create(
        dir: &Path,
        names: &[String],
        shape: &[u64],
        precision: Precision,
    ) -> Result<MapWriter> {
        let created = CreatedFolder(if dir.exists() {
            None
        } else {
            Some(dir.to_path_buf())
        });
        crate::export::atomic::create_folder(dir)?;
        let streams = names
            .iter()
            .map(|name| NpyStream::create(&dir.join(format!("{name}.npy")), precision, shape))
            .collect::<Result<_>>()?;
        Ok(MapWriter {
            dir: dir.to_path_buf(),
            streams,
            stats: vec![Stats::default(); names.len()],
            precision,
            names: names.to_vec(),
            created,
        })
    }

    /// Appends the values of the configurations from flat index `start` on, one run per map
    /// (blocks must arrive in order).
    pub fn write(&mut self, start: u64, data: Block<'_>) -> Result<()> {
        let len = data.total() / self.streams.len().max(1);
        for (q, stream) in self.streams.iter_mut().enumerate() {
            let range = q * len..(q + 1) * len;
            let stats = &mut self.stats[q];
            match (data, self.precision) {
                (Block::F32(v), Precision::F32) => {
                    stats.push_run(start, &v[range.clone()]);
                    stream.append_f32(&v[range])?;
                }
                (Block::F64(v), Precision::F64) => {
                    stats.push_run(start, &v[range.clone()]);
                    stream.append_f64(&v[range])?;
                }
                _ => {
                    return Err(Error::Argument(format!(
                        "internal: tile precision differs from the map's {}",
                        self.precision.name()
                    )));
                }
            }
            // While the engine computes the next tile: `finish` then syncs only the last one.
            stream.sync_so_far()?;
        }
        Ok(())
    }

    /// Commits every NPY and writes `map.json` last: `description` completed by each map's
    /// statistics and peak, and the timings.
    /// The commit (the last buffered bytes and the renames) is counted in `write_s` and
    /// `total_s`.
    pub fn finish(mut self, description: MapMeta, mut timings: Timings) -> Result<MapMeta> {
        // From here on the folder holds finished files: it stays whatever happens.
        self.created.0 = None;
        let t = std::time::Instant::now();
        for s in self.streams {
            s.commit()?;
        }
        let commit_s = t.elapsed().as_secs_f64();
        timings.write_s += commit_s;
        timings.total_s += commit_s;
        let maps = self
            .names
            .iter()
            .zip(&self.stats)
            .map(|(name, stats)| entry_at(&description.slice, name, *stats))
            .collect();
        let meta = MapMeta {
            maps,
            timings,
            ..description
        };
        meta.save(&self.dir)?;
        Ok(meta)
    }
}

/// A map's entry with its peak located on the grid of `slice`.
pub fn entry_at(slice: &Slice, name: &str, stats: Stats) -> MapEntry {
    MapEntry {
        name: name.to_string(),
        file: format!("{name}.npy"),
        stats,
        peak: stats.peak_index.zip(stats.max).map(|(index, value)| Peak {
            value,
            index,
            at: slice.coords(index),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_combine_like_one_pass() {
        let values = [3.0, f64::NAN, 7.0, -1.0, 7.0, 2.0, f64::NAN, 9.0, 9.0];
        let mut whole = Stats::default();
        for (i, v) in values.iter().enumerate() {
            whole.push(i as u64, *v);
        }
        assert_eq!(whole.peak_index, Some(7));
        assert_eq!(
            (whole.min, whole.max, whole.nan_count),
            (Some(-1.0), Some(9.0), 2)
        );
        for cut in 0..values.len() {
            let (mut a, mut b) = (Stats::default(), Stats::default());
            for (i, v) in values.iter().enumerate() {
                if i < cut {
                    a.push(i as u64, *v)
                } else {
                    b.push(i as u64, *v)
                }
            }
            assert_eq!(a.then(b), whole, "cut at {cut}");
        }
    }

    #[test]
    fn a_run_folds_like_its_cells_one_by_one() {
        // Values on both sides of a 16-lane chunk, with NaN, ties of the maximum in different
        // lanes, infinities, and runs that are all NaN or empty.
        let mut values: Vec<f64> = (0..53).map(|i| ((i * 37) % 23) as f64 - 11.0).collect();
        values[5] = f64::NAN;
        values[40] = f64::NAN;
        values[17] = 30.0;
        values[50] = 30.0;
        values[3] = f64::NEG_INFINITY;
        let cases: Vec<Vec<f64>> = vec![
            values.clone(),
            values[..16].to_vec(),
            values[18..].to_vec(),
            vec![f64::NAN; 20],
            vec![],
            vec![f64::NEG_INFINITY; 3],
            vec![f64::INFINITY, 1.0, f64::INFINITY],
        ];
        for (n, case) in cases.iter().enumerate() {
            let (mut one, mut run, mut run32, mut one32) = Default::default();
            let start = 1000 * n as u64;
            for (i, v) in case.iter().enumerate() {
                Stats::push(&mut one, start + i as u64, *v);
                Stats::push(&mut one32, start + i as u64, *v as f32 as f64);
            }
            Stats::push_run(&mut run, start, case);
            let narrow: Vec<f32> = case.iter().map(|&v| v as f32).collect();
            Stats::push_run(&mut run32, start, &narrow);
            assert_eq!(run, one, "case {n}");
            assert_eq!(run32, one32, "case {n} in f32");
        }
        // After earlier cells, a run's equal maximum does not take the peak.
        let mut s = Stats::default();
        s.push_run(0, &[1.0f32, 30.0]);
        s.push_run(2, &values);
        assert_eq!(s.peak_index, Some(1));
    }

    #[test]
    fn shards_partition_the_grid() {
        for total in [0u64, 1, 7, 100, 179 * 179] {
            for count in 1..6 {
                let mut next = 0;
                for k in 1..=count {
                    let s = Shard::new(k, count, total).unwrap();
                    assert_eq!(s.start, next);
                    next += s.len;
                }
                assert_eq!(next, total);
            }
        }
        assert!(Shard::new(0, 4, 10).is_err() && Shard::new(5, 4, 10).is_err());
        assert_eq!(
            Shard::parse(" 2 / 4", 10).unwrap(),
            Shard::new(2, 4, 10).unwrap()
        );
        for bad in ["2", "x/4", "2/y", "5/4"] {
            assert!(Shard::parse(bad, 10).is_err(), "{bad}");
        }
    }
}
