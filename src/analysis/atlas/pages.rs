//! One page of the atlas per link that has a DRMM: its map over the pair of joints it depends
//! on most ([`map_links`]), the map's peak, and what the summary says of it ([`LinkAtlas`]).

use super::home::{Configuration, with_unit};
use super::sensitivity::{LinkSensitivity, Sensitivities, choose_pair, drmms, hand_condition};
use super::{AtlasOptions, Step};
use crate::algorithm::Frames;
use crate::error::{Error, Result};
use crate::export::map::{MapMeta, Peak};
use crate::export::pictures::unit_of;
use crate::model::Model;
use crate::run::map::run_map;
use crate::run::pair::pair_slice;
use crate::run::{Backend, Job, Kind, Quantity};
use nalgebra::Vector3;
use serde::Serialize;
use std::path::Path;

/// One link's page of the atlas.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkAtlas {
    /// The link, 1-based.
    pub link: usize,
    /// The DRMM's generic rank (the number of singular values its product takes).
    pub rank: usize,
    /// The DRMM's unit.
    pub unit: String,
    /// The pair mapped (0-based joint indices, in joint order).
    pub pair: [usize; 2],
    /// Their names.
    pub pair_names: [String; 2],
    /// The sensitivity of this link's DRMM to every joint (q1 first).
    pub sensitivity: Vec<f64>,
    /// The map's folder, relative to the atlas folder.
    pub map: String,
    /// The peak: value, and the whole configuration where it occurs; `None` where no cell is
    /// finite.
    pub peak: Option<PeakAt>,
    /// The DRMM at home by the reference (NaN where the hand is singular there).
    pub at_home: f64,
    /// The earlier link whose point is this link's point (two joint origins that coincide, as
    /// in a spherical wrist): its DRMM is the same.
    pub same_point_as: Option<usize>,
    /// Whether the map is zero to rounding (its peak below 1e−6 of the link's median over
    /// random configurations): at this home a joint held still keeps the link from moving.
    pub degenerate: bool,
    /// Seconds of the map run (computing and writing).
    pub map_s: f64,
}

/// A map's peak.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakAt {
    /// Its value, as the backend computed it.
    pub value: f64,
    /// The pair's values there, user units.
    pub at: [f64; 2],
    /// The same for reading: `S2 = 31.33°, E1 = 19.57°`.
    pub text: String,
    /// The whole configuration there.
    pub config: Configuration,
    /// σ_r/σ₁ of the hand's task Jacobian there (r the task's generic rank): near 0 the peak
    /// lies beside a singularity of the hand, where the DRMM changes fast.
    pub hand_condition: f64,
}

/// What the pages need of the home configuration.
pub(super) struct Home {
    /// Its values in user units.
    pub q: Vec<f64>,
    /// Every link's DRMM there, by the reference.
    drmm: Vec<f64>,
    /// Every link's point there.
    points: Vec<Vector3<f64>>,
}

impl Home {
    /// The home `q` (user units) of `model`.
    pub fn new(model: &Model, q: Vec<f64>) -> Result<Home> {
        let at = model.from_user(&q);
        Ok(Home {
            drmm: drmms(model, &at)?,
            points: Frames::new(model, &at).points(model),
            q,
        })
    }
}

/// Maps every link of `sens` over its pair at home on `backend` into `out/maps/linkJ/`; returns
/// the pages and the maps' metadata, in link order.
pub(super) fn map_links(
    backend: &mut dyn Backend,
    model: &Model,
    opts: &AtlasOptions,
    out: &Path,
    home: &Home,
    sens: &Sensitivities,
    progress: &mut dyn FnMut(Step),
) -> Result<(Vec<LinkAtlas>, Vec<MapMeta>)> {
    let mut pages = Vec::new();
    let mut metas = Vec::new();
    for s in &sens.links {
        let (mut page, meta) = map_link(backend, model, opts, out, home, s, progress)?;
        page.same_point_as = same_point(&pages, home, s);
        pages.push(page);
        metas.push(meta);
    }
    Ok((pages, metas))
}

/// One link's page (without the earlier link it may share its point with): its pair, its map
/// (written), the peak.
fn map_link(
    backend: &mut dyn Backend,
    model: &Model,
    opts: &AtlasOptions,
    out: &Path,
    home: &Home,
    s: &LinkSensitivity,
    progress: &mut dyn FnMut(Step),
) -> Result<(LinkAtlas, MapMeta)> {
    let link = s.link;
    let pair = choose_pair(model, &s.per_joint).ok_or_else(|| {
        Error::Argument(format!(
            "link {link}: fewer than two joints of '{}' can be swept",
            model.name
        ))
    })?;
    let names = pair.map(|k| model.joints[k].name.clone());
    let job = Job::builder(model.clone(), pair_slice(model, pair, &home.q, opts.steps)?)
        .quantities(vec![Quantity {
            kind: Kind::Drmm,
            link,
        }])
        .ignore_limits(opts.ignore_limits)
        .build()?;
    progress(Step::Map {
        link,
        pair: names.clone(),
        cells: job.len(),
    });
    let dir = format!("maps/link{link}");
    let meta = run_map(backend, &job, &out.join(&dir), None, &mut |_, _| {})?;
    let peak = meta.maps[0]
        .peak
        .as_ref()
        .map(|p| peak_at(model, &job, pair, &names, p));
    progress(Step::Mapped {
        link,
        peak: peak.as_ref().map(|p| p.value),
        seconds: meta.timings.total_s,
    });
    let page = LinkAtlas {
        link,
        rank: model.ranks().drmm[link - 1],
        unit: unit_of(&format!("drmm_{link}"), model.ranks()),
        pair,
        pair_names: names,
        sensitivity: s.per_joint.clone(),
        map: dir,
        peak,
        at_home: home.drmm[link - 1],
        same_point_as: None,
        degenerate: meta.maps[0]
            .peak
            .as_ref()
            .is_some_and(|p| p.value.abs() < 1e-6 * s.median),
        map_s: meta.timings.total_s,
    };
    Ok((page, meta))
}

/// The peak `p` of a link's map over `pair` (named `names`) of `job`.
fn peak_at(model: &Model, job: &Job, pair: [usize; 2], names: &[String; 2], p: &Peak) -> PeakAt {
    let q = job.slice.user_config(p.index);
    PeakAt {
        value: p.value,
        at: [p.at[0], p.at[1]],
        text: format!(
            "{} = {}, {} = {}",
            names[0],
            with_unit(model, pair[0], p.at[0]),
            names[1],
            with_unit(model, pair[1], p.at[1])
        ),
        config: Configuration::of(model, &q),
        hand_condition: hand_condition(model, &model.from_user(&q)),
    }
}

/// The earlier link whose point is the same as `s`'s at home and whose sensitivities are the
/// same everywhere they were sampled.
fn same_point(earlier: &[LinkAtlas], home: &Home, s: &LinkSensitivity) -> Option<usize> {
    earlier
        .iter()
        .find(|p| {
            (home.points[p.link - 1] - home.points[s.link - 1]).norm() <= 1e-12
                && p.sensitivity
                    .iter()
                    .zip(&s.per_joint)
                    .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300))
        })
        .map(|p| p.link)
}
