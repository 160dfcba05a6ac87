//! The maps of Figs. 5 and 7 ([`fig5_fig7_maps`]), written under `maps/`, and the table of
//! their peaks on the paper's 1° grid beside the paper's ([`peak_table`]).

use super::summary::PeakRow;
use super::{PAPER_DRMM_PEAK, PAPER_GRID, PAPER_RMM_PEAK, PaperOptions, line_slice, presets};
use crate::error::{Error, Result};
use crate::export::map::MapMeta;
use crate::export::pictures::{read_map, unit_of};
use crate::indices::Ranks;
use crate::model::planar::Robot;
use crate::run::map::run_map;
use crate::run::{Backend, Job, Kind, Quantity};
use crate::slice::{Axis, Slice};
use std::path::Path;

/// The maps of Figs. 5 and 7 as [`fig5_fig7_maps`] wrote them.
pub(super) struct PaperMaps {
    /// Per preset of [`presets`]: the Fig. 5 map at the chosen resolution (its folder, relative
    /// to the output folder, and its metadata).
    pub fine: Vec<(String, MapMeta)>,
    /// Per preset: the Fig. 5 map on the paper's 1° grid.
    pub grid: Vec<MapMeta>,
    /// The axis of the Fig. 7 line (q2 on the 1° grid at q4 = `opts.q4`).
    pub reach_axis: Axis,
    /// (DRME)z = reach₂(z) along it.
    pub reach_values: Vec<f64>,
    /// Every map folder written, relative to the output folder, in the order written.
    pub folders: Vec<String>,
}

/// Figs. 5 and 7, the maps: DRMM₂ and RMM₂ over the paper slice for both presets, at
/// `opts.resolution` and on the 1° grid, and reach₂(z) along q2 at q4 = `opts.q4`, each
/// written under `out/maps/`.
pub(super) fn fig5_fig7_maps(
    backend: &mut dyn Backend,
    opts: &PaperOptions,
    out: &Path,
) -> Result<PaperMaps> {
    let mut fine = Vec::new();
    let mut grid = Vec::new();
    let mut maps = Vec::new();
    for preset in presets() {
        let model = Robot::preset(preset)?.model()?;
        let job = |steps: usize| {
            Job::builder(model.clone(), Slice::paper(steps))
                .quantities(Quantity::select(
                    model.ranks(),
                    &[Kind::Drmm, Kind::Rmm],
                    &[2],
                )?)
                .build()
        };
        let dir = format!("maps/{preset}");
        let meta = run_map(
            backend,
            &job(opts.resolution)?,
            &out.join(&dir),
            None,
            &mut |_, _| {},
        )?;
        fine.push((dir.clone(), meta));
        maps.push(dir);
        let dir = format!("maps/{preset}-1deg");
        let meta = run_map(
            backend,
            &job(PAPER_GRID)?,
            &out.join(&dir),
            None,
            &mut |_, _| {},
        )?;
        grid.push(meta);
        maps.push(dir);
    }
    let reach_job = Job::builder(
        Robot::preset("paper")?.model()?,
        line_slice(opts.q4, PAPER_GRID)?,
    )
    .quantities(vec![Quantity {
        kind: Kind::Reach,
        link: 2,
    }])
    .build()?;
    let reach_dir = "maps/fig7-reach".to_string();
    let reach_meta = run_map(
        backend,
        &reach_job,
        &out.join(&reach_dir),
        None,
        &mut |_, _| {},
    )?;
    let reach_values = read_map(&out.join(&reach_dir), &reach_meta, 0)?;
    maps.push(reach_dir);
    Ok(PaperMaps {
        fine,
        grid,
        reach_axis: reach_job.slice.axes[0].clone(),
        reach_values,
        folders: maps,
    })
}

/// The table of peaks: DRMM₂ and RMM₂ of both presets on the 1° grid (`grid`, in the order of
/// [`presets`]), beside the paper's reported ones.
pub(super) fn peak_table(grid: &[MapMeta]) -> Result<Vec<PeakRow>> {
    let mut peaks = Vec::new();
    for (preset, meta) in presets().iter().zip(grid) {
        for (k, entry) in meta.maps.iter().enumerate() {
            let p = entry.peak.as_ref().ok_or_else(|| {
                Error::Argument(format!("{preset}: {} has no finite value", entry.name))
            })?;
            let reported = match (*preset, k) {
                ("paper", 0) => Some(PAPER_DRMM_PEAK),
                (_, 1) => Some(PAPER_RMM_PEAK),
                _ => None,
            };
            let at = [p.at[0], p.at[1]];
            peaks.push(PeakRow {
                preset: preset.to_string(),
                map: entry.name.clone(),
                grid: format!("1° ({PAPER_GRID} × {PAPER_GRID})"),
                paper_at: reported,
                at,
                value: p.value,
                unit: unit_of(meta.maps[k].name.as_str(), &Ranks::planar(4)),
                matches_paper: reported.map(|r| r == at),
            });
        }
    }
    Ok(peaks)
}
