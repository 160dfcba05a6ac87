//! The pictures of a reproduction, in the order the summary lists them ([`pictures`]): Fig. 5
//! per preset, Fig. 7, Fig. 6 alone and beside Fig. 7, then the arm drawings of Figs. 8 and 2
//! ([`super::arms`]).

use super::arms::{fig2, fig8};
use super::maps::PaperMaps;
use super::summary::{PeakRow, PushSummary};
use super::{PaperOptions, argmax, fmt_deg, inertia_of, presets};
use crate::analysis::report::Pictures;
use crate::error::Result;
use crate::export::pictures::{Figure, read_map, sig, unit_of};
use crate::export::plot::{
    HeatmapOptions, LegendPosition, LinePlotOptions, MapAxis, Peak, Series, palette,
    render_heatmap, render_lines,
};
use crate::indices::Ranks;
use crate::model::planar::Robot;
use image::RgbImage;
use std::path::Path;

/// The pictures, in the order the summary lists them: Fig. 5 per preset, Fig. 7, Fig. 6 and
/// Fig. 6 against Fig. 7, Fig. 8, Fig. 2 (at the DRMM peak of the first row of `peaks`).
pub(super) fn pictures(
    opts: &PaperOptions,
    out: &Path,
    maps: &PaperMaps,
    peaks: &[PeakRow],
    push: &PushSummary,
) -> Result<Vec<Figure>> {
    let mut pictures = Pictures::new(out);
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
    for (((dir, meta), grid_meta), preset) in maps.fine.iter().zip(&maps.grid).zip(presets()) {
        let inertia = inertia_of(preset);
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
                    opts.pushes.duration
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
            opts.pushes.duration, opts.pushes.step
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
