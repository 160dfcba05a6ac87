//! `drmap explore --html FILE`: one self-contained page of the starting view that opens from
//! `file://` with no server and no network. It carries the map (the NPY bytes `drmap map`
//! writes, and its `--png` picture), and at every cell of a grid of at most 128² map cells
//! (every k-th cell along each axis, both ends included) what `POST /api/eval` answers there:
//! `drmap eval`'s values (f64), the arm, every link's DRME and the hand's DME (f32, as
//! drawn). A click on the map shows the grid cell nearest to it.

use super::Explorer;
use super::api::{arm_json, eval_json, map_summary, png_bytes};
use crate::error::{Error, Result};
use crate::export::pictures::{MapPictureOptions, map_picture};
use crate::model::Model;
use crate::run::explore::{Point, map_npy, point};
use crate::slice::Slice;
use rayon::prelude::*;
use serde_json::json;

/// The most grid points along each axis.
pub const MAX_GRID: usize = 128;
/// The file stays below this size: the grid is made coarser where its data would not fit.
const BUDGET: usize = 16 << 20;

/// The grid's map indices along an axis of `steps` samples with `points` points: every cell
/// k·(steps−1)/(points−1), rounded, both ends included.
pub fn grid_indices(steps: usize, points: usize) -> Vec<usize> {
    let points = points.min(steps).max(1);
    if points == 1 {
        return vec![0];
    }
    (0..points)
        .map(|k| ((k * (steps - 1)) as f64 / (points - 1) as f64).round() as usize)
        .collect()
}

/// Bytes of one grid cell: the values (f64), the skeleton and the hand's axes, one 3×3 matrix
/// per DRME and one for the hand's DME (f32); base64 makes 4 of every 3.
fn cell_bytes(columns: usize, skeleton: usize, drmes: usize) -> usize {
    (columns * 8 + (skeleton * 3 + 9 + 9 * (drmes + 1)) * 4) * 4 / 3
}

/// The snapshot page of `explorer`'s starting view.
pub fn snapshot(explorer: &mut Explorer) -> Result<String> {
    let start = explorer.start().clone();
    let model = explorer.model().clone();
    let job = start.job_spec(&explorer.options().job).job(model.clone())?;
    if job.len() > explorer.options().max_cells {
        return Err(Error::Argument(format!(
            "the map has {} cells, more than --max-cells {}",
            job.len(),
            explorer.options().max_cells
        )));
    }
    let mut notes = Vec::new();
    let mut backend = explorer
        .options()
        .backend
        .open(&job, &mut |note| notes.push(note))?;
    let bytes = map_npy(backend.as_mut(), &job)?;
    let summary = map_summary(&bytes, &notes);
    let picture = map_picture(
        &bytes.meta,
        0,
        &bytes.values(),
        &MapPictureOptions::default(),
    )?;
    let png = png_bytes(&picture)?;

    let grid = grid(explorer, &model, &job.slice)?;
    let arm = arm_json(explorer, None)?;
    let data = json!({
        "arm": arm,
        "map": {
            "npy": base64(&bytes.npy),
            "summary": summary,
            "png": base64(&png),
            "file": format!("{}.npy", bytes.meta.maps[0].name),
        },
        "grid": grid,
    });
    let text = serde_json::to_string(&data).expect("JSON serialises");
    Ok(super::page::inline(&text))
}

/// What `POST /api/eval` answers at every cell of the grid over `slice`, as fine as the budget
/// allows: the grid's map indices along each axis, eval's columns and values (f64), and the
/// drawing ([`pack_shapes`], f32) and whether the hand is singular, cell after cell.
fn grid(explorer: &Explorer, model: &Model, slice: &Slice) -> Result<serde_json::Value> {
    let dims = slice.dims();
    let opts = explorer.index_options(model)?;
    let dir = super::api::reach_dir(explorer, model)?;
    let probe = point(model, &slice.user_config(0), &opts, &dir)?;
    let links = model.ranks().links(crate::indices::Kind::Drmm);
    let per_cell = cell_bytes(probe.columns.len(), probe.skeleton.len(), links.len());
    let mut points = MAX_GRID;
    while points > 2 && dims[0].min(points) * dims[1].min(points) * per_cell > BUDGET {
        points -= 8;
    }
    let rows = grid_indices(dims[0], points);
    let cols = grid_indices(dims[1], points);
    let cells: Vec<(usize, usize)> = rows
        .iter()
        .flat_map(|&i| cols.iter().map(move |&j| (i, j)))
        .collect();
    let evaluated: Vec<Point> = cells
        .par_iter()
        .map(|&(i, j)| {
            crate::interrupt::check()?;
            let flat = (i * dims[1] + j) as u64;
            point(model, &slice.user_config(flat), &opts, &dir)
        })
        .collect::<Result<_>>()?;
    let mut values: Vec<f64> = Vec::new();
    let mut shapes: Vec<f32> = Vec::new();
    let mut singular: Vec<u8> = Vec::new();
    for p in &evaluated {
        values.extend(&p.values);
        pack_shapes(p, &links, &mut shapes);
        singular.push(u8::from(p.hand_singular));
    }
    let unit = eval_json(explorer, model, &slice.user_config(0))?["unit"].clone();
    Ok(json!({
        "rows": rows,
        "cols": cols,
        "links": links,
        "skeleton": probe.skeleton.len(),
        "columns": probe.columns,
        "unit": unit,
        "values": base64(bytemuck::cast_slice(&values)),
        "shapes": base64(bytemuck::cast_slice(&shapes)),
        "hand_singular": base64(&singular),
    }))
}

/// A cell's drawing, as f32: the skeleton (x, y, z each), the hand's axes (3 columns), each
/// DRME of `links` as its 3×3 matrix of semi-axes times axes (columns; NaN where the hand is
/// singular), the hand's DME the same way.
fn pack_shapes(p: &Point, links: &[usize], out: &mut Vec<f32>) {
    for x in &p.skeleton {
        out.extend(x.iter().map(|&v| v as f32));
    }
    for axis in &p.hand_axes {
        out.extend(axis.iter().map(|&v| v as f32));
    }
    let matrix = |s: &crate::run::explore::Shape, out: &mut Vec<f32>| {
        for k in 0..3 {
            out.extend(s.axes[k].iter().map(|&v| (v * s.semi_axes[k]) as f32));
        }
    };
    for &j in links {
        match p.drmes.iter().find(|s| s.link == j) {
            Some(s) => matrix(s, out),
            None => out.extend([f32::NAN; 9]),
        }
    }
    match &p.hand_dme {
        Some(s) => matrix(s, out),
        None => out.extend([f32::NAN; 9]),
    }
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_examples() {
        for (text, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(text.as_bytes()), coded);
        }
    }

    #[test]
    fn the_grid_holds_both_ends_and_at_most_its_points() {
        assert_eq!(grid_indices(256, 128).len(), 128);
        let g = grid_indices(256, 128);
        assert_eq!((g[0], *g.last().unwrap()), (0, 255));
        assert!(g.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(grid_indices(64, 128), (0..64).collect::<Vec<_>>());
        assert_eq!(grid_indices(1, 128), [0]);
    }
}
