//! Pictures (docs/outputs.md#pictures): heatmaps of maps, line plots and drawings of the arm with its ellipses,
//! rendered to PNG without any system library or font. The text is DejaVu Sans, embedded in the
//! program (`assets/DejaVuSans.ttf`, licence in `assets/LICENSE-DejaVu.txt`), drawn with
//! anti-aliased coverage from ab_glyph; lines, circles and polygons are anti-aliased too.
//!
//! - [`render_heatmap`]: a 2-D map with a colour bar, degrees on both axes, NaN cells in
//!   [`NAN_COLOR`] and the peak marked ([`Peak::of_map`]).
//! - [`render_lines`]: named curves ([`Series`]) with a legend.
//! - [`render_views`]: a spatial arm in three orthographic views with its ellipsoids
//!   ([`PlacedEllipsoid`]) as their shadows.
//! - [`render_arms`]: panels of the arm ([`ArmPanel`]) with ellipses ([`PlacedEllipse`]);
//!   [`render_arms_with_traces`] adds earlier poses and the hand's path ([`ArmTrace`]).
//! - [`save_png`]: writes a picture atomically.
//!
//! Sizes are in pixels; the default font size (20 px) suits a figure of about 800 px printed one
//! column wide.

mod arm;
mod axes;
mod canvas;
mod colormap;
mod font;
mod heatmap;
mod legend;
mod lineplot;
mod ticks;
mod views;

pub use arm::{
    ArmOptions, ArmPanel, ArmTrace, PlacedEllipse, render_arms, render_arms_with_traces,
};
pub use canvas::Color;
pub use colormap::{COLORMAPS, Colormap, NAN_COLOR};
pub use heatmap::{HeatmapOptions, MapAxis, Peak, render_heatmap, resample};
pub use lineplot::{LegendPosition, LinePlotOptions, Series, palette, render_lines};
pub use ticks::nice_ticks;
pub use views::{PlacedEllipsoid, VIEWS, ViewOptions, render_views};

use crate::error::{Error, Result};
use crate::export::atomic::AtomicFile;
use image::{ExtendedColorType, ImageEncoder, RgbImage, codecs::png::PngEncoder};
use std::path::Path;

