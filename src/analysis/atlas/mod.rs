//! An atlas of any arm (`drmap atlas`, docs/atlas.md#atlas): for every link that has a DRMM, its map
//! over the pair of joints it depends on most, the others at a stated home configuration; the
//! peak of each map; the arm in three orthographic views at home and at each peak with every
//! link's DRME; and a summary (`summary.md`, `summary.json`) with the peaks and the timings.
//!
//! - **Home** ([`home`]): the middle of each joint's range (continuous joints 0°, prismatic
//!   joints without limits 0 m), or the configuration the user gives.
//! - **Sensitivity** ([`sensitivities`], docs/atlas.md#choosing-the-pair): for link j and joint k, the mean over random
//!   configurations within the limits of |wₖ ∂drmm_j/∂qₖ|, wₖ the width of joint k's range
//!   (rad or m), the derivative by central differences of the f64 reference
//!   ([`crate::indices`]). Weighting by the width makes it the change of drmm_j across the
//!   map's whole axis (to first order), in the index's own unit whatever the joint's unit. The
//!   mean of absolute values, not of squares: squares let a few configurations near a kink of
//!   the index decide, and their ranking of the joints changed from one set of 256 samples to
//!   the next where the absolute values' did not. Configurations where the hand's task is near
//!   singular (σ_r/σ₁ of Jₙ below [`WELL_CONDITIONED`]) are left out: the DRMM is discontinuous
//!   there and a difference across the jump says nothing about a joint.
//! - **Pair** ([`choose_pair`]): the two joints of largest sensitivity (joints whose range is a
//!   single value cannot be swept and are not candidates), in joint order.
//! - **Maps**: each link's DRMM over its pair, both axes across the joints' ranges (rounded
//!   inwards to 0.001° or 1 µm so that both ends lie within the limits), on the backend given
//!   (`--backend auto`'s choice), as NPY and map.json under `maps/linkJ/`.

use crate::algorithm::{Frames, task_jacobian};
use crate::engine::{Backend, BackendInfo, Job, Kind, Quantity};
use crate::error::{Error, Result};
use crate::export::atomic::{create_folder, write_bytes};
use crate::export::map::MapMeta;
use crate::export::pictures::{Figure, read_map, sig, unit_of};
use crate::export::plot::{
    Colormap, HeatmapOptions, MapAxis, Peak, PlacedEllipsoid, ViewOptions, palette, render_heatmap,
    render_views, save_png,
};
use crate::indices::{self, Workspace, singular_values};
use crate::model::{JointKind, Model};
use crate::run::map::{describe_model, run_map};
use crate::slice::Slice;
use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// σ_r/σ₁ of the hand's task Jacobian under which a sample is left out of the sensitivities.
pub const WELL_CONDITIONED: f64 = 1e-2;
/// The step of the central differences, in model units (rad or m).
pub const STEP: f64 = 1e-5;
/// The seed of the sensitivity samples (fixed: the same arm gets the same pairs).
pub const SEED: u64 = 0xa71a5;
/// The most samples per axis of a map.
pub const MAX_STEPS: usize = 4096;

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasOptions {
    /// Samples per axis of each link's map.
    pub steps: usize,
    /// The home configuration in user units (degrees or metres, q1 first); `None`: the middle
    /// of each joint's range.
    pub at: Option<Vec<f64>>,
    /// Random configurations of the sensitivity estimate.
    pub samples: usize,
    /// Compute map cells outside the joint limits too (else NaN; the axes span the limits, so
    /// this matters only where `at` lies outside them).
    pub ignore_limits: bool,
    /// The colour map of the heatmaps.
    pub colormap: Colormap,
}

impl Default for AtlasOptions {
    fn default() -> AtlasOptions {
        AtlasOptions {
            steps: 128,
            at: None,
            samples: 1024,
            ignore_limits: false,
            colormap: Colormap::Viridis,
        }
    }
}

/// A step of the atlas, for progress messages.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Estimating the sensitivities from this many configurations.
    Sensitivity {
        /// Configurations drawn.
        samples: usize,
    },
    /// Mapping link `link` over the joints `pair` (their names).
    Map {
        /// The link.
        link: usize,
        /// The names of the two joints.
        pair: [String; 2],
        /// Cells of the map.
        cells: u64,
    },
    /// A map done: its peak value and compute time.
    Mapped {
        /// The link.
        link: usize,
        /// The peak, where a cell is finite.
        peak: Option<f64>,
        /// Seconds of the whole map run.
        seconds: f64,
    },
    /// Drawing the pictures.
    Pictures,
}

