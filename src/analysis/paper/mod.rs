//! Reproducing the seed paper (§3, Figs. 2, 5–8) in one call: the maps, the simulations, the
//! figures and a table of the paper's reported values beside drmap's ([`reproduce`], the
//! `drmap paper` command).
//!
//! What is reproduced, with the paper's arm (docs/conventions.md#presets) on its slice
//! (docs/conventions.md#slices):
//! - Fig. 5: DRMM and RMM of link 2 over q2, q4 ∈ 1…179°, drawn at a chosen resolution with the
//!   peaks of the paper's own 1° grid marked, for the inertia presets `paper` (I = m l²/3, which
//!   reproduces the paper's peaks) and `paper-rod` (I = m l²/12, whose DRMM peak moves).
//! - Fig. 7: the paper's "(DRME)z", `reach_2(z)`, against q2 at q4 = 130°.
//! - Fig. 6: how far link 2's tip rises in 0.2 s under the paper's §3.2 push (policy `drm-push`:
//!   hand acceleration 0, the unit null-space torque that pushes the tip hardest along +z),
//!   against q2 at q4 = 130°, beside Fig. 7 and with their Pearson correlation.
//! - Fig. 8: the arm at q4 = 130° and several q2 with the DRMEs of links 1–3 at their tips.
//! - Fig. 2: the dynamic manipulability ellipses (DMEs) beside the DRMEs of one configuration.
//!
//! The output folder holds `fig5_paper.png`, `fig5_paper-rod.png`, `fig7_drme_z.png`,
//! `fig6_displacement.png`, `fig6_vs_fig7.png`, `fig8_drme.png`, `fig2_dme_drme.png`, the Fig. 6/7
//! numbers as `fig6_fig7.csv`, `summary.md` and `summary.json` ([`Summary`]), and the maps as
//! NPY + `map.json` (docs/outputs.md#mapjson) under `maps/` (`paper`, `paper-1deg`, `paper-rod`,
//! `paper-rod-1deg`, `fig7-reach`), so they can be reused. [`map_pictures`] draws any map folder
//! (it is also what `drmap map --png` uses).
//!
//! Choices where the paper is silent: the pushes last 0.2 s from rest with RK4 steps of 1 ms,
//! one every 2° of q2 (1°, 3°, …, 179°); Fig. 2 is drawn at the DRMM peak; ellipses are drawn at
//! a round scale stated in the title. (DRME)z is an instantaneous acceleration, so it predicts the
//! rise of short pushes exactly (Δz = ½ (DRME)z t²; Pearson r ≈ 0.9999 after 0.02 s) and long ones
//! less well: after 0.2 s the tip has risen up to ~50 mm, the arm has changed shape and at small
//! q2 link 2's tip meets the edge of its workspace (links 1 and 2 aligned), and r ≈ 0.73. Both
//! are reported ([`PushSummary::pearson`], [`PushSummary::horizons`]).

use crate::algorithm::Frames;
use crate::analysis::simulate::{Policy, simulate};
use crate::engine::{Backend, BackendInfo, Job, Kind, Quantity};
use crate::error::{Error, Result};
use crate::export::atomic::write_bytes;
use crate::export::map::MapMeta;
use crate::export::pictures::sig;
pub use crate::export::pictures::{Figure, MapPictureOptions, map_pictures, read_map, unit_of};
use crate::export::plot::{
    ArmOptions, ArmPanel, Colormap, HeatmapOptions, LegendPosition, LinePlotOptions, MapAxis, Peak,
    PlacedEllipse, Series, palette, render_arms, render_heatmap, render_lines, save_png,
};
use crate::indices;
use crate::indices::{Plane, Ranks};
use crate::model::Model;
use crate::model::planar::Robot;
use crate::run::map::run_map;
use crate::slice::{Axis, Slice};
use image::RgbImage;
use nalgebra::{DVector, Vector2, Vector3};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The DRMM peak of link 2 on the paper's 1° grid, as the paper reports it (q2, q4), degrees.
pub const PAPER_DRMM_PEAK: [f64; 2] = [118.0, 141.0];
/// The RMM peak of link 2 on the 1° grid, as the paper reports it (q2, q4), degrees.
pub const PAPER_RMM_PEAK: [f64; 2] = [90.0, 90.0];
/// Samples per axis of the paper's own grid (1…179° in 1° steps).
pub const PAPER_GRID: usize = 179;
/// The largest `resolution` accepted (4096² cells × 4 maps stay below 1 GiB in f32).
pub const MAX_RESOLUTION: usize = 4096;

/// What to reproduce, and how finely.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperOptions {
    /// Samples per axis of the Fig. 5 maps and heatmaps (the 1° grid is computed as well).
    pub resolution: usize,
    /// q4 of Figs. 6–8, degrees (the paper's 130°).
    pub q4: f64,
    /// Spacing along q2 of the Fig. 6 simulations, whole degrees (q2 = 1°, 1° + step, … ≤ 179°,
    /// all on the 1° grid of Fig. 7).
    pub sim_step: f64,
    /// Duration of each Fig. 6 simulation, s.
    pub duration: f64,
    /// Integration step (RK4), s.
    pub dt: f64,
    /// Earlier instants (s, below `duration`) at which the Fig. 6 displacements are also taken,
    /// to show how the correlation with the instantaneous (DRME)z fades as the arm moves.
    pub horizons: Vec<f64>,
    /// The q2 of the Fig. 8 drawings, degrees.
    pub arm_q2: Vec<f64>,
    /// The colour map of the heatmaps.
    pub colormap: Colormap,
}