/// Writes `img` as a PNG file at `path`, atomically: the file appears complete or not at all.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    PngEncoder::new(&mut file)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            ExtendedColorType::Rgb8,
        )
        .map_err(|e| match e {
            image::ImageError::IoError(io) => Error::io(path, io),
            other => Error::io(path, std::io::Error::other(other)),
        })?;
    file.commit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::Frames;
    use crate::indices;
    use crate::indices::Plane;
    use nalgebra::Vector2;

    #[test]
    fn save_png_writes_a_png_that_decodes_at_the_expected_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.png");
        let values: Vec<f64> = (0..12 * 7).map(|k| k as f64).collect();
        let img = render_heatmap(
            &values,
            [12, 7],
            &HeatmapOptions {
                plot_size: Some([120, 70]),
                ..HeatmapOptions::default()
            },
        );
        save_png(&img, &path).unwrap();
        let back = image::open(&path).unwrap().to_rgb8();
        assert_eq!(back.dimensions(), img.dimensions());
        assert_eq!(back.as_raw(), img.as_raw());
        // only the file itself is left (no temporary)
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // a folder that does not exist is an I/O error naming the path
        let bad = dir.path().join("no/such/x.png");
        let e = save_png(&img, &bad).unwrap_err();
        assert!(
            matches!(e, Error::Io { .. }) && e.to_string().contains("no/such"),
            "{e}"
        );
    }

    /// Renders the example figures into `$DRMAP_PLOT_DIR` (default /tmp/plots):
    /// `cargo test --release --lib export::plot::tests::examples -- --ignored`.
    #[test]
    #[ignore]
    fn examples() {
        let dir = std::env::var("DRMAP_PLOT_DIR").unwrap_or_else(|_| "/tmp/plots".into());
        let dir = Path::new(&dir);
        std::fs::create_dir_all(dir).unwrap();

        // a smooth map over 1..179 × 1..179 with a NaN stripe
        let n = 179;
        let mut values = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let (a, b) = ((1 + i) as f64, (1 + j) as f64);
                let (x, y) = (a.to_radians(), b.to_radians());
                values[i * n + j] = if (100..104).contains(&j) {
                    f64::NAN
                } else {
                    0.5 * x.sin() * (0.8 * y).sin().powi(2)
                        + 0.1 * (-((a - 118.0).powi(2) + (b - 141.0).powi(2)) / 800.0).exp()
                };
            }
        }
        let x = MapAxis::degrees("q2 [deg]", 1.0, 179.0);
        let y = MapAxis::degrees("q4 [deg]", 1.0, 179.0);
        let peak = Peak::of_map(&values, [n, n], &x, &y);
        let opts = HeatmapOptions {
            x,
            y,
            title: "DRMM of link 2 (synthetic)".into(),
            colorbar_label: "DRMM link 2".into(),
            peak,
            ..HeatmapOptions::default()
        };
        save_png(
            &render_heatmap(&values, [n, n], &opts),
            &dir.join("heatmap.png"),
        )
        .unwrap();
        let small = HeatmapOptions {
            plot_size: Some([300, 300]),
            colormap: Colormap::Magma,
            log: true,
            font_size: 16.0,
            ..opts.clone()
        };
        save_png(
            &render_heatmap(&values, [n, n], &small),
            &dir.join("heatmap_small_log.png"),
        )
        .unwrap();

        // a large map (area averaged) with large values (a ×10ⁿ factor) and a tiny one
        let (a, b) = (1000, 600);
        let big: Vec<f64> = (0..a * b)
            .map(|k| {
                let (i, j) = ((k / b) as f64 / a as f64, (k % b) as f64 / b as f64);
                3e4 * (12.0 * i).sin() * (7.0 * j).cos() + 2e4
            })
            .collect();
        let (bx, by) = (
            MapAxis::degrees("q2 [deg]", -180.0, 180.0),
            MapAxis::degrees("q3 [deg]", -90.0, 90.0),
        );
        let big_opts = HeatmapOptions {
            peak: Peak::of_map(&big, [a, b], &bx, &by),
            x: bx,
            y: by,
            title: "DRMSI, s = 100".into(),
            colorbar_label: "DRMSI".into(),
            colormap: Colormap::Turbo,
            ..HeatmapOptions::default()
        };
        save_png(
            &render_heatmap(&big, [a, b], &big_opts),
            &dir.join("heatmap_large.png"),
        )
        .unwrap();
        let tiny = [0.1, 0.2, 0.3, 0.4, f64::NAN, 0.6, 0.7, 0.8, 0.9];
        let (tx, ty) = (
            MapAxis::degrees("q2 [deg]", 0.0, 90.0),
            MapAxis::degrees("q4 [deg]", 0.0, 90.0),
        );
        let tiny_opts = HeatmapOptions {
            peak: Peak::of_map(&tiny, [3, 3], &tx, &ty),
            x: tx,
            y: ty,
            title: "3 × 3".into(),
            ..HeatmapOptions::default()
        };
        save_png(
            &render_heatmap(&tiny, [3, 3], &tiny_opts),
            &dir.join("heatmap_tiny.png"),
        )
        .unwrap();

        // two curves
        let q: Vec<f64> = (1..=179).map(|d| d as f64).collect();
        let s1: Vec<f64> = q.iter().map(|d| d.to_radians().sin()).collect();
        let s2: Vec<f64> = q
            .iter()
            .map(|d| 0.8 * (2.0 * d.to_radians()).sin().abs())
            .collect();
        let lines = render_lines(
            &[
                Series::new("DRMM link 2 (normalised)", q.clone(), s1),
                Series::new("RMM link 2 (normalised)", q, s2).dashed(),
            ],
            &LinePlotOptions {
                title: "Along q4 = 130°".into(),
                x_label: "q2 [deg]".into(),
                y_label: "index / max".into(),
                x_degrees: true,
                ..LinePlotOptions::default()
            },
        );
        save_png(&lines, &dir.join("lines.png")).unwrap();

        // the paper arm at q = [−q2/2, q2, −(q2+q4)/2, q4], q4 = 130°, with the DRME and DME of
        // link 2 at its tip
        let robot = crate::testing::preset("paper");
        let q4 = 130f64.to_radians();
        let panels: Vec<ArmPanel> = [40.0f64, 80.0, 120.0]
            .iter()
            .map(|&d| {
                let q2 = d.to_radians();
                let q = [-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4];
                let joints: Vec<Vector2<f64>> = Frames::new(&robot, &q)
                    .skeleton(&robot)
                    .iter()
                    .map(|p| Plane::YZ.of(p))
                    .collect();
                let zero = nalgebra::DVector::zeros(3);
                let drme = indices::drme(&robot, &q, &[0.0; 4], &zero, 2)
                    .unwrap()
                    .project(Plane::YZ);
                let dme = indices::dme(&robot, &q, 2).unwrap().project(Plane::YZ);
                ArmPanel {
                    title: format!("q2 = {d}°"),
                    joints: joints.clone(),
                    ellipses: vec![
                        PlacedEllipse {
                            ellipse: dme,
                            at: joints[2],
                            color: palette(0),
                            scale: 0.05,
                            label: "DME link 2".into(),
                        },
                        PlacedEllipse {
                            ellipse: drme,
                            at: joints[2],
                            color: palette(1),
                            scale: 0.05,
                            label: "DRME link 2".into(),
                        },
                    ],
                }
            })
            .collect();
        let arms = render_arms(
            &panels,
            &ArmOptions {
                title: "paper arm, q4 = 130°, ellipses at 0.05 m per m/s²".into(),
                ..ArmOptions::default()
            },
        );
        save_png(&arms, &dir.join("arms.png")).unwrap();
        let grid = render_arms(
            &[panels.clone(), panels].concat(),
            &ArmOptions {
                columns: Some(2),
                panel_size: [300, 300],
                font_size: 16.0,
                ..ArmOptions::default()
            },
        );
        save_png(&grid, &dir.join("arms_grid.png")).unwrap();
    }
}