/// The middle of each joint's range in user units (degrees or metres): 0 for continuous
/// joints and for prismatic joints without limits.
pub fn middle(model: &Model) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| j.limits.map_or(0.0, |[lo, hi]| j.to_user(0.5 * (lo + hi))))
        .collect()
}

/// The home configuration in user units: `at` (checked: one finite value per joint, within the
/// limits unless `ignore_limits`) or the middle of each joint's range.
pub fn home(model: &Model, at: Option<&[f64]>, ignore_limits: bool) -> Result<Vec<f64>> {
    let Some(at) = at else {
        return Ok(middle(model));
    };
    let n = model.n();
    if at.len() != n {
        return Err(Error::Argument(format!(
            "--at: {} values given, the arm has {n} joints (q1…q{n}: {})",
            at.len(),
            model.joint_names().join(", ")
        )));
    }
    for (k, (joint, &v)) in model.joints.iter().zip(at).enumerate() {
        if !v.is_finite() {
            return Err(Error::Argument(format!(
                "--at: q{} ({}) = {v} is not a finite number",
                k + 1,
                joint.name
            )));
        }
        if let Some([lo, hi]) = joint.limits
            && !ignore_limits
            && !(lo..=hi).contains(&joint.from_user(v))
        {
            return Err(Error::Argument(format!(
                "--at: q{} ({}) = {v} {} is outside its limits {} … {} {} (give --ignore-limits \
                 to map there anyway)",
                k + 1,
                joint.name,
                joint.unit(),
                sig(joint.to_user(lo), 6),
                sig(joint.to_user(hi), 6),
                joint.unit()
            )));
        }
    }
    Ok(at.to_vec())
}

/// The span of joint k's map axis in user units: its range (the limits; ±180° for continuous
/// joints, ±0.5 m for unlimited prismatic ones), rounded inwards to 0.001° or 1 µm so that both
/// ends lie within the limits after the conversion to radians.
pub fn axis_span(model: &Model, k: usize) -> (f64, f64) {
    let joint = &model.joints[k];
    let [lo, hi] = joint.sample_range();
    let grid = match joint.kind {
        JointKind::Revolute => 1e3,
        JointKind::Prismatic => 1e6,
    };
    let mut from = (joint.to_user(lo) * grid).ceil() / grid;
    let mut to = (joint.to_user(hi) * grid).floor() / grid;
    while joint.from_user(from) < lo {
        from += 1.0 / grid;
    }
    while joint.from_user(to) > hi {
        to -= 1.0 / grid;
    }
    (from, to.max(from))
}

/// The slice of `pair` (joint indices) over their spans at `steps` each, every other joint at
/// `home` (user units). Joints are named by their own names, as a user would write it.
pub fn pair_slice(model: &Model, pair: [usize; 2], home: &[f64], steps: usize) -> Result<Slice> {
    let names = model.joint_names();
    let axes: Vec<String> = pair
        .iter()
        .map(|&k| {
            let (from, to) = axis_span(model, k);
            format!("{}={from}:{to}:{steps}", names[k])
        })
        .collect();
    let set: Vec<String> = (0..model.n())
        .filter(|k| !pair.contains(k))
        .map(|k| format!("{}={}", names[k], home[k]))
        .collect();
    Slice::parse_named(&names, &axes, &set)
}

/// How much each link's DRMM depends on each joint ([`sensitivities`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivities {
    /// What was computed, in words.
    pub method: String,
    /// Configurations drawn.
    pub samples: usize,
    /// Of them, those where the hand's task is well conditioned.
    pub well_conditioned: usize,
    /// The central differences' step, rad or m.
    pub step: f64,
    /// The samples' seed.
    pub seed: u64,
    /// Per link that has a DRMM.
    pub links: Vec<LinkSensitivity>,
}

