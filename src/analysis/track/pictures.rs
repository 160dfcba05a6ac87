//! The pictures of `drmap track --png` (docs/tracking.md#pictures): the objective along the path
//! for every method, and the arm drawn along the path at regular intervals with the hand's path.

use super::{HandPath, Tracked};
use crate::algorithm::Frames;
use crate::export::pictures::{sig, unit_of};
use crate::export::plot::{
    ArmOptions, ArmPanel, ArmTrace, LinePlotOptions, Series, palette, render_arms_with_traces,
    render_lines,
};
use crate::indices::Plane;
use crate::model::Model;
use image::RgbImage;
use nalgebra::Vector2;

/// Poses drawn along the path in each panel of the arm picture (the last in full).
pub const POSES: usize = 8;

/// The colour of the hand's path.
const PATH_COLOR: [u8; 3] = [214, 39, 40];

/// w along the path (against t), one curve per method.
pub fn objective_plot(model: &Model, name: &str, runs: &[Tracked]) -> RgbImage {
    let unit = unit_of(name, model.ranks());
    let series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(k, run)| {
            let s = Series::new(
                format!("{} (mean {})", run.method.name(), sig(run.mean(), 4)),
                run.t.clone(),
                run.objective.clone(),
            )
            .with_color(palette(k));
            if k % 2 == 1 { s.dashed() } else { s }
        })
        .collect();
    render_lines(
        &series,
        &LinePlotOptions {
            title: format!("{name} along the hand's path, {}", model.name),
            x_label: "t [s]".into(),
            y_label: if unit.is_empty() {
                name.to_string()
            } else {
                format!("{name} [{unit}]")
            },
            ..LinePlotOptions::default()
        },
    )
}

/// The samples at which poses are drawn: [`POSES`] at regular intervals, the last included.
pub fn pose_samples(len: usize) -> Vec<usize> {
    let count = POSES.min(len);
    (0..count)
        .map(|i| {
            if count == 1 {
                len - 1
            } else {
                i * (len - 1) / (count - 1)
            }
        })
        .collect()
}

/// The arm along the path: per method, the arm at [`POSES`] regular samples (the last in
/// full, the earlier ones lighter) and the hand's path; a planar arm in its y–z plane, a
/// spatial one in three orthographic views (y–z, x–z, x–y) side by side.
pub fn arm_picture(model: &Model, path: &HandPath, runs: &[Tracked]) -> RgbImage {
    let planes: Vec<(Plane, &str)> = if model.is_planar() {
        vec![(Plane::YZ, "")]
    } else {
        vec![
            (Plane::YZ, ", y–z"),
            (Plane::XZ, ", x–z"),
            (Plane::XY, ", x–y"),
        ]
    };
    let mut panels = Vec::new();
    let mut traces = Vec::new();
    for run in runs {
        let skeletons: Vec<Vec<nalgebra::Vector3<f64>>> = pose_samples(run.q.len())
            .iter()
            .map(|&k| Frames::new(model, &run.q[k]).skeleton(model))
            .collect();
        for (plane, view) in &planes {
            let flat = |pts: &Vec<nalgebra::Vector3<f64>>| -> Vec<Vector2<f64>> {
                pts.iter().map(|p| plane.of(p)).collect()
            };
            let (last, earlier) = skeletons.split_last().expect("a path has samples");
            panels.push(ArmPanel {
                title: format!("{}{view}", run.method.name()),
                joints: flat(last),
                ellipses: vec![],
            });
            traces.push(ArmTrace {
                poses: earlier.iter().map(flat).collect(),
                path: path.points.iter().map(|p| plane.of(p)).collect(),
                path_color: PATH_COLOR,
            });
        }
    }
    let step = pose_samples(path.len());
    let every = if step.len() > 1 {
        (path.t[step[1]] - path.t[0]).abs()
    } else {
        0.0
    };
    let (y_label, z_label) = if model.is_planar() {
        ("y [m]", "z [m]")
    } else {
        ("first axis [m]", "second axis [m]")
    };
    render_arms_with_traces(
        &panels,
        &traces,
        &ArmOptions {
            title: format!(
                "{}: the arm every {every:.3} s (grey, last in black), the hand's path in red",
                model.name
            ),
            columns: Some(if model.is_planar() { runs.len() } else { 3 }),
            panel_size: [360, 360],
            y_label: y_label.into(),
            z_label: z_label.into(),
            ..ArmOptions::default()
        },
    )
}