impl Default for PaperOptions {
    fn default() -> PaperOptions {
        PaperOptions {
            resolution: 512,
            q4: 130.0,
            sim_step: 2.0,
            duration: 0.2,
            dt: 1e-3,
            horizons: vec![0.02, 0.05, 0.1],
            arm_q2: vec![30.0, 60.0, 90.0, 118.0, 150.0],
            colormap: Colormap::Viridis,
        }
    }
}

impl PaperOptions {
    /// Checks the options, naming the one that is wrong.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Argument(m));
        if !(2..=MAX_RESOLUTION).contains(&self.resolution) {
            return bad(format!(
                "resolution {}: expected 2…{MAX_RESOLUTION} samples per axis",
                self.resolution
            ));
        }
        if !(self.q4.is_finite() && self.q4 > 0.0 && self.q4 < 180.0) {
            return bad(format!("q4 = {}°: expected 0° < q4 < 180°", self.q4));
        }
        if !(self.sim_step >= 1.0 && self.sim_step <= 178.0 && self.sim_step.fract() == 0.0) {
            return bad(format!(
                "simulation spacing {}°: expected a whole number of degrees, 1…178, so that \
                 every run sits on the 1° grid of Fig. 7",
                self.sim_step
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad(format!(
                "duration {} s: expected a positive time",
                self.duration
            ));
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= self.duration) {
            return bad(format!(
                "dt {} s: expected 0 < dt ≤ the duration {} s",
                self.dt, self.duration
            ));
        }
        if let Some(h) = self
            .horizons
            .iter()
            .find(|&&h| !(h.is_finite() && h >= self.dt && h < self.duration))
        {
            return bad(format!(
                "horizon {h} s: expected dt ≤ horizon < the duration {} s",
                self.duration
            ));
        }
        if self.arm_q2.is_empty() || self.arm_q2.iter().any(|q| !q.is_finite()) {
            return bad("the Fig. 8 configurations need at least one finite q2".into());
        }
        Ok(())
    }
}

/// One peak of the table: where the paper puts it and where drmap finds it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakRow {
    /// `paper` or `paper-rod`.
    pub preset: String,
    /// `drmm_2` or `rmm_2`.
    pub map: String,
    /// The grid it was found on, e.g. "1° (179 × 179)".
    pub grid: String,
    /// The paper's reported (q2, q4), degrees; `None` where the paper reports nothing.
    pub paper_at: Option<[f64; 2]>,
    /// drmap's (q2, q4) of the largest value, degrees.
    pub at: [f64; 2],
    /// The largest value.
    pub value: f64,
    /// Its unit.
    pub unit: String,
    /// Whether drmap's peak is the paper's (`None` where the paper reports nothing).
    pub matches_paper: Option<bool>,
}

/// The Fig. 6 / Fig. 7 comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PushSummary {
    /// q4, degrees.
    pub q4: f64,
    /// The q2 of the simulations, degrees.
    pub q2: Vec<f64>,
    /// z displacement of link 2's tip after `duration`, m, per q2.
    pub tip_dz: Vec<f64>,
    /// `reach_2(z)` at rest, m s⁻² per N m, per q2 (from the Fig. 7 map).
    pub reach: Vec<f64>,
    /// The largest hand drift over the run, m, per q2.
    pub hand_drift: Vec<f64>,
    /// Pearson correlation of `tip_dz` and `reach`.
    pub pearson: f64,
    /// The largest hand drift over all runs and samples, m.
    pub max_hand_drift: f64,
    /// The same comparison at the earlier instants of [`PaperOptions::horizons`], in time order.
    pub horizons: Vec<Horizon>,
    /// Simulated time, s.
    pub duration: f64,
    /// RK4 step, s.
    pub dt: f64,
}

/// The Fig. 6 displacements at one instant of the pushes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Horizon {
    /// Time since the start of the push, s.
    pub t: f64,
    /// z displacement of link 2's tip at `t`, m, per q2.
    pub tip_dz: Vec<f64>,
    /// Pearson correlation of `tip_dz` with (DRME)z.
    pub pearson: f64,
}

/// Seconds spent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PaperTimings {
    /// Computing and writing the maps.
    pub maps_s: f64,
    /// The Fig. 6 simulations.
    pub simulate_s: f64,
    /// Drawing and writing the pictures.
    pub plots_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// What a reproduction found: the content of `summary.json` (and, as a table, `summary.md`).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// drmap's version.
    pub drmap_version: String,
    /// The backend that computed the maps.
    pub backend: BackendInfo,
    /// Samples per axis of the Fig. 5 heatmaps.
    pub resolution: usize,
    /// The peaks of DRMM₂ and RMM₂ on the 1° grid, both presets.
    pub peaks: Vec<PeakRow>,
    /// Fig. 6 against Fig. 7.
    pub push: PushSummary,
    /// The pictures, in the order written.
    pub figures: Vec<Figure>,
    /// The map folders (NPY + map.json), relative to the output folder.
    pub maps: Vec<String>,
    /// Other data files (CSV), relative to the output folder.
    pub data: Vec<String>,
    /// Where the time went.
    pub timings: PaperTimings,
}