/// One link's sensitivities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkSensitivity {
    /// The link, 1-based.
    pub link: usize,
    /// Samples where every difference of this link's DRMM was finite.
    pub used: usize,
    /// Per joint (q1 first): the mean of |wₖ ∂drmm_j/∂qₖ|, in drmm_j's unit.
    pub per_joint: Vec<f64>,
    /// The median of drmm_j over the samples used: a typical value, to tell a map that is zero
    /// to rounding at its home from one that is merely small.
    pub median: f64,
}

/// DRMMs of every link (NaN where the link has none or the hand is singular) at q (model
/// units), as the reference computes them (the product of the generic rank's largest singular
/// values of Λⱼ), without the reference's other indices.
fn drmms(model: &Model, q: &[f64]) -> Result<Vec<f64>> {
    let ws = Workspace::new(model, q)?;
    let ranks = &model.ranks().drmm;
    if ws.hand_singular() {
        return Ok(vec![f64::NAN; ranks.len()]);
    }
    Ok(ranks
        .iter()
        .enumerate()
        .map(|(j, &r)| {
            if r == 0 {
                f64::NAN
            } else {
                singular_values(&ws.lambda(j + 1)).iter().take(r).product()
            }
        })
        .collect())
}

/// The sensitivities of every link's DRMM to every joint (the module's docs say how), from
/// `samples` configurations drawn uniformly within the joints' ranges with `seed`.
pub fn sensitivities(model: &Model, samples: usize, seed: u64) -> Result<Sensitivities> {
    let n = model.n();
    let links = model.ranks().links(Kind::Drmm);
    let task_rank = model.ranks().task;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let ranges: Vec<[f64; 2]> = model.joints.iter().map(|j| j.sample_range()).collect();
    let configs: Vec<Vec<f64>> = (0..samples)
        .map(|_| {
            ranges
                .iter()
                .map(|&[lo, hi]| {
                    if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    }
                })
                .collect()
        })
        .collect();
    // per sample: None where the task is near singular, else drmm_j and ∂drmm_j/∂q_k for
    // every (j, k)
    type Sample = (Vec<f64>, Vec<Vec<f64>>);
    let derivatives: Vec<Option<Sample>> = configs
        .par_iter()
        .map(|q| -> Result<Option<Sample>> {
            crate::interrupt::check()?;
            if task_rank == 0 || hand_condition(model, q) < WELL_CONDITIONED {
                return Ok(None);
            }
            let value = drmms(model, q)?;
            let mut d = vec![vec![0.0; n]; n - 1];
            for k in 0..n {
                let mut plus = q.clone();
                let mut minus = q.clone();
                plus[k] += STEP;
                minus[k] -= STEP;
                let (a, b) = (drmms(model, &plus)?, drmms(model, &minus)?);
                for j in 0..n - 1 {
                    d[j][k] = (a[j] - b[j]) / (2.0 * STEP);
                }
            }
            Ok(Some((value, d)))
        })
        .collect::<Result<_>>()?;
    let well_conditioned = derivatives.iter().filter(|d| d.is_some()).count();
    let links = links
        .iter()
        .map(|&link| {
            let (values, rows): (Vec<f64>, Vec<&Vec<f64>>) = derivatives
                .iter()
                .flatten()
                .map(|(v, d)| (v[link - 1], &d[link - 1]))
                .filter(|(v, row)| v.is_finite() && row.iter().all(|x| x.is_finite()))
                .unzip();
            let per_joint = (0..n)
                .map(|k| {
                    let width = ranges[k][1] - ranges[k][0];
                    rows.iter().map(|row| (width * row[k]).abs()).sum::<f64>()
                        / rows.len().max(1) as f64
                })
                .collect();
            LinkSensitivity {
                link,
                used: rows.len(),
                per_joint,
                median: median(values),
            }
        })
        .collect();
    Ok(Sensitivities {
        method: format!(
            "mean over random configurations within the joint limits (hand task σ_r/σ₁ ≥ {}) of \
             |w_k ∂drmm_j/∂q_k|, w_k the width of joint k's range (rad or m), by central \
             differences (step {STEP:e}) of the f64 reference",
            WELL_CONDITIONED
        ),
        samples,
        well_conditioned,
        step: STEP,
        seed,
        links,
    })
}

