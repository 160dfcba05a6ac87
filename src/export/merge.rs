//! Joining the shards of a map (`drmap map --shard K/N`) into the files one run writes.

use super::map::{MapEntry, MapMeta, Stats, Timings, entry_at};
use super::npy::NpyStream;
use crate::error::{Error, Result};
use crate::values::Precision;
use std::path::{Path, PathBuf};

/// Values copied per step, so memory stays bounded however large the parts.
const CHUNK: usize = 1 << 20;

/// Reads the parts' `map.json`, checks that they are the N shards of one map, each once, and
/// writes the whole map into `out`: every NPY bit for bit as one run writes it, and `map.json`.
pub fn merge(parts: &[PathBuf], out: &Path) -> Result<MapMeta> {
    if parts.is_empty() {
        return Err(Error::Merge("no part folders given".into()));
    }
    let metas: Vec<MapMeta> = parts
        .iter()
        .map(|p| MapMeta::load(p))
        .collect::<Result<_>>()?;
    let order = shard_order(parts, &metas)?;
    let first = &metas[0];
    let slice = &first.slice;
    crate::export::atomic::create_folder(out)?;
    let mut maps = Vec::new();
    for (q, name) in first.maps.iter().map(|e| &e.name).enumerate() {
        let target = out.join(format!("{name}.npy"));
        let mut stream = NpyStream::create(&target, first.precision, &first.shape)?;
        let mut stats = Stats::default();
        for &p in &order {
            copy_part(
                &parts[p].join(format!("{name}.npy")),
                metas[p].shard.expect("checked").len,
                first.precision,
                &mut stream,
            )?;
            stats = stats.then(metas[p].maps[q].stats);
        }
        stream.commit()?;
        maps.push(entry_at(slice, name, stats));
    }
    let meta = merged_meta(&metas, maps);
    meta.save(out)?;
    Ok(meta)
}

/// The parts in shard order, checked: every one a shard of the same map, each shard once, none
/// missing.
fn shard_order(parts: &[PathBuf], metas: &[MapMeta]) -> Result<Vec<usize>> {
    let first = &metas[0];
    let count = first
        .shard
        .ok_or_else(|| {
            Error::Merge(format!(
                "{} is not a shard (no 'shard' in map.json)",
                parts[0].display()
            ))
        })?
        .count;
    let mut by_index: Vec<Option<usize>> = vec![None; count as usize];
    for (p, m) in metas.iter().enumerate() {
        let shard = m
            .shard
            .ok_or_else(|| Error::Merge(format!("{} is not a shard", parts[p].display())))?;
        let same = m.robot == first.robot
            && m.slice == first.slice
            && m.options == first.options
            && m.precision == first.precision
            && m.maps
                .iter()
                .map(|e| &e.name)
                .eq(first.maps.iter().map(|e| &e.name));
        if !same || shard.count != count {
            return Err(Error::Merge(format!(
                "{} is a part of another map than {} (robot, slice, indices, precision or N differ)",
                parts[p].display(),
                parts[0].display()
            )));
        }
        let slot = &mut by_index[(shard.index - 1) as usize];
        if let Some(other) = *slot {
            return Err(Error::Merge(format!(
                "shard {}/{count} given twice: {} and {}",
                shard.index,
                parts[other].display(),
                parts[p].display()
            )));
        }
        *slot = Some(p);
    }
    let missing: Vec<String> = (0..count as usize)
        .filter(|&k| by_index[k].is_none())
        .map(|k| format!("{}/{count}", k + 1))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Merge(format!(
            "shard {} missing",
            missing.join(", ")
        )));
    }
    Ok(by_index.into_iter().map(|p| p.expect("checked")).collect())
}

/// The whole map's `map.json` from its parts': their timings summed, their backends and tile
/// sources joined.
fn merged_meta(metas: &[MapMeta], maps: Vec<MapEntry>) -> MapMeta {
    let first = &metas[0];
    let mut timings = Timings::default();
    for m in metas {
        timings.compute_s += m.timings.compute_s;
        timings.write_s += m.timings.write_s;
        timings.total_s += m.timings.total_s;
    }
    let mut backends: Vec<String> = Vec::new();
    for m in metas {
        if !backends.contains(&m.backend) {
            backends.push(m.backend.clone());
        }
    }
    // Parts that fell back to another backend say which tiles came from where: all of them.
    let sources = metas.iter().any(|m| m.sources.is_some()).then(|| {
        metas
            .iter()
            .flat_map(|m| m.sources.clone().unwrap_or_default())
            .collect()
    });
    MapMeta {
        sources,
        shard: None,
        maps,
        timings,
        backend: backends.join(","),
        ..first.clone()
    }
}

/// Appends the values of one part's NPY file, checking its type and length.
fn copy_part(path: &Path, len: u64, precision: Precision, stream: &mut NpyStream) -> Result<()> {
    let bad = |why: String| Error::Merge(format!("{}: {why}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let npy = npyz::NpyFile::new(std::io::BufReader::new(file)).map_err(|e| bad(e.to_string()))?;
    if npy.shape() != [len] {
        return Err(bad(format!(
            "shape {:?}, map.json says [{len}]",
            npy.shape()
        )));
    }
    match precision {
        Precision::F32 => copy_values::<f32>(npy, &mut |v| stream.append_f32(v), &bad),
        Precision::F64 => copy_values::<f64>(npy, &mut |v| stream.append_f64(v), &bad),
    }
}

/// Streams an NPY file's values through `append` in chunks.
fn copy_values<T: npyz::Deserialize>(
    npy: npyz::NpyFile<impl std::io::Read>,
    append: &mut dyn FnMut(&[T]) -> Result<()>,
    bad: &dyn Fn(String) -> Error,
) -> Result<()> {
    let mut data = npy.data::<T>().map_err(|e| bad(e.to_string()))?;
    let mut buf = Vec::with_capacity(CHUNK);
    loop {
        buf.clear();
        for v in data.by_ref().take(CHUNK) {
            buf.push(v.map_err(|e| bad(e.to_string()))?);
        }
        if buf.is_empty() {
            return Ok(());
        }
        crate::interrupt::check()?;
        append(&buf)?;
    }
}