impl Summary {
    /// The summary as a Markdown document: the table of reported against reproduced values,
    /// the run's settings and the files.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let b = &self.backend;
        let _ = writeln!(s, "# drmap paper: the seed paper's §3 reproduced\n");
        let _ = writeln!(
            s,
            "4-link arm, l = 0.3 m, m = 1 kg, com = 0.15 m, friction 2 N m s/rad; slice q1 = −q2/2, \
             q3 = −(q2+q4)/2. Maps on **{}** ({}, {}); peaks on the paper's 1° grid (179 × 179), \
             heatmaps at {r} × {r}.\n",
            b.backend,
            b.adapter,
            b.precision.name(),
            r = self.resolution
        );
        let _ = writeln!(s, "| quantity | paper | drmap | agrees |");
        let _ = writeln!(s, "|---|---|---|---|");
        for p in &self.peaks {
            let inertia = if p.preset == "paper-rod" {
                "I = m l²/12"
            } else {
                "I = m l²/3"
            };
            let name = if p.map.starts_with("drmm") {
                "DRMM₂"
            } else {
                "RMM₂"
            };
            let paper = p.paper_at.map_or_else(
                || {
                    if p.preset == "paper-rod" && p.map.starts_with("drmm") {
                        "— (about (144°, 149°): docs/conventions.md#presets)".to_string()
                    } else {
                        "—".to_string()
                    }
                },
                |[a, c]| format!("({a}°, {c}°)"),
            );
            let agrees = match p.matches_paper {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "—",
            };
            let _ = writeln!(
                s,
                "| {name} peak (q2, q4), `{}` ({inertia}) | {paper} | ({}°, {}°), {} = {} {} | {agrees} |",
                p.preset,
                fmt_deg(p.at[0]),
                fmt_deg(p.at[1]),
                name,
                sig(p.value, 4),
                p.unit
            );
        }
        let push = &self.push;
        // Fig. 6: the paper says only that the rise of link 2's tip "shows a trend similar" to
        // (DRME)z; it gives no number to pass or fail. What was measured: r after each push
        // duration, and where each curve peaks.
        let curves: Vec<(f64, &[f64], f64)> = push
            .horizons
            .iter()
            .map(|h| (h.t, h.tip_dz.as_slice(), h.pearson))
            .chain(std::iter::once((
                push.duration,
                push.tip_dz.as_slice(),
                push.pearson,
            )))
            .collect();
        let q2_at = |k: usize| fmt_deg(push.q2.get(k).copied().unwrap_or(f64::NAN));
        let rs: Vec<String> = curves
            .iter()
            .map(|(t, _, r)| format!("{t} s: {r:.4}"))
            .collect();
        let _ = writeln!(
            s,
            "| Fig. 6 vs Fig. 7 at q4 = {}°, {} runs: Pearson r of Δz(tip 2) after each push duration and (DRME)z | \"shows a trend similar\" (no number) | {} | — |",
            fmt_deg(push.q4),
            push.q2.len(),
            rs.join(", ")
        );
        let (kr, r) = argmax(&push.reach);
        let peaks: Vec<String> = curves
            .iter()
            .map(|(t, dz, _)| {
                let (k, v) = argmax(dz);
                format!("Δz after {t} s: {}° ({:.3} mm)", q2_at(k), v * 1e3)
            })
            .collect();
        let _ = writeln!(
            s,
            "| where each curve peaks (q2) | — | (DRME)z: {}° ({} m s⁻² per N m); {} | — |",
            q2_at(kr),
            sig(r, 4),
            peaks.join("; ")
        );
        let _ = writeln!(
            s,
            "| largest hand drift during the pushes ({} s, dt = {} s) | 0 (hand acceleration 0) | {:.3e} m | {} |",
            push.duration,
            push.dt,
            push.max_hand_drift,
            if push.max_hand_drift < 1e-6 {
                "yes (< 1e-6 m)"
            } else {
                "**no**"
            }
        );
        let t = &self.timings;
        let _ = writeln!(
            s,
            "\nTime: {:.2} s in all ({:.2} s maps, {:.2} s simulations, {:.2} s pictures).\n",
            t.total_s, t.maps_s, t.simulate_s, t.plots_s
        );
        let _ = writeln!(s, "## Figures\n");
        for f in &self.figures {
            let _ = writeln!(
                s,
                "- `{}` ({} × {} px): {}",
                f.file, f.width, f.height, f.caption
            );
        }
        let _ = writeln!(s, "\n## Data\n");
        for m in &self.maps {
            let _ = writeln!(s, "- `{m}/`: NPY maps with map.json");
        }
        for d in &self.data {
            let _ = writeln!(s, "- `{d}`");
        }
        s
    }
}

/// Where in the run we are, for progress messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Computing the maps of Figs. 5 and 7.
    Maps,
    /// Simulating the pushes of Fig. 6.
    Simulate,
    /// Drawing the figures.
    Plots,
}

/// The slice of Figs. 6–8: q2 = 1:179:`steps` at fixed `q4`, q1 = −q2/2, q3 = −(q2+q4)/2.
pub fn line_slice(q4: f64, steps: usize) -> Result<Slice> {
    Slice::parse(
        4,
        &[format!("q2=1:179:{steps}")],
        &[
            "q1=-q2/2".into(),
            format!("q3=-(q2+{q4})/2"),
            format!("q4={q4}"),
        ],
    )
}

/// The paper's configuration (rad) at (q2, q4) in degrees: [−q2/2, q2, −(q2+q4)/2, q4].
pub fn paper_config(q2: f64, q4: f64) -> [f64; 4] {
    [-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4].map(f64::to_radians)
}

