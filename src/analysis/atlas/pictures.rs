//! The atlas's pictures ([`pictures`]): each link's map as a heatmap with its peak marked, then
//! the arm in three orthographic views at home and at each peak with every link's DRME, all
//! ellipsoids at one round scale.

use super::AtlasOptions;
use super::home::{Configuration, axis_label, with_unit};
use super::pages::LinkAtlas;
use crate::algorithm::Frames;
use crate::analysis::report::{Pictures, nice_scale};
use crate::error::Result;
use crate::export::map::MapMeta;
use crate::export::pictures::{Figure, read_map, sig};
use crate::export::plot::{
    HeatmapOptions, MapAxis, Peak, PlacedEllipsoid, ViewOptions, palette, render_heatmap,
    render_views,
};
use crate::indices::{self, Workspace};
use crate::model::{JointKind, Model};
use nalgebra::{DVector, Vector3};
use std::path::Path;

/// A link's DRME at its point.
type Drme = (usize, indices::Ellipsoid, Vector3<f64>);

/// One drawing of the arm: its file, its title and the configuration (user units).
struct ArmState {
    file: String,
    title: String,
    q: Vec<f64>,
}

/// The heatmap of each link's map and the three views at home and at each peak; returns the
/// figures and the DRMEs' drawing scale.
pub(super) fn pictures(
    model: &Model,
    opts: &AtlasOptions,
    out: &Path,
    home_q: &[f64],
    pages: &[LinkAtlas],
    metas: &[MapMeta],
) -> Result<(Vec<Figure>, f64)> {
    let links: Vec<usize> = pages.iter().map(|p| p.link).collect();
    let states = arm_states(model, home_q, pages);
    let ellipsoids: Vec<Vec<Drme>> = states
        .iter()
        .map(|s| drmes(model, &model.from_user(&s.q), &links))
        .collect::<Result<_>>()?;
    let scale = drme_scale(model, &states, &ellipsoids);
    let mut pictures = Pictures::new(out);
    for (p, meta) in pages.iter().zip(metas) {
        heatmap(&mut pictures, model, opts, p, meta)?;
    }
    for (state, ellipses) in states.iter().zip(&ellipsoids) {
        views(&mut pictures, model, state, ellipses, &links, scale)?;
    }
    Ok((pictures.figures, scale))
}

/// The arm at home, then at the peak of each link's map that has one.
fn arm_states(model: &Model, home_q: &[f64], pages: &[LinkAtlas]) -> Vec<ArmState> {
    let mut states = vec![ArmState {
        file: "home.png".into(),
        title: format!(
            "{} at home ({})",
            model.name,
            Configuration::of(model, home_q).text
        ),
        q: home_q.to_vec(),
    }];
    for p in pages {
        if let Some(peak) = &p.peak {
            states.push(ArmState {
                file: format!("link{}_peak.png", p.link),
                title: format!(
                    "{} at the DRMM peak of link {}: {} {} at {}",
                    model.name,
                    p.link,
                    sig(peak.value, 4),
                    p.unit,
                    peak.text
                ),
                q: peak.config.q.clone(),
            });
        }
    }
    states
}

/// The one scale of every DRME drawn: the largest semi-axis at a quarter of the arm's reach.
fn drme_scale(model: &Model, states: &[ArmState], ellipsoids: &[Vec<Drme>]) -> f64 {
    let largest = ellipsoids
        .iter()
        .flatten()
        .map(|(_, e, _)| e.semi_axes[0])
        .fold(0.0, f64::max);
    let reach = states
        .iter()
        .flat_map(|s| skeleton(model, &model.from_user(&s.q)))
        .map(|p| p.norm())
        .fold(0.0, f64::max);
    nice_scale(largest, 0.25 * reach.max(1e-3))
}

