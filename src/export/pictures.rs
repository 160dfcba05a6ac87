//! Pictures of a map folder: a heatmap beside each NPY of a 2-axis map, a line plot for a 1-axis
//! map (what `drmap map --png` writes), and the physical unit of each index for their labels.

use crate::error::{Error, Result};
use crate::export::map::MapMeta;
use crate::export::plot::{
    Colormap, HeatmapOptions, LegendPosition, LinePlotOptions, MapAxis, Peak, Series, palette,
    render_heatmap, render_lines, save_png,
};
use crate::ranks::Ranks;
use crate::values::Precision;
use image::RgbImage;
use serde::Serialize;
use std::path::Path;

/// One picture written.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// The file, relative to the output folder.
    pub file: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// What it shows.
    pub caption: String,
}

/// The unit of a map named `drmm_2`, `rmm_1`, `manip_3`, `reach_2`, `manip_minsv_7`, … on an
/// n-link arm (torques in N m, lengths in m; a product of r singular values carries the r-th
/// power, one singular value the first). Empty for `drmsi`, whose terms mix areas and lengths,
/// and for an `invcond`, a ratio of two singular values.
pub fn unit_of(name: &str, ranks: &Ranks) -> String {
    let (kind, link) = match name.rsplit_once('_') {
        Some((k, l)) if l.parse::<usize>().is_ok() => (k, l.parse::<usize>().unwrap_or(1)),
        _ => (name, 0),
    };
    // `drmm_minsv` is one of the DRMM's singular values, `drmm_invcond` a ratio of two.
    let (kind, measure) = kind.split_once('_').unwrap_or((kind, ""));
    if measure == "invcond" {
        return String::new();
    }
    let acc = "m s⁻²/(N m)";
    // r as a superscript (m³, not (m)^3).
    let raised = |r: usize| -> String {
        r.to_string()
            .chars()
            .map(|d| ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'][d as usize - '0' as usize])
            .collect()
    };
    let power = |base: &str, r: usize| match r {
        0 => "1".to_string(),
        1 => base.to_string(),
        r if base == "m" => format!("m{}", raised(r)),
        r => format!("({base}){}", raised(r)),
    };
    // The rank of this link's index (0 where there is none).
    let rank = |of: &[usize]| match measure {
        "minsv" => 1,
        _ => of.get(link.wrapping_sub(1)).copied().unwrap_or(0),
    };
    match kind {
        "drmm" => power(acc, rank(&ranks.drmm)),
        "rmm" => power("m", rank(&ranks.rmm)),
        "manip" => power("m", rank(&ranks.manip)),
        "dynmanip" => power(acc, rank(&ranks.dynmanip)),
        "reach" => acc.to_string(),
        _ => String::new(),
    }
}

/// The values of map `k` of the map folder `dir`, as f64 in C order.
pub fn read_map(dir: &Path, meta: &MapMeta, k: usize) -> Result<Vec<f64>> {
    let entry = &meta.maps[k];
    let path = dir.join(&entry.file);
    let bad = |why: String| {
        Error::io(
            &path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, why),
        )
    };
    let file = std::fs::File::open(&path).map_err(|e| Error::io(&path, e))?;
    let npy = npyz::NpyFile::new(std::io::BufReader::new(file)).map_err(|e| bad(e.to_string()))?;
    let expected: u64 = meta.shape.iter().product();
    if npy.shape().iter().product::<u64>() != expected {
        return Err(bad(format!(
            "shape {:?}, map.json says {:?}",
            npy.shape(),
            meta.shape
        )));
    }
    let values: std::result::Result<Vec<f64>, _> = match meta.precision {
        Precision::F32 => npy
            .data::<f32>()
            .map_err(|e| bad(e.to_string()))?
            .map(|v| v.map(f64::from))
            .collect(),
        Precision::F64 => npy.data::<f64>().map_err(|e| bad(e.to_string()))?.collect(),
    };
    values.map_err(|e| bad(e.to_string()))
}

/// How [`map_pictures`] draws maps.
#[derive(Debug, Clone, PartialEq)]
pub struct MapPictureOptions {
    /// Colour map of heatmaps.
    pub colormap: Colormap,
    /// Colour heatmaps by log10 of the values.
    pub log: bool,
    /// Clip the heatmap colour range to these percentiles.
    pub clip_percentiles: Option<(f64, f64)>,
    /// Plot area [width, height] in px (`None`: the default of each kind of plot).
    pub plot_size: Option<[u32; 2]>,
}

impl Default for MapPictureOptions {
    fn default() -> MapPictureOptions {
        MapPictureOptions {
            colormap: Colormap::Viridis,
            log: false,
            clip_percentiles: None,
            plot_size: None,
        }
    }
}

