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

mod home;
mod pages;
mod pictures;
mod sensitivity;
mod summary;

pub use crate::run::pair::{axis_span, middle, pair_slice};
pub use home::{Configuration, home};
pub use pages::{LinkAtlas, PeakAt};
pub use sensitivity::{LinkSensitivity, Sensitivities, choose_pair, sensitivities};
pub use summary::{AtlasTimings, Summary};

use crate::error::{Error, Result};
use crate::export::atomic::create_folder;
use crate::export::plot::Colormap;
use crate::indices::Workspace;
use crate::model::Model;
use crate::run::map::describe_model;
use crate::run::pair::cell_slice;
use crate::run::{Backend, Job, Kind, Quantity};
use pages::{Home, map_links};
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

impl AtlasOptions {
    /// Checks the numbers of samples, naming the option that is wrong.
    pub fn validate(&self) -> Result<()> {
        if !(2..=MAX_STEPS).contains(&self.steps) {
            return Err(Error::Argument(format!(
                "--steps {}: expected 2…{MAX_STEPS} samples per axis",
                self.steps
            )));
        }
        if !(8..=1 << 16).contains(&self.samples) {
            return Err(Error::Argument(format!(
                "--samples {}: expected 8…65536 configurations",
                self.samples
            )));
        }
        Ok(())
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

/// The job a backend is chosen for, as `drmap map` would choose it for a map of this arm: the
/// DRMM of its first link that has one, in the one cell at home. An error where the home is
/// refused; `None` where the arm is refused for the job (the atlas itself then says why).
pub fn probe_job(model: &Model, opts: &AtlasOptions) -> Result<Option<Job>> {
    let home = home(model, opts.at.as_deref(), opts.ignore_limits)?;
    let link = model
        .ranks()
        .links(Kind::Drmm)
        .first()
        .copied()
        .unwrap_or(1);
    let job = Job::builder(model.clone(), cell_slice(model, &home)?)
        .quantities(vec![Quantity {
            kind: Kind::Drmm,
            link,
        }])
        .ignore_limits(opts.ignore_limits)
        .build();
    Ok(job.ok())
}

/// Writes the atlas of `model` into `out` (created if missing; every file written atomically,
/// the summaries last) with maps on `backend`.
///
/// The steps, in order: the options and the arm checked, the sensitivities
/// ([`sensitivities`]), each link's map over its pair at home (`maps/linkJ/`), the pictures,
/// and the summary ([`Summary`]).
pub fn atlas(
    backend: &mut dyn Backend,
    model: &Model,
    opts: &AtlasOptions,
    out: &Path,
    progress: &mut dyn FnMut(Step),
) -> Result<Summary> {
    let start = Instant::now();
    opts.validate()?;
    has_drmm(model)?;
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
    let home_at = Home::new(model, home_q.clone())?;
    let (pages, metas) = map_links(backend, model, opts, out, &home_at, &sens, progress)?;
    let compute_s = metas
        .iter()
        .fold(0.0, |sum, meta| sum + meta.timings.compute_s);
    let maps_s = t.elapsed().as_secs_f64();

    progress(Step::Pictures);
    let t = Instant::now();
    let home_singular = Workspace::new(model, &model.from_user(&home_q))?.hand_singular();
    let (figures, drme_scale) = pictures::pictures(model, opts, out, &home_q, &pages, &metas)?;
    let pictures_s = t.elapsed().as_secs_f64();

    let summary = Summary {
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
    write_summary(out, summary, start)
}

/// Refuses an arm none of whose links has a DRMM.
fn has_drmm(model: &Model) -> Result<()> {
    if model.ranks().links(Kind::Drmm).is_empty() {
        return Err(Error::Argument(format!(
            "'{}' has no link with a DRMM (every link's generic rank is 0: nothing can move while \
             the hand holds its {:?} task)",
            model.name, model.task
        )));
    }
    Ok(())
}

/// The summary: its total time, then `summary.md` and `summary.json` in `out`.
fn write_summary(out: &Path, mut summary: Summary, start: Instant) -> Result<Summary> {
    summary.timings.total_s = start.elapsed().as_secs_f64();
    crate::analysis::report::write_summary(out, &summary.markdown(), &summary)?;
    Ok(summary)
}