/// `linkJ_drmm.png`: the link's map over its pair, the peak marked.
fn heatmap(
    pictures: &mut Pictures,
    model: &Model,
    opts: &AtlasOptions,
    p: &LinkAtlas,
    meta: &MapMeta,
) -> Result<()> {
    let values = read_map(&pictures.out.join(&p.map), meta, 0)?;
    let axis = |a: usize| {
        let k = p.pair[a];
        let joint = &model.joints[k];
        let ax = &meta.slice.axes[a];
        let label = axis_label(model, k);
        match joint.kind {
            JointKind::Revolute => MapAxis::degrees(label, ax.from, ax.to),
            JointKind::Prismatic => MapAxis::new(label, ax.from, ax.to),
        }
    };
    let (x, y) = (axis(0), axis(1));
    let dims = [meta.shape[0] as usize, meta.shape[1] as usize];
    let peak = p.peak.as_ref().map(|pk| Peak {
        x: pk.at[0],
        y: pk.at[1],
        label: Some(format!(
            "peak {} at ({}, {})",
            // The summary's digits: with 3, a peak of 1.999 read "peak 2", like a count.
            sig(pk.value, 4),
            with_unit(model, p.pair[0], pk.at[0]),
            with_unit(model, p.pair[1], pk.at[1])
        )),
    });
    let img = render_heatmap(
        &values,
        dims,
        &HeatmapOptions {
            x,
            y,
            title: format!(
                "{}: DRMM of link {} over {} × {}, the others at home",
                model.name, p.link, p.pair_names[0], p.pair_names[1]
            ),
            colorbar_label: format!("drmm_{} [{}]", p.link, p.unit),
            colormap: opts.colormap,
            peak,
            ..HeatmapOptions::default()
        },
    );
    pictures.save(
        img,
        &format!("link{}_drmm.png", p.link),
        format!(
            "DRMM of link {} over {} × {} ({} × {} samples across their ranges), the other \
             joints at home, the peak marked; NaN cells grey",
            p.link, p.pair_names[0], p.pair_names[1], dims[0], dims[1]
        ),
    )
}

/// The three views of the arm in `state` with its DRMEs `ellipses` (of `links`, in colour order).
fn views(
    pictures: &mut Pictures,
    model: &Model,
    state: &ArmState,
    ellipses: &[Drme],
    links: &[usize],
    scale: f64,
) -> Result<()> {
    let subtitle = if ellipses.is_empty() {
        "the hand is singular here (the arm stretched): the DRMEs are undefined".to_string()
    } else {
        format!(
            "DRMEs at rest, hand acceleration 0, each at its link's point; 1 m s⁻²/(N m) \
             drawn as {} m",
            sig(scale, 3)
        )
    };
    let img = render_views(
        &skeleton(model, &model.from_user(&state.q)),
        &placed(ellipses, links, scale),
        &ViewOptions {
            title: state.title.clone(),
            subtitle,
            ..ViewOptions::default()
        },
    );
    pictures.save(
        img,
        &state.file,
        format!(
            "{}: three orthographic views with every link's DRME",
            state.title
        ),
    )
}

/// The ellipsoids as drawn: links that share a point (and so their DRME) once, named together.
fn placed(ellipses: &[Drme], links: &[usize], scale: f64) -> Vec<PlacedEllipsoid> {
    let mut placed: Vec<(Vec<usize>, PlacedEllipsoid)> = Vec::new();
    for (j, e, at) in ellipses {
        let same = placed.iter_mut().find(|(_, p)| {
            (p.at - at).norm() <= 1e-12
                && (p.ellipsoid.shape - e.shape).norm() <= 1e-9 * e.shape.norm().max(1e-300)
        });
        match same {
            Some((group, _)) => group.push(*j),
            None => placed.push((
                vec![*j],
                PlacedEllipsoid {
                    ellipsoid: e.clone(),
                    at: *at,
                    color: palette(links.iter().position(|l| l == j).unwrap_or(0)),
                    scale,
                    label: String::new(),
                },
            )),
        }
    }
    placed
        .into_iter()
        .map(|(group, mut p)| {
            p.label = match group[..] {
                [j] => format!("DRME link {j}"),
                _ => format!(
                    "DRME links {} (one point)",
                    group
                        .iter()
                        .map(|j| j.to_string())
                        .collect::<Vec<_>>()
                        .join(" = ")
                ),
            };
            p
        })
        .collect()
}

/// The arm as drawn: the base (the world's origin, where it is not joint 1's), joint 1's
/// origin, then every link point, the hand last (m).
fn skeleton(model: &Model, q: &[f64]) -> Vec<Vector3<f64>> {
    let points = Frames::new(model, q).skeleton(model);
    if points[0].norm() > 1e-9 {
        std::iter::once(Vector3::zeros()).chain(points).collect()
    } else {
        points
    }
}

/// The DRMEs of every link in `links` at q (model units), at rest with hand acceleration 0,
/// at their points; empty where the hand is singular (the DRME is undefined there).
fn drmes(model: &Model, q: &[f64], links: &[usize]) -> Result<Vec<Drme>> {
    if Workspace::new(model, q)?.hand_singular() {
        return Ok(Vec::new());
    }
    let n = model.n();
    let frames = Frames::new(model, q);
    links
        .iter()
        .map(|&j| {
            let e = indices::drme(
                model,
                q,
                &vec![0.0; n],
                &DVector::zeros(model.task.rows()),
                j,
            )?;
            Ok((j, e, frames.point(model, j)))
        })
        .collect()
}