/// Draws every map of the map folder `dir` (described by `meta`) as `NAME.png` beside its NPY:
/// a heatmap with its peak marked for a 2-axis map, a line plot for a 1-axis map. Refuses 3-axis
/// maps and shards. Returns the pictures written (file names relative to `dir`).
pub fn map_pictures(dir: &Path, meta: &MapMeta, opts: &MapPictureOptions) -> Result<Vec<Figure>> {
    if meta.shard.is_some() {
        return Err(Error::Argument(
            "a shard holds part of a map: draw the merged map (drmap merge) instead".into(),
        ));
    }
    let mut figures = Vec::new();
    for (k, entry) in meta.maps.iter().enumerate() {
        let values = read_map(dir, meta, k)?;
        let img = map_picture(meta, k, &values, opts)?;
        let file = format!("{}.png", entry.name);
        save_png(&img, &dir.join(&file))?;
        figures.push(Figure {
            file,
            width: img.width(),
            height: img.height(),
            caption: format!(
                "{} over {}",
                entry.name,
                meta.axes
                    .iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(" × ")
            ),
        });
    }
    Ok(figures)
}

/// The picture of map `k` of `meta`, whose values are `values`: a line plot over one axis, a
/// heatmap with its peak marked over two; refused for more.
pub fn map_picture(
    meta: &MapMeta,
    k: usize,
    values: &[f64],
    opts: &MapPictureOptions,
) -> Result<RgbImage> {
    let entry = &meta.maps[k];
    let (title, value_label) = labels(meta, &entry.name);
    Ok(match meta.axes.as_slice() {
        [a] => {
            let x: Vec<f64> = meta.slice.axes[0..1]
                .iter()
                .flat_map(|ax| (0..ax.steps).map(|i| ax.value(i)))
                .collect();
            render_lines(
                &[Series::new(entry.name.clone(), x, values.to_vec()).with_color(palette(0))],
                &LinePlotOptions {
                    title,
                    x_label: format!("{} [deg]", a.name),
                    y_label: value_label,
                    x_degrees: true,
                    legend: LegendPosition::Hidden,
                    plot_size: opts.plot_size.unwrap_or([640, 400]),
                    ..LinePlotOptions::default()
                },
            )
        }
        [a, b] => {
            let x = MapAxis::degrees(format!("{} [deg]", a.name), a.from, a.to);
            let y = MapAxis::degrees(format!("{} [deg]", b.name), b.from, b.to);
            let dims = [a.steps, b.steps];
            let peak = Peak::of_map(values, dims, &x, &y);
            render_heatmap(
                values,
                dims,
                &HeatmapOptions {
                    x,
                    y,
                    title,
                    colorbar_label: value_label,
                    colormap: opts.colormap,
                    log: opts.log,
                    clip_percentiles: opts.clip_percentiles,
                    peak,
                    plot_size: opts.plot_size,
                    ..HeatmapOptions::default()
                },
            )
        }
        axes => {
            return Err(Error::Argument(format!(
                "a map of {} axes cannot be drawn as one picture (1 or 2 axes)",
                axes.len()
            )));
        }
    })
}

/// The title of map `name` of `meta` and the label of its values (with the index's unit).
fn labels(meta: &MapMeta, name: &str) -> (String, String) {
    let robot = meta
        .robot
        .get("name")
        .and_then(|v| v.as_str())
        .unwrap_or("robot");
    let ranks = meta.ranks.clone().unwrap_or_else(|| {
        Ranks::planar(
            meta.robot
                .get("links")
                .and_then(|v| v.as_array())
                .map_or(4, |a| a.len()),
        )
    });
    let fixed = if meta.slice.set.is_empty() {
        String::new()
    } else {
        format!("; {}", meta.slice.set.join(", "))
    };
    let scale = meta
        .options
        .pointer("/index/scale")
        .and_then(|v| v.as_f64())
        .unwrap_or(1.0);
    let unit = unit_of(name, &ranks);
    let value_label = if name == "drmsi" {
        format!("drmsi (s = {})", sig(scale, 6))
    } else if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    };
    (format!("{name}, {robot} arm{fixed}"), value_label)
}

/// `v` with `digits` significant digits, without trailing zeros.
pub(crate) fn sig(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if (-3..6).contains(&e) {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{:.*e}", digits.saturating_sub(1), v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_carry_their_rank_as_a_superscript() {
        let ranks = Ranks {
            n: 7,
            task: 3,
            drmm: vec![0, 2, 3, 3, 3, 3],
            rmm: vec![0, 2, 3, 3, 3, 3],
            manip: vec![1, 2, 3, 3, 3, 3, 3],
            dynmanip: vec![1, 2, 3, 3, 3, 3, 3],
            hand_axes: [3, 3],
        };
        assert_eq!(unit_of("manip_1", &ranks), "m");
        assert_eq!(unit_of("manip_2", &ranks), "m²");
        assert_eq!(unit_of("manip_5", &ranks), "m³");
        assert_eq!(unit_of("dynmanip_5", &ranks), "(m s⁻²/(N m))³");
        assert_eq!(unit_of("drmm_2", &ranks), "(m s⁻²/(N m))²");
        assert_eq!(unit_of("reach_2", &ranks), "m s⁻²/(N m)");
        assert_eq!(unit_of("drmsi", &ranks), "");
        assert_eq!(unit_of("drmm_minsv_3", &ranks), "m s⁻²/(N m)");
        assert_eq!(unit_of("manip_minsv_5", &ranks), "m");
        assert_eq!(unit_of("manip_invcond_5", &ranks), "");
    }
}