/// Pearson's correlation coefficient of two equally long series (NaN if either is constant).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "series of different lengths");
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}

/// Reproduces the paper into `out` (created if missing) with `backend` computing the maps;
/// `progress` hears of each stage as it starts. Every file is written atomically.
///
/// The steps, in order: the maps of Figs. 5 and 7 ([`fig5_fig7_maps`]), the table of peaks
/// ([`peak_table`]), the Fig. 6 pushes ([`fig6_pushes`], written as `fig6_fig7.csv`), the
/// pictures ([`pictures`]) and the summary ([`write_summary`]).
pub fn reproduce(
    backend: &mut dyn Backend,
    opts: &PaperOptions,
    out: &Path,
    progress: &mut dyn FnMut(Stage),
) -> Result<Summary> {
    opts.validate()?;
    let start = Instant::now();
    crate::export::atomic::create_folder(out)?;
    let info = backend.info();

    progress(Stage::Maps);
    let t = Instant::now();
    let maps = fig5_fig7_maps(backend, opts, out)?;
    let maps_s = t.elapsed().as_secs_f64();
    let peaks = peak_table(&maps.grid)?;

    progress(Stage::Simulate);
    let t = Instant::now();
    let push = fig6_pushes(opts, &maps)?;
    let simulate_s = t.elapsed().as_secs_f64();
    write_fig6_csv(out, &push)?;

    progress(Stage::Plots);
    let t = Instant::now();
    let figures = pictures(opts, out, &maps, &peaks, &push)?;
    let plots_s = t.elapsed().as_secs_f64();

    let summary = Summary {
        drmap_version: env!("CARGO_PKG_VERSION").into(),
        backend: info,
        resolution: opts.resolution,
        peaks,
        push,
        figures,
        maps: maps.folders,
        data: vec!["fig6_fig7.csv".into()],
        timings: PaperTimings {
            maps_s,
            simulate_s,
            plots_s,
            total_s: 0.0,
        },
    };
    write_summary(out, summary, start)
}

/// The presets of Fig. 5: the paper's inertia and the uniform rod's.
const PRESETS: [&str; 2] = ["paper", "paper-rod"];

/// The maps of Figs. 5 and 7 as [`fig5_fig7_maps`] wrote them.
struct PaperMaps {
    /// Per preset of [`PRESETS`]: the Fig. 5 map at the chosen resolution (its folder, relative
    /// to the output folder, and its metadata).
    fine: Vec<(String, MapMeta)>,
    /// Per preset: the Fig. 5 map on the paper's 1° grid.
    grid: Vec<MapMeta>,
    /// The axis of the Fig. 7 line (q2 on the 1° grid at q4 = `opts.q4`).
    reach_axis: Axis,
    /// (DRME)z = reach₂(z) along it.
    reach_values: Vec<f64>,
    /// Every map folder written, relative to the output folder, in the order written.
    folders: Vec<String>,
}