/// σ_r/σ₁ of the hand's task Jacobian at q (model units), r the task's generic rank.
fn hand_condition(model: &Model, q: &[f64]) -> f64 {
    let s = singular_values(&task_jacobian(model, &Frames::new(model, q)));
    match model.ranks().task {
        0 => 0.0,
        r => s[r - 1] / s[0],
    }
}

/// The median of `v` (NaN for none).
fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The two joints of largest sensitivity among those whose range is wider than a point, in
/// joint order; `None` where fewer than two joints can be swept or no sensitivity is finite.
pub fn choose_pair(model: &Model, per_joint: &[f64]) -> Option<[usize; 2]> {
    let mut order: Vec<usize> = (0..model.n())
        .filter(|&k| {
            let (from, to) = axis_span(model, k);
            to > from && per_joint[k].is_finite()
        })
        .collect();
    // largest first; ties to the earlier joint
    order.sort_by(|&a, &b| per_joint[b].total_cmp(&per_joint[a]).then(a.cmp(&b)));
    match order[..] {
        [a, b, ..] => Some([a.min(b), a.max(b)]),
        _ => None,
    }
}

/// A configuration as the summary gives it: each joint's name and value in user units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Configuration {
    /// Values, q1 first, in degrees or metres.
    pub q: Vec<f64>,
    /// `q1=0,q2=…` with the joints' own names: `S1=0, S2=30, …`.
    pub text: String,
}

