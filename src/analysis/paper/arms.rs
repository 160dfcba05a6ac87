//! The arm drawn with its ellipses: Fig. 8, the DRMEs of links 1–3 along q2 ([`fig8`]), and
//! Fig. 2, the DMEs beside the DRMEs of one configuration ([`fig2`]).

use super::{PaperOptions, fmt_deg, paper_config};
use crate::algorithm::Frames;
use crate::analysis::report::nice_scale;
use crate::error::Result;
use crate::export::pictures::sig;
use crate::export::plot::{ArmOptions, ArmPanel, PlacedEllipse, palette, render_arms};
use crate::indices::{self, Plane};
use crate::model::Model;
use image::RgbImage;
use nalgebra::{DVector, Vector2};

/// Arm panels at q4 with the DRMEs of links 1–3; returns the picture and the ellipse scale.
pub(super) fn fig8(model: &Model, opts: &PaperOptions) -> Result<(RgbImage, f64)> {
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
pub(super) fn fig2(model: &Model, at: [f64; 2]) -> Result<(RgbImage, f64)> {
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