/// Figs. 5 and 7, the maps: DRMM₂ and RMM₂ over the paper slice for both presets, at
/// `opts.resolution` and on the 1° grid, and reach₂(z) along q2 at q4 = `opts.q4`, each
/// written under `out/maps/`.
fn fig5_fig7_maps(backend: &mut dyn Backend, opts: &PaperOptions, out: &Path) -> Result<PaperMaps> {
    let mut fine = Vec::new();
    let mut grid = Vec::new();
    let mut maps = Vec::new();
    for preset in PRESETS {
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
/// [`PRESETS`]), beside the paper's reported ones.
fn peak_table(grid: &[MapMeta]) -> Result<Vec<PeakRow>> {
    let mut peaks = Vec::new();
    for (preset, meta) in PRESETS.iter().zip(grid) {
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

/// Fig. 6, the pushes: one `drm-push` run from rest every `opts.sim_step` degrees of q2 at
/// q4 = `opts.q4` (in parallel), the rise of link 2's tip after `opts.duration` and at each
/// of `opts.horizons`, the hand's drift, and their correlation with Fig. 7's (DRME)z.
fn fig6_pushes(opts: &PaperOptions, maps: &PaperMaps) -> Result<PushSummary> {
    let mut q2s = Vec::new();
    let mut q2 = 1.0;
    while q2 <= 179.0 + 1e-9 {
        q2s.push(q2);
        q2 += opts.sim_step;
    }
    let robot = Robot::preset("paper")?.model()?;
    let mut times = opts.horizons.clone();
    times.sort_by(f64::total_cmp);
    times.push(opts.duration);
    let runs: Vec<(Vec<f64>, f64)> = q2s
        .par_iter()
        .map(|&q2| push_run(&robot, q2, opts, &times))
        .collect::<Result<_>>()?;
    let (reach_axis, reach_values) = (&maps.reach_axis, &maps.reach_values);
    let reach_at = |q2: f64| {
        // the Fig. 7 sample at q2 (the 1° grid holds every whole degree, and the runs are whole
        // degrees apart from 1°)
        let k = ((q2 - reach_axis.from) / reach_axis.spacing()).round() as usize;
        reach_values[k.min(reach_values.len() - 1)]
    };
    let reach: Vec<f64> = q2s.iter().map(|&q| reach_at(q)).collect();
    let dz_at = |k: usize| -> Vec<f64> { runs.iter().map(|r| r.0[k]).collect() };
    let tip_dz = dz_at(times.len() - 1);
    let horizons = (0..times.len() - 1)
        .map(|k| {
            let tip_dz = dz_at(k);
            Horizon {
                t: times[k],
                pearson: pearson(&tip_dz, &reach),
                tip_dz,
            }
        })
        .collect();
    let hand_drift: Vec<f64> = runs.iter().map(|r| r.1).collect();
    Ok(PushSummary {
        q4: opts.q4,
        pearson: pearson(&tip_dz, &reach),
        max_hand_drift: hand_drift.iter().copied().fold(0.0, f64::max),
        horizons,
        q2: q2s,
        tip_dz,
        reach,
        hand_drift,
        duration: opts.duration,
        dt: opts.dt,
    })
}

/// The Fig. 6 / Fig. 7 numbers as `fig6_fig7.csv`: q2, the tip's rise, (DRME)z, the hand's drift.
fn write_fig6_csv(out: &Path, push: &PushSummary) -> Result<()> {
    let mut csv = String::from("q2_deg,tip2_dz_m,reach_2_z,hand_drift_m\n");
    for k in 0..push.q2.len() {
        let _ = writeln!(
            csv,
            "{},{:e},{:e},{:e}",
            push.q2[k], push.tip_dz[k], push.reach[k], push.hand_drift[k]
        );
    }
    write_bytes(&out.join("fig6_fig7.csv"), csv.as_bytes())
}

/// Pictures written into one folder, in order, each checked for an interrupt first.
struct Pictures<'a> {
    out: &'a Path,
    figures: Vec<Figure>,
}

impl Pictures<'_> {
    /// Writes `img` as `out/file` and records it with its caption.
    fn save(&mut self, img: RgbImage, file: &str, caption: String) -> Result<()> {
        crate::interrupt::check()?;
        save_png(&img, &self.out.join(file))?;
        self.figures.push(Figure {
            file: file.to_string(),
            width: img.width(),
            height: img.height(),
            caption,
        });
        Ok(())
    }
}

/// The pictures, in the order the summary lists them: Fig. 5 per preset, Fig. 7, Fig. 6 and
/// Fig. 6 against Fig. 7, Fig. 8, Fig. 2 (at the DRMM peak of the first row of `peaks`).
fn pictures(
    opts: &PaperOptions,
    out: &Path,
    maps: &PaperMaps,
    peaks: &[PeakRow],
    push: &PushSummary,
) -> Result<Vec<Figure>> {
    let mut pictures = Pictures {
        out,
        figures: Vec::new(),
    };
    fig5_pictures(&mut pictures, opts, maps)?;
    fig7_picture(&mut pictures, opts, maps)?;
    fig6_pictures(&mut pictures, opts, maps, push)?;
    let paper_robot = Robot::preset("paper")?.model()?;
    let (img, scale) = fig8(&paper_robot, opts)?;
    pictures.save(
        img,
        "fig8_drme.png",
        format!(
            "Fig. 8: the arm at q4 = {}° and q2 = {}°, DRMEs of links 1–3 at their tips (at rest, \
             hand acceleration 0), drawn at {} m per m s⁻²/(N m)",
            fmt_deg(opts.q4),
            opts.arm_q2
                .iter()
                .map(|q| fmt_deg(*q))
                .collect::<Vec<_>>()
                .join(", "),
            sig(scale, 3)
        ),
    )?;
    let at = peaks[0].at;
    let (img, scale) = fig2(&paper_robot, at)?;
    pictures.save(
        img,
        "fig2_dme_drme.png",
        format!(
            "Fig. 2: (a) DMEs of links 1–4 and (b) DRMEs of links 1–3 at the DRMM peak \
             (q2, q4) = ({}°, {}°), at rest, one scale ({} m per m s⁻²/(N m))",
            fmt_deg(at[0]),
            fmt_deg(at[1]),
            sig(scale, 3)
        ),
    )?;
    Ok(pictures.figures)
}

/// Fig. 5: DRMM₂ (a) beside RMM₂ (b) at the chosen resolution, one picture per preset, with
/// the peaks of the 1° grid marked.
fn fig5_pictures(pictures: &mut Pictures, opts: &PaperOptions, maps: &PaperMaps) -> Result<()> {
    let out = pictures.out;
    for (((dir, meta), grid_meta), preset) in maps.fine.iter().zip(&maps.grid).zip(PRESETS) {
        let inertia = if preset == "paper-rod" {
            "I = m l²/12"
        } else {
            "I = m l²/3"
        };
        let mut panels = Vec::new();
        for k in 0..2 {
            let values = read_map(&out.join(dir), meta, k)?;
            let name = &meta.maps[k].name;
            let p = grid_meta.maps[k]
                .peak
                .as_ref()
                .expect("peaks checked by peak_table");
            let label = if name.starts_with("drmm") {
                "DRMM"
            } else {
                "RMM"
            };
            let reported = match (preset, label) {
                ("paper", "DRMM") => "; paper: (118°, 141°)",
                (_, "DRMM") => "; with I = m l²/3: (118°, 141°)",
                _ => "; paper: (90°, 90°)",
            };
            let hm = HeatmapOptions {
                x: MapAxis::degrees("q2 [deg]", 1.0, 179.0),
                y: MapAxis::degrees("q4 [deg]", 1.0, 179.0),
                title: format!(
                    "{}{label} of link 2, preset {preset}{}",
                    ["Fig. 5 (a) ", "(b) "][k],
                    if label == "RMM" {
                        " (kinematic, independent of inertia)".to_string()
                    } else {
                        format!(" ({inertia})")
                    }
                ),
                colorbar_label: format!("{label}₂ [{}]", unit_of(name, &Ranks::planar(4))),
                colormap: opts.colormap,
                peak: Some(Peak {
                    x: p.at[0],
                    y: p.at[1],
                    label: Some(format!(
                        "1° grid peak {} at ({}°, {}°){reported}",
                        sig(p.value, 3),
                        fmt_deg(p.at[0]),
                        fmt_deg(p.at[1])
                    )),
                }),
                ..HeatmapOptions::default()
            };
            let dims = [meta.shape[0] as usize, meta.shape[1] as usize];
            panels.push(render_heatmap(&values, dims, &hm));
        }
        pictures.save(
            side_by_side(&panels),
            &format!("fig5_{preset}.png"),
            format!(
                "Fig. 5: DRMM (a) and RMM (b) of link 2 over q2, q4 for `{preset}` ({inertia}), \
                 {r} × {r} samples, the peaks of the 1° grid marked",
                r = opts.resolution
            ),
        )?;
    }
    Ok(())
}

/// The q2 samples of the Fig. 7 line, degrees.
fn fig7_q2(maps: &PaperMaps) -> Vec<f64> {
    let axis = &maps.reach_axis;
    (0..axis.steps).map(|k| axis.value(k)).collect()
}

/// Fig. 7: (DRME)z = reach₂(z) against q2 at q4 = `opts.q4`.
fn fig7_picture(pictures: &mut Pictures, opts: &PaperOptions, maps: &PaperMaps) -> Result<()> {
    let q4 = fmt_deg(opts.q4);
    pictures.save(
        render_lines(
            &[Series::new(
                "(DRME)z = reach₂(z), at rest",
                fig7_q2(maps),
                maps.reach_values.clone(),
            )
            .with_color(palette(0))],
            &LinePlotOptions {
                title: format!("Fig. 7: (DRME)z = reach₂(z) of link 2 at q4 = {q4}°"),
                x_label: "q2 [deg]".into(),
                y_label: "(DRME)z [m s⁻² / (N m)]".into(),
                x_degrees: true,
                legend: LegendPosition::Hidden,
                ..LinePlotOptions::default()
            },
        ),
        "fig7_drme_z.png",
        format!(
            "Fig. 7: reach₂(z), the largest +z reconfiguration acceleration of link 2's tip per unit \
             null-space torque, against q2 at q4 = {q4}°"
        ),
    )
}

/// Fig. 6: the rise of link 2's tip against q2, and the same beside Fig. 7 on one axis (each
/// curve divided by its maximum, the earlier horizons dashed).
fn fig6_pictures(
    pictures: &mut Pictures,
    opts: &PaperOptions,
    maps: &PaperMaps,
    push: &PushSummary,
) -> Result<()> {
    let q4 = fmt_deg(opts.q4);
    let dz_mm: Vec<f64> = push.tip_dz.iter().map(|d| d * 1e3).collect();
    pictures.save(
        render_lines(
            &[Series::new("Δz", push.q2.clone(), dz_mm).with_color(palette(1))],
            &LinePlotOptions {
                title: format!(
                    "Fig. 6: rise of link 2's tip in {} s of DRM push, q4 = {q4}°",
                    opts.duration
                ),
                x_label: "q2 [deg]".into(),
                y_label: "Δz of link 2's tip [mm]".into(),
                x_degrees: true,
                legend: LegendPosition::Hidden,
                ..LinePlotOptions::default()
            },
        ),
        "fig6_displacement.png",
        format!(
            "Fig. 6: z displacement of link 2's tip after {} s of `drm-push` (link 2, +z, hand \
             acceleration 0) from rest, against q2 at q4 = {q4}°, one run every {}°",
            opts.duration, opts.sim_step
        ),
    )?;
    let reach_values = &maps.reach_values;
    let (_, reach_max) = argmax(reach_values);
    let normalised = |label: String, dz: &[f64]| {
        let (_, max) = argmax(dz);
        Series::new(
            format!("{label} / {} mm", sig(max * 1e3, 3)),
            push.q2.clone(),
            dz.iter().map(|v| v / max).collect(),
        )
    };
    let mut curves = vec![
        Series::new(
            format!("Fig. 7: (DRME)z / {} m s⁻²/(N m)", sig(reach_max, 3)),
            fig7_q2(maps),
            reach_values.iter().map(|v| v / reach_max).collect(),
        )
        .with_color(palette(0))
        .with_width(3.5),
        normalised(
            format!(
                "Fig. 6: Δz after {} s (r = {:.4})",
                push.duration, push.pearson
            ),
            &push.tip_dz,
        )
        .with_color(palette(1)),
    ];
    for (k, h) in push.horizons.iter().enumerate().rev() {
        curves.push(
            normalised(
                format!("Δz after {} s (r = {:.4})", h.t, h.pearson),
                &h.tip_dz,
            )
            .with_color(palette(2 + k))
            .dashed(),
        );
    }
    pictures.save(
        render_lines(
            &curves,
            &LinePlotOptions {
                title: format!(
                    "Figs. 6 and 7 at q4 = {q4}°: Pearson r = {:.3} after {} s of push",
                    push.pearson, push.duration
                ),
                x_label: "q2 [deg]".into(),
                y_label: "each curve / its maximum".into(),
                x_degrees: true,
                y_range: Some((0.0, 1.05)),
                legend: LegendPosition::LowerRight,
                plot_size: [720, 460],
                ..LinePlotOptions::default()
            },
        ),
        "fig6_vs_fig7.png",
        format!(
            "Figs. 6 and 7 on one axis, each curve divided by its maximum: (DRME)z at rest and the \
             rise of link 2's tip after {} s of push (Pearson r = {:.4}) and after shorter pushes",
            push.duration, push.pearson
        ),
    )
}

/// The summary: its total time, then `summary.md` and `summary.json` in `out`.
fn write_summary(out: &Path, mut summary: Summary, start: Instant) -> Result<Summary> {
    summary.timings.total_s = start.elapsed().as_secs_f64();
    crate::interrupt::check()?;
    write_bytes(&out.join("summary.md"), summary.markdown().as_bytes())?;
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    write_bytes(&out.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// One Fig. 6 run from rest at (q2, q4): the z rise of link 2's tip at each of `times` (the
/// sample nearest to each) and the largest distance of the hand from where it started, in m.
fn push_run(model: &Model, q2: f64, opts: &PaperOptions, times: &[f64]) -> Result<(Vec<f64>, f64)> {
    crate::interrupt::check()?;
    let q0 = paper_config(q2, opts.q4);
    let policy = Policy::DrmPush {
        link: 2,
        dir: Vector3::z(),
        hand_acc: DVector::zeros(3),
    };
    let traj = simulate(model, &q0, &[0.0; 4], policy, opts.duration, opts.dt)?;
    let start = Frames::new(model, &q0);
    let mut drift: f64 = 0.0;
    for s in &traj.samples {
        let frames = Frames::new(model, &s.state.q);
        drift = drift.max((frames.point(model, 4) - start.point(model, 4)).norm());
    }
    let dz = times
        .iter()
        .map(|&t| {
            let s = traj
                .samples
                .iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
                .expect("a trajectory has its initial sample");
            Frames::new(model, &s.state.q).point(model, 2).z - start.point(model, 2).z
        })
        .collect();
    Ok((dz, drift))
}

/// Arm panels at q4 with the DRMEs of links 1–3; returns the picture and the ellipse scale.
fn fig8(model: &Model, opts: &PaperOptions) -> Result<(RgbImage, f64)> {
    let states: Vec<(f64, [f64; 4], Vec<indices::Ellipse>)> = opts
        .arm_q2
        .iter()
        .map(|&q2| {
            let q = paper_config(q2, opts.q4);
            let e = (1..4)
                .map(|j| side_view(indices::drme(model, &q, &[0.0; 4], &DVector::zeros(3), j)))
                .collect::<Result<_>>()?;
            Ok((q2, q, e))
        })
        .collect::<Result<_>>()?;
    let largest = states
        .iter()
        .flat_map(|s| s.2.iter().map(|e| e.semi_axes[0]))
        .fold(0.0, f64::max);
    let scale = nice_scale(largest, 0.22);
    let panels = states
        .iter()
        .map(|(q2, q, ellipses)| {
            let joints = joints_yz(model, q);
            ArmPanel {
                title: format!("q2 = {}°", fmt_deg(*q2)),
                ellipses: at_tips(ellipses, &joints, scale, "DRME link"),
                joints,
            }
        })
        .collect::<Vec<_>>();
    let img = render_arms(
        &panels,
        &ArmOptions {
            title: format!(
                "Fig. 8: DRMEs of links 1–3 at q4 = {}°, at rest, hand acceleration 0; 1 m s⁻² per N m drawn as {} m",
                fmt_deg(opts.q4),
                sig(scale, 3)
            ),
            panel_size: [320, 380],
            ..ArmOptions::default()
        },
    );
    Ok((img, scale))
}

/// The ellipse of an ellipsoid of the planar arm, in its y–z plane.
fn side_view(e: Result<indices::Ellipsoid>) -> Result<indices::Ellipse> {
    Ok(e?.project(Plane::YZ))
}

/// Joint origins o₁…oₙ₊₁ (y, z) of the planar arm at q, base first, hand last.
fn joints_yz(model: &Model, q: &[f64]) -> Vec<Vector2<f64>> {
    Frames::new(model, q)
        .skeleton(model)
        .iter()
        .map(|p| Plane::YZ.of(p))
        .collect()
}

/// The ellipses of links 1, 2, … placed at their tips, one colour per link.
fn at_tips(
    ellipses: &[indices::Ellipse],
    joints: &[Vector2<f64>],
    scale: f64,
    label: &str,
) -> Vec<PlacedEllipse> {
    ellipses
        .iter()
        .enumerate()
        .map(|(k, e)| PlacedEllipse {
            ellipse: e.clone(),
            at: joints[k + 1],
            color: palette(k),
            scale,
            label: format!("{label} {}", k + 1),
        })
        .collect()
}

/// DMEs of links 1–4 beside DRMEs of links 1–3 at `at` = (q2, q4), one scale.
fn fig2(model: &Model, at: [f64; 2]) -> Result<(RgbImage, f64)> {
    let q = paper_config(at[0], at[1]);
    let joints = joints_yz(model, &q);
    let dmes: Vec<indices::Ellipse> = (1..=4)
        .map(|j| side_view(indices::dme(model, &q, j)))
        .collect::<Result<_>>()?;
    let drmes: Vec<indices::Ellipse> = (1..4)
        .map(|j| side_view(indices::drme(model, &q, &[0.0; 4], &DVector::zeros(3), j)))
        .collect::<Result<_>>()?;
    let largest = dmes
        .iter()
        .chain(&drmes)
        .map(|e| e.semi_axes[0])
        .fold(0.0, f64::max);
    let scale = nice_scale(largest, 0.3);
    let panels = [
        ArmPanel {
            title: "(a) DMEs (paper Eq. 8)".into(),
            joints: joints.clone(),
            ellipses: at_tips(&dmes, &joints, scale, "link"),
        },
        ArmPanel {
            title: "(b) DRMEs (paper Eq. 18)".into(),
            ellipses: at_tips(&drmes, &joints, scale, "link"),
            joints,
        },
    ];
    let img = render_arms(
        &panels,
        &ArmOptions {
            title: format!(
                "Fig. 2: ellipses of links 1–4 at (q2, q4) = ({}°, {}°), at rest; 1 m s⁻² per N m drawn as {} m",
                fmt_deg(at[0]),
                fmt_deg(at[1]),
                sig(scale, 3)
            ),
            panel_size: [440, 440],
            ..ArmOptions::default()
        },
    );
    Ok((img, scale))
}

/// A round drawing scale (1, 2 or 5 × 10ᵏ m per unit) that draws `largest` at most `target` m.
fn nice_scale(largest: f64, target: f64) -> f64 {
    if !(largest > 0.0 && largest.is_finite()) {
        return 1.0;
    }
    let raw = target / largest;
    let e = raw.log10().floor();
    let base = 10f64.powf(e);
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * base)
        .find(|&s| s <= raw)
        .unwrap_or(base)
}

/// Pictures placed left to right on white, tops aligned.
fn side_by_side(images: &[RgbImage]) -> RgbImage {
    let w: u32 = images.iter().map(|i| i.width()).sum();
    let h = images.iter().map(|i| i.height()).max().unwrap_or(1);
    let mut out = RgbImage::from_pixel(w.max(1), h, image::Rgb([255, 255, 255]));
    let mut x = 0;
    for img in images {
        image::imageops::replace(&mut out, img, x as i64, 0);
        x += img.width();
    }
    out
}

/// The index (first) and value of the largest finite value; (0, NaN) if none is finite.
fn argmax(v: &[f64]) -> (usize, f64) {
    v.iter()
        .copied()
        .enumerate()
        .filter(|(_, x)| x.is_finite())
        .fold((0, f64::NAN), |(k, m), (i, x)| {
            if m.is_nan() || x > m { (i, x) } else { (k, m) }
        })
}

/// Degrees without a needless fraction: `118`, `90.5`.
fn fmt_deg(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round())
    } else {
        sig(v, 6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_of_lines_and_noise() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((pearson(&a, &[2.0, 4.0, 6.0, 8.0]) - 1.0).abs() < 1e-15);
        assert!((pearson(&a, &[8.0, 6.0, 4.0, 2.0]) + 1.0).abs() < 1e-15);
        assert!(pearson(&a, &[1.0, 1.0, 1.0, 1.0]).is_nan());
        // a symmetric bump is uncorrelated with the ramp under it
        assert!(pearson(&[-2.0, -1.0, 1.0, 2.0], &[1.0, 3.0, 3.0, 1.0]).abs() < 1e-15);
    }

    #[test]
    fn line_slice_is_the_paper_slice_at_fixed_q4() {
        let s = line_slice(130.0, 179).unwrap();
        for flat in [0u64, 89, 117, 178] {
            let q2 = s.coords(flat)[0];
            let q = s.config(flat);
            let expected = paper_config(q2, 130.0);
            for i in 0..4 {
                assert!((q[i] - expected[i]).abs() < 1e-12, "{flat} {i}");
            }
        }
        assert_eq!(s.coords(117), [118.0]);
    }

    #[test]
    fn nice_scales_are_round_and_fit() {
        for largest in [0.003, 0.7, 1.0, 42.0] {
            let s = nice_scale(largest, 0.2);
            assert!(
                s * largest <= 0.2 + 1e-12 && s * largest > 0.2 / 2.6,
                "{largest} {s}"
            );
            let m = s / 10f64.powf(s.log10().floor());
            assert!([1.0, 2.0, 5.0].iter().any(|r| (m - r).abs() < 1e-9), "{s}");
        }
    }

    #[test]
    fn units_carry_the_rank() {
        assert_eq!(unit_of("drmm_2", &Ranks::planar(4)), "(m s⁻²/(N m))²");
        assert_eq!(unit_of("drmm_1", &Ranks::planar(4)), "m s⁻²/(N m)");
        assert_eq!(unit_of("rmm_2", &Ranks::planar(4)), "m²");
        assert_eq!(unit_of("manip_1", &Ranks::planar(4)), "m");
        assert_eq!(unit_of("drmsi", &Ranks::planar(4)), "");
    }

    #[test]
    fn invalid_options_are_refused() {
        let ok = PaperOptions::default();
        assert!(ok.validate().is_ok());
        for (bad, what) in [
            (
                PaperOptions {
                    resolution: 1,
                    ..ok.clone()
                },
                "resolution",
            ),
            (
                PaperOptions {
                    q4: 180.0,
                    ..ok.clone()
                },
                "q4",
            ),
            (
                PaperOptions {
                    dt: 0.0,
                    ..ok.clone()
                },
                "dt",
            ),
            (
                PaperOptions {
                    arm_q2: vec![],
                    ..ok.clone()
                },
                "Fig. 8",
            ),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        }
    }
}
