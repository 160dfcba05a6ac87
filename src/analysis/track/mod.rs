//! Tracking a hand path while keeping an index high (docs/tracking.md): the paper's stated
//! future work, "to find the optimum configurations through whole processes".
//!
//! - [`path`]: the hand path (PATH.csv), sampled at a fixed step;
//! - [`objective`]: the index w kept high (`drmm:J`, `rmm:J`, `drmsi`, `manip:J`);
//! - [`Gradient`]: ∇w(q), exact, by forward-mode dual numbers through the closed form (it lives
//!   in [`crate::run::gradient`], where `eval --gradient` uses it too);
//! - [`hand`]: the position task, its pseudo-inverse and Newton's correction onto the path;
//! - [`resolved`]: `pinv` and `gradient`, resolved-rate motion from a start configuration;
//! - [`global`]: the best configurations over the whole path (planar arms), by dynamic
//!   programming over the self-motion sets, refined by the gradient;
//! - [`trajectory`]: TRAJ.csv, written by `drmap track` and read back by `simulate --policy track`;
//! - [`pictures`]: the objective along the path and the arm drawn along it.

pub mod global;
pub mod hand;
pub mod objective;
pub mod path;
pub mod pictures;
pub mod resolved;
pub mod trajectory;

pub use crate::run::gradient::Gradient;
pub use global::GlobalReport;
pub use hand::Hand;
pub use objective::Objective;
pub use path::HandPath;

use crate::error::{Error, Result};
use crate::model::Model;

/// The hand error every method keeps below, m.
pub const HAND_TOLERANCE: f64 = 1e-6;

/// The default largest joint change between samples of `global` (and of `gradient`'s null-space
/// step), degrees.
pub const DEFAULT_MAX_STEP_DEG: f64 = 2.0;

/// How the configurations along the path are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// q̇ = Jₙ⁺ṙ from q0: the baseline, blind to w.
    Pinv,
    /// q̇ = Jₙ⁺ṙ + k(I − Jₙ⁺Jₙ)∇w from q0.
    Gradient,
    /// The best sequence over the whole path (planar arms), refined by the gradient.
    Global,
}

impl Method {
    /// Every method, in the order of reports.
    pub const ALL: [Method; 3] = [Method::Pinv, Method::Gradient, Method::Global];

    /// `pinv`, `gradient`, `global`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Pinv => "pinv",
            Method::Gradient => "gradient",
            Method::Global => "global",
        }
    }

    /// Parses a comma-separated list (`pinv,gradient,global`), each at most once.
    pub fn parse_list(text: &str) -> Result<Vec<Method>> {
        let mut out: Vec<Method> = Vec::new();
        for part in text.split(',') {
            let part = part.trim();
            let m = Method::ALL
                .into_iter()
                .find(|m| m.name() == part)
                .ok_or_else(|| {
                    Error::Argument(format!(
                        "--method '{part}': expected pinv, gradient or global (comma-separated \
                         for several)"
                    ))
                })?;
            if out.contains(&m) {
                return Err(Error::Argument(format!("--method: {part} is given twice")));
            }
            out.push(m);
        }
        Ok(out)
    }
}

/// The settings of a tracking run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The gain k of `gradient` ([`resolved::default_gain`] where `None`).
    pub gain: Option<f64>,
    /// The largest joint change between samples, rad: `global`'s constraint, and the bound of
    /// `gradient`'s null-space step.
    pub max_step: f64,
    /// Values per redundant joint of `global`'s grid (`None`: ⌈360°/max_step⌉).
    pub grid: Option<usize>,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            gain: None,
            max_step: DEFAULT_MAX_STEP_DEG.to_radians(),
            grid: None,
        }
    }
}

/// One method's result along the path.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracked {
    /// The method.
    pub method: Method,
    /// The samples' times, s.
    pub t: Vec<f64>,
    /// q at every sample (rad or m), continuous (angles not wrapped).
    pub q: Vec<Vec<f64>>,
    /// w at every sample.
    pub objective: Vec<f64>,
    /// The hand's distance from the path at every sample (forward kinematics), m.
    pub hand_error: Vec<f64>,
    /// Wall time of the method, s.
    pub seconds: f64,
    /// `gradient`: the gain used.
    pub gain: Option<f64>,
    /// `global`: the grid and what the refinement changed.
    pub global: Option<GlobalReport>,
}