impl Configuration {
    fn of(model: &Model, q: &[f64]) -> Configuration {
        Configuration {
            q: q.to_vec(),
            text: model
                .joints
                .iter()
                .zip(q)
                .map(|(j, v)| format!("{}={}", j.name, fmt_value(j, *v)))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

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

/// Where the time went, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct AtlasTimings {
    /// The sensitivity estimate.
    pub sensitivity_s: f64,
    /// Every map, computing and writing.
    pub maps_s: f64,
    /// Of that, the engines' own time (`compute_s` of each map.json).
    pub compute_s: f64,
    /// The pictures.
    pub pictures_s: f64,
    /// The whole atlas.
    pub total_s: f64,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// drmap's version.
    pub drmap_version: String,
    /// The arm, as map.json describes it.
    pub robot: serde_json::Value,
    /// Who computed the maps.
    pub backend: BackendInfo,
    /// Samples per axis of each map.
    pub steps: usize,
    /// The home configuration, and whether it is the middle of the ranges or was given.
    pub home: Configuration,
    /// `middle of each joint's range` or `given (--at)`.
    pub home_is: String,
    /// Whether the hand is singular at home (then no DRME is drawn there).
    pub home_hand_singular: bool,
    /// The sensitivity estimate.
    pub sensitivity: Sensitivities,
    /// One entry per link that has a DRMM.
    pub links: Vec<LinkAtlas>,
    /// Metres of drawing per m s⁻²/(N m) of the DRMEs in every picture of the arm.
    pub drme_scale: f64,
    /// The pictures, in order.
    pub figures: Vec<Figure>,
    /// Where the time went.
    pub timings: AtlasTimings,
}

/// Writes the atlas of `model` into `out` (created if missing; every file written atomically,
/// the summaries last) with maps on `backend`.
pub fn atlas(
    backend: &mut dyn Backend,
    model: &Model,
    opts: &AtlasOptions,
    out: &Path,
    progress: &mut dyn FnMut(Step),
) -> Result<Summary> {
    let start = Instant::now();
    if !(2..=MAX_STEPS).contains(&opts.steps) {
        return Err(Error::Argument(format!(
            "--steps {}: expected 2…{MAX_STEPS} samples per axis",
            opts.steps
        )));
    }
    if !(8..=1 << 16).contains(&opts.samples) {
        return Err(Error::Argument(format!(
            "--samples {}: expected 8…65536 configurations",
            opts.samples
        )));
    }
    let links = model.ranks().links(Kind::Drmm);
    if links.is_empty() {
        return Err(Error::Argument(format!(
            "'{}' has no link with a DRMM (every link's generic rank is 0: nothing can move while \
             the hand holds its {:?} task)",
            model.name, model.task
        )));
    }
    let home_q = home(model, opts.at.as_deref(), opts.ignore_limits)?;
    create_folder(out)?;

    progress(Step::Sensitivity {
        samples: opts.samples,
    });
    let t = Instant::now();
    let sens = sensitivities(model, opts.samples, SEED)?;
    let sensitivity_s = t.elapsed().as_secs_f64();
    if sens.well_conditioned == 0 {
        return Err(Error::Argument(format!(
            "'{}': the hand's task is near singular at every one of {} random configurations; \
             no sensitivity can be estimated",
            model.name, opts.samples
        )));
    }

    let t = Instant::now();
    let home_model = model_q(model, &home_q);
    let home_drmm = drmms(model, &home_model)?;
    let home_points = Frames::new(model, &home_model).points(model);
    let mut pages = Vec::new();
    let mut compute_s = 0.0;
    let mut metas = Vec::new();
    for s in &sens.links {
        let link = s.link;
        let pair = choose_pair(model, &s.per_joint).ok_or_else(|| {
            Error::Argument(format!(
                "link {link}: fewer than two joints of '{}' can be swept",
                model.name
            ))
        })?;
        let names = pair.map(|k| model.joints[k].name.clone());
        let slice = pair_slice(model, pair, &home_q, opts.steps)?;
        let job = Job::builder(model.clone(), slice)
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
        compute_s += meta.timings.compute_s;
        let peak = meta.maps[0].peak.as_ref().map(|p| {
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
                hand_condition: hand_condition(model, &model_q(model, &q)),
            }
        });
        progress(Step::Mapped {
            link,
            peak: peak.as_ref().map(|p| p.value),
            seconds: meta.timings.total_s,
        });
        pages.push(LinkAtlas {
            link,
            rank: model.ranks().drmm[link - 1],
            unit: unit_of(&format!("drmm_{link}"), model.ranks()),
            pair,
            pair_names: names,
            sensitivity: s.per_joint.clone(),
            map: dir,
            peak,
            at_home: home_drmm[link - 1],
            // the same point at home and the same sensitivities everywhere they were sampled
            same_point_as: pages
                .iter()
                .find(|p: &&LinkAtlas| {
                    (home_points[p.link - 1] - home_points[link - 1]).norm() <= 1e-12
                        && p.sensitivity
                            .iter()
                            .zip(&s.per_joint)
                            .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300))
                })
                .map(|p| p.link),
            degenerate: meta.maps[0]
                .peak
                .as_ref()
                .is_some_and(|p| p.value.abs() < 1e-6 * s.median),
            map_s: meta.timings.total_s,
        });
        metas.push(meta);
    }
    let maps_s = t.elapsed().as_secs_f64();

    progress(Step::Pictures);
    let t = Instant::now();
    let home_singular = Workspace::new(model, &home_model)?.hand_singular();
    let (figures, drme_scale) = pictures(model, opts, out, &home_q, &pages, &metas)?;
    let pictures_s = t.elapsed().as_secs_f64();

    let mut summary = Summary {
        drmap_version: env!("CARGO_PKG_VERSION").into(),
        robot: describe_model(model),
        backend: backend.info(),
        steps: opts.steps,
        home: Configuration::of(model, &home_q),
        home_is: if opts.at.is_some() {
            "given with --at".into()
        } else {
            "the middle of each joint's range".into()
        },
        home_hand_singular: home_singular,
        sensitivity: sens,
        links: pages,
        drme_scale,
        figures,
        timings: AtlasTimings {
            sensitivity_s,
            maps_s,
            compute_s,
            pictures_s,
            total_s: 0.0,
        },
    };
    summary.timings.total_s = start.elapsed().as_secs_f64();
    crate::interrupt::check()?;
    write_bytes(&out.join("summary.md"), summary.markdown().as_bytes())?;
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    write_bytes(&out.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// A configuration in user units as model units (rad or m).
fn model_q(model: &Model, q: &[f64]) -> Vec<f64> {
    model
        .joints
        .iter()
        .zip(q)
        .map(|(j, &v)| j.from_user(v))
        .collect()
}

/// A joint's value for reading: degrees to 0.01°, metres to 0.1 mm, without trailing zeros
/// (`118`, `90.5`, `-166`); the JSON keeps every digit.
fn fmt_value(joint: &crate::model::Joint, v: f64) -> String {
    let decimals = match joint.kind {
        JointKind::Revolute => 2,
        JointKind::Prismatic => 4,
    };
    let s = format!("{v:.decimals$}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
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
fn drmes(
    model: &Model,
    q: &[f64],
    links: &[usize],
) -> Result<Vec<(usize, indices::Ellipsoid, Vector3<f64>)>> {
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

/// A round drawing scale (1, 2 or 5 × 10ᵏ m per unit) that draws `largest` at most `target` m.
fn nice_scale(largest: f64, target: f64) -> f64 {
    if !(largest > 0.0 && largest.is_finite()) {
        return 1.0;
    }
    let raw = target / largest;
    let base = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * base)
        .find(|&s| s <= raw)
        .unwrap_or(base)
}

/// The heatmap of each link's map and the three views at home and at each peak; returns the
/// figures and the DRMEs' drawing scale.
fn pictures(
    model: &Model,
    opts: &AtlasOptions,
    out: &Path,
    home_q: &[f64],
    pages: &[LinkAtlas],
    metas: &[MapMeta],
) -> Result<(Vec<Figure>, f64)> {
    let links: Vec<usize> = pages.iter().map(|p| p.link).collect();
    let mut states: Vec<(String, String, Vec<f64>)> = vec![(
        "home.png".into(),
        format!(
            "{} at home ({})",
            model.name,
            Configuration::of(model, home_q).text
        ),
        home_q.to_vec(),
    )];
    for p in pages {
        if let Some(peak) = &p.peak {
            states.push((
                format!("link{}_peak.png", p.link),
                format!(
                    "{} at the DRMM peak of link {}: {} {} at {}",
                    model.name,
                    p.link,
                    sig(peak.value, 4),
                    p.unit,
                    peak.text
                ),
                peak.config.q.clone(),
            ));
        }
    }
    let ellipsoids: Vec<Vec<(usize, indices::Ellipsoid, Vector3<f64>)>> = states
        .iter()
        .map(|(_, _, q)| drmes(model, &model_q(model, q), &links))
        .collect::<Result<_>>()?;
    let largest = ellipsoids
        .iter()
        .flatten()
        .map(|(_, e, _)| e.semi_axes[0])
        .fold(0.0, f64::max);
    let reach = states
        .iter()
        .flat_map(|(_, _, q)| skeleton(model, &model_q(model, q)))
        .map(|p| p.norm())
        .fold(0.0, f64::max);
    let scale = nice_scale(largest, 0.25 * reach.max(1e-3));

    let mut figures = Vec::new();
    let mut save = |img: image::RgbImage, file: String, caption: String| -> Result<()> {
        crate::interrupt::check()?;
        save_png(&img, &out.join(&file))?;
        figures.push(Figure {
            file,
            width: img.width(),
            height: img.height(),
            caption,
        });
        Ok(())
    };
    for (p, meta) in pages.iter().zip(metas) {
        let values = read_map(&out.join(&p.map), meta, 0)?;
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
        save(
            img,
            format!("link{}_drmm.png", p.link),
            format!(
                "DRMM of link {} over {} × {} ({} × {} samples across their ranges), the other \
                 joints at home, the peak marked; NaN cells grey",
                p.link, p.pair_names[0], p.pair_names[1], dims[0], dims[1]
            ),
        )?;
    }
    for ((file, title, q), ellipses) in states.iter().zip(&ellipsoids) {
        // links that share a point (and so their DRME) are drawn once, named together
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
        let placed: Vec<PlacedEllipsoid> = placed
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
            .collect();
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
            &skeleton(model, &model_q(model, q)),
            &placed,
            &ViewOptions {
                title: title.clone(),
                subtitle,
                ..ViewOptions::default()
            },
        );
        save(
            img,
            file.clone(),
            format!("{title}: three orthographic views with every link's DRME"),
        )?;
    }
    Ok((figures, scale))
}

/// `S2 (q2) [deg]`, or `q2 [deg]` where the joint has no name of its own.
fn axis_label(model: &Model, k: usize) -> String {
    let joint = &model.joints[k];
    let number = format!("q{}", k + 1);
    if joint.name == number {
        format!("{number} [{}]", joint.unit())
    } else {
        format!("{} ({number}) [{}]", joint.name, joint.unit())
    }
}

/// `30°` or `0.02 m`.
fn with_unit(model: &Model, k: usize, v: f64) -> String {
    match model.joints[k].kind {
        JointKind::Revolute => format!("{}°", fmt_value(&model.joints[k], v)),
        JointKind::Prismatic => format!("{} m", fmt_value(&model.joints[k], v)),
    }
}

impl Summary {
    /// The summary as Markdown: the arm and home, the method, one row per link, the pictures
    /// and the timings.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let name = self.robot["name"].as_str().unwrap_or("arm");
        let _ = writeln!(s, "# Atlas of `{name}`\n");
        let task = self.robot["task"].as_str().unwrap_or("position");
        let _ = writeln!(
            s,
            "drmap {}, {} task. Maps of {} × {} samples on {} ({}, {}).\n",
            self.drmap_version,
            task,
            self.steps,
            self.steps,
            self.backend.backend,
            self.backend.adapter,
            self.backend.precision.name()
        );
        let _ = writeln!(
            s,
            "**Home** ({}): {}{}.\n",
            self.home_is,
            self.home.text,
            if self.home_hand_singular {
                " — the hand is singular there (the arm stretched), so no DRMM or DRME is \
                 defined at home"
            } else {
                ""
            }
        );
        let _ = writeln!(
            s,
            "**Pairs.** Each link's map is over the two joints its DRMM depends on most: the \
             sensitivity of drmm_j to joint k is the {} ({} of {} samples well conditioned, seed \
             {:#x}). The other joints stay at home.\n",
            self.sensitivity.method,
            self.sensitivity.well_conditioned,
            self.sensitivity.samples,
            self.sensitivity.seed
        );
        let _ = writeln!(
            s,
            "| link | rank | pair | sensitivities (q1…q{}) | peak | at | hand σ_r/σ₁ there | drmm at \
             home | map |",
            self.home.q.len()
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for l in &self.links {
            let top = l.sensitivity.iter().copied().fold(0.0, f64::max);
            let sens = l
                .sensitivity
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    let text = if top > 0.0 {
                        format!("{:.2}", v / top)
                    } else {
                        "0".into()
                    };
                    if l.pair.contains(&k) {
                        format!("**{text}**")
                    } else {
                        text
                    }
                })
                .collect::<Vec<_>>()
                .join(" ");
            let (peak, at, condition) = match &l.peak {
                Some(p) => (
                    format!("{} {}", sig(p.value, 4), l.unit),
                    p.text.clone(),
                    sig(p.hand_condition, 2),
                ),
                None => ("—".into(), "no finite cell".into(), "—".into()),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} × {} | {sens} (÷ {}) | {peak} | {at} | {condition} | {} | `{}/` |",
                l.link,
                l.rank,
                l.pair_names[0],
                l.pair_names[1],
                sig(top, 3),
                if l.at_home.is_finite() {
                    sig(l.at_home, 4)
                } else {
                    "NaN".into()
                },
                l.map
            );
        }
        let _ = writeln!(
            s,
            "\nSensitivities are given relative to the link's largest (÷ that value, in the \
             DRMM's unit); the pair's are bold. Angles in degrees, prismatic \
             joints in metres. The hand's σ_r/σ₁ at a peak (r the task's rank) near 0 says that \
             the peak lies beside a singularity of the hand, where the DRMM changes fast and \
             is undefined on the singularity itself.\n"
        );
        for l in &self.links {
            if let Some(other) = l.same_point_as {
                let _ = writeln!(
                    s,
                    "- Link {}'s point is link {other}'s (two joint origins coincide): the same \
                     DRMM and DRME.",
                    l.link
                );
            }
            if l.degenerate {
                let _ = writeln!(
                    s,
                    "- Link {}'s map is zero to rounding (its peak is below 10⁻⁶ of its median \
                     {} over random configurations): at this home a joint held still keeps the \
                     link's point from moving in the null space. Give another home with `--at`.",
                    l.link,
                    sig(
                        self.sensitivity
                            .links
                            .iter()
                            .find(|x| x.link == l.link)
                            .map_or(f64::NAN, |x| x.median),
                        3
                    )
                );
            }
        }
        if self
            .links
            .iter()
            .any(|l| l.same_point_as.is_some() || l.degenerate)
        {
            let _ = writeln!(s);
        }
        let _ = writeln!(s, "## Pictures\n");
        for f in &self.figures {
            let _ = writeln!(
                s,
                "- `{}` ({} × {} px): {}",
                f.file, f.width, f.height, f.caption
            );
        }
        let t = &self.timings;
        let _ = writeln!(
            s,
            "\n## Timings\n\nsensitivities {:.2} s, maps {:.2} s (engine {:.2} s), pictures {:.2} s, \
             total {:.2} s.",
            t.sensitivity_s, t.maps_s, t.compute_s, t.pictures_s, t.total_s
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::indices::IndexOptions;

    #[test]
    fn spans_lie_within_the_limits_and_home_is_the_middle() {
        for name in ["pa10", "panda"] {
            let model = Model::preset(name, &Default::default()).unwrap();
            for k in 0..model.n() {
                let (from, to) = axis_span(&model, k);
                let joint = &model.joints[k];
                let [lo, hi] = joint.limits.unwrap();
                assert!(joint.from_user(from) >= lo && joint.from_user(to) <= hi);
                // inwards by less than the rounding grid
                assert!(joint.to_user(lo) > from - 1e-3 - 1e-9 && from - joint.to_user(lo) < 1e-3);
                assert!(joint.to_user(hi) - to < 1e-3);
            }
            let home = middle(&model);
            assert!(model.within_limits(&model_q(&model, &home)));
        }
        let panda = Model::preset("panda", &Default::default()).unwrap();
        let home = middle(&panda);
        // panda_joint4: −176…−4°, panda_joint6: −1…215°
        assert!((home[3] - (-3.0718 - 0.0698) / 2.0 * 180.0 / std::f64::consts::PI).abs() < 1e-9);
        assert!(home[0].abs() < 1e-12);
        let e = super::home(&panda, Some(&[0.0; 7]), false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("q4 (panda_joint4) = 0 deg is outside its limits"),
            "{e}"
        );
        assert!(super::home(&panda, Some(&[0.0; 7]), true).is_ok());
        let e = super::home(&panda, Some(&[0.0; 3]), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("3 values given, the arm has 7 joints"), "{e}");
    }

    #[test]
    fn no_link_depends_on_the_first_joint() {
        // Turning the whole arm about joint 1's axis changes no singular value: its
        // sensitivity is zero to rounding (of the differences), and it is never chosen.
        let model = Model::preset("panda", &Default::default()).unwrap();
        let s = sensitivities(&model, 16, 1).unwrap();
        assert!(s.well_conditioned > 8);
        for l in &s.links {
            let top = l.per_joint.iter().copied().fold(0.0, f64::max);
            assert!(
                l.per_joint[0] < 1e-6 * top,
                "link {}: {:?}",
                l.link,
                l.per_joint
            );
            assert!(!choose_pair(&model, &l.per_joint).unwrap().contains(&0));
            // a link's DRMM depends on joints beyond it too (through M and the hand)
            assert!(top > 0.0 && l.used > 0);
        }
    }

    #[test]
    fn the_drmms_are_the_references() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for name in ["panda", "pa10", "paper"] {
            let model = Model::preset(name, &Default::default()).unwrap();
            assert!(model.ranks().drmm.iter().any(|&r| r > 0));
            for q in crate::algorithm::sample_configs(&model).iter().take(8) {
                let want = indices::reference(&model, q, &IndexOptions::default())
                    .unwrap()
                    .drmm;
                let got = drmms(&model, q).unwrap();
                for (a, b) in want.iter().zip(&got) {
                    assert!(
                        a.is_nan() == b.is_nan() && (a.is_nan() || a == b),
                        "{want:?} {got:?}"
                    );
                }
            }
            // the stretched arm (the PA-10 and the paper's arm straight up): NaN everywhere
            if name != "panda" {
                let mut q = vec![0.0; model.n()];
                q[0] = rng.random_range(-1.0..1.0);
                assert!(
                    drmms(&model, &q).unwrap().iter().all(|x| x.is_nan()),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn nice_scales_are_round_and_fit() {
        assert_eq!(nice_scale(2.0, 0.3), 0.1);
        assert_eq!(nice_scale(0.01, 0.3), 20.0);
        assert_eq!(nice_scale(f64::NAN, 0.3), 1.0);
    }
}