impl Tracked {
    /// Mean of w over the samples (NaN if any is undefined).
    pub fn mean(&self) -> f64 {
        self.objective.iter().sum::<f64>() / self.objective.len() as f64
    }

    /// Smallest w over the samples.
    pub fn min(&self) -> f64 {
        self.objective.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Largest hand error, m.
    pub fn max_hand_error(&self) -> f64 {
        self.hand_error.iter().copied().fold(0.0, f64::max)
    }

    /// The largest change of any joint between consecutive samples (rad or m).
    pub fn largest_step(&self) -> f64 {
        self.q
            .windows(2)
            .map(|w| hand::max_change(&w[0], &w[1]))
            .fold(0.0, f64::max)
    }
}

/// Checks that the hand of q0 is the path's first point (within [`HAND_TOLERANCE`]).
pub fn check_start(hand: &Hand, path: &HandPath, q0: &[f64]) -> Result<()> {
    let at = hand.position(q0);
    let off = (at - path.points[0]).norm();
    if off.is_nan() || off > HAND_TOLERANCE {
        let p = path.points[0];
        let (here, there) = if hand.model.is_planar() {
            (
                format!("(y, z) = ({:.6}, {:.6})", at.y, at.z),
                format!("({:.6}, {:.6})", p.y, p.z),
            )
        } else {
            (
                format!("(x, y, z) = ({:.6}, {:.6}, {:.6})", at.x, at.y, at.z),
                format!("({:.6}, {:.6}, {:.6})", p.x, p.y, p.z),
            )
        };
        return Err(Error::Argument(format!(
            "--q0 puts the hand at {here} m, {off:.6e} m from the path's first point {there} m \
             ({}); pinv and gradient start at q0, whose hand must be on the path within \
             {HAND_TOLERANCE:e} m (global chooses its own start)",
            path.describe(0)
        )));
    }
    Ok(())
}

/// Follows `path` with `method`, keeping `objective` high; `q0` (rad or m) is the start of
/// `pinv` and `gradient` and is not used by `global`.
pub fn track(
    model: &Model,
    path: &HandPath,
    q0: Option<&[f64]>,
    objective: &Objective,
    method: Method,
    settings: &Settings,
) -> Result<Tracked> {
    let start = std::time::Instant::now();
    let hand = Hand::new(model);
    let grad = objective.gradient(model)?;
    if let Some((_, why)) = path.unreachable_planar(model) {
        return Err(Error::Argument(why));
    }
    let need_q0 = || -> Result<&[f64]> {
        let q0 = q0.ok_or_else(|| {
            Error::Argument(format!(
                "--method {} starts at --q0: give the start configuration",
                method.name()
            ))
        })?;
        if q0.len() != model.n() {
            return Err(Error::Argument(format!(
                "--q0 has {} values; the arm '{}' has {} joints",
                q0.len(),
                model.name,
                model.n()
            )));
        }
        check_start(&hand, path, q0)?;
        Ok(q0)
    };
    let (q, gain, global) = match method {
        Method::Pinv => (resolved::pinv(&hand, path, need_q0()?)?.q, None, None),
        Method::Gradient => {
            let run = resolved::gradient(
                &hand,
                &grad,
                path,
                need_q0()?,
                settings.gain,
                settings.max_step,
            )?;
            (run.q, run.gain, None)
        }
        Method::Global => {
            let (q, report) = global::global(
                model,
                objective,
                &hand,
                &grad,
                path,
                settings.max_step,
                settings.grid,
            )?;
            (q, None, Some(report))
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let hand_error: Vec<f64> = q
        .iter()
        .zip(&path.points)
        .map(|(x, p)| (hand.position(x) - p).norm())
        .collect();
    if let Some(k) =
        (0..q.len()).find(|&k| hand_error[k].is_nan() || hand_error[k] > HAND_TOLERANCE)
    {
        return Err(Error::Argument(format!(
            "--method {}: the hand is {:.3e} m from the path at {}, beyond {HAND_TOLERANCE:e} m",
            method.name(),
            hand_error[k],
            path.describe(k)
        )));
    }
    let objective = q.iter().map(|x| grad.value(x)).collect();
    Ok(Tracked {
        method,
        t: path.t.clone(),
        q,
        objective,
        hand_error,
        seconds,
        gain,
        global,
    })
}
