//! The joint torque applied at each instant ([`Policy`]): none, gravity compensation, the
//! paper's §3.2 push, or computed-torque control of a tracked trajectory ([`Tracking`]).

use super::motion::DesiredMotion;
use crate::algorithm::{self, Frames};
use crate::error::{Error, Result};
use crate::indices::{self, Kind};
use crate::model::Model;
use nalgebra::{DVector, Vector3};
use std::path::Path;

/// The joint torque applied at each instant.
#[derive(Debug, Clone, PartialEq)]
pub enum Policy {
    /// τ = 0: the arm falls under gravity, slowed by its joint damping.
    Free,
    /// τ = g(q): gravity compensation only. Damping is not compensated, so an arm started at
    /// rest stays at rest, and one started moving coasts as in zero gravity and slows down.
    Hold,
    /// The paper's §3.2 experiment: τ = h + g + Dq̇ + τ̃ with
    /// τ̃ = (Jₙ M⁻¹)⁺ (r̈_nd − J̇ₙ q̇) + [I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹] l  (paper Eq. 10),
    /// so the hand's task accelerates at `hand_acc` while l, the unit null-space torque that
    /// pushes the point of `link` hardest along `dir` ([`indices::hardest_push`]), reconfigures
    /// the arm.
    DrmPush {
        /// The link j (1 ≤ j ≤ n − 1, with a DRMM) whose point is pushed.
        link: usize,
        /// The direction (x, y, z) of the push; only its direction matters.
        dir: Vector3<f64>,
        /// The commanded task acceleration r̈_nd (3 values for `position`, 6 for `pose`: linear
        /// m/s², then angular rad/s²); the paper holds it at 0.
        hand_acc: DVector<f64>,
    },
    /// Computed-torque control of a desired motion (a trajectory of `drmap track`):
    /// τ = M(q̈_d + K_d ė + K_p e) + h + g + Dq̇ with e = q_d − q, ė = q̇_d − q̇.
    Track(Box<Tracking>),
}

/// Computed-torque control of a desired motion (docs/tracking.md#simulating-a-tracked-trajectory).
/// With the arm's own model in the law, the error obeys ë + K_d ė + K_p e = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// The desired motion; simulated time 0 is its first sample.
    pub motion: DesiredMotion,
    /// K_p, s⁻² (the same for every joint).
    pub kp: f64,
    /// K_d, s⁻¹.
    pub kd: f64,
}

impl Tracking {
    /// The natural frequency ω of the default gains, rad/s.
    pub const OMEGA: f64 = 20.0;

    /// The default gains: critically damped at ω = [`Tracking::OMEGA`], K_p = ω² = 400 s⁻²,
    /// K_d = 2ω = 40 s⁻¹ (an error halves in about 0.08 s).
    pub fn new(motion: DesiredMotion) -> Tracking {
        Tracking {
            motion,
            kp: Self::OMEGA * Self::OMEGA,
            kd: 2.0 * Self::OMEGA,
        }
    }

    /// The default gains on the motion through a trajectory of `drmap track` (TRAJ.csv, its
    /// samples at a fixed step), interpolated by quintic Hermite polynomials.
    pub fn read(file: &Path, model: &Model) -> Result<Tracking> {
        let samples = crate::analysis::track::trajectory::read(file, model)?;
        let h = (samples.t[samples.t.len() - 1] - samples.t[0]) / (samples.t.len() - 1) as f64;
        Ok(Tracking::new(DesiredMotion::new(
            samples.t[0],
            h,
            samples.q,
        )?))
    }

    /// The fastest rate of the error's decay: the largest |root| of s² + K_d s + K_p.
    pub fn rate(&self) -> f64 {
        let disc = self.kd * self.kd - 4.0 * self.kp;
        if disc >= 0.0 {
            0.5 * (self.kd + disc.sqrt())
        } else {
            self.kp.sqrt()
        }
    }
}

impl Policy {
    /// Checks the policy's parameters against the arm.
    pub fn validate(&self, model: &Model) -> Result<()> {
        if let Policy::DrmPush {
            link,
            dir,
            hand_acc,
        } = self
        {
            let n = model.n();
            if !(1..n).contains(link) {
                return Err(Error::Argument(format!(
                    "link {link} is out of range: drm-push pushes the point of an intermediate \
                     link, 1…{} for this {n}-joint arm",
                    n - 1
                )));
            }
            if !model.ranks().has(Kind::Drmm, *link) {
                return Err(Error::Argument(model.ranks().why_not(Kind::Drmm, *link)));
            }
            if !dir.iter().all(|x| x.is_finite()) || dir.norm() == 0.0 {
                return Err(Error::Argument(format!(
                    "dir ({}, {}, {}) must be a finite, non-zero direction",
                    dir.x, dir.y, dir.z
                )));
            }
            if hand_acc.len() != model.task.rows() || !hand_acc.iter().all(|x| x.is_finite()) {
                return Err(Error::Argument(format!(
                    "the hand acceleration must be {} finite numbers for the {:?} task",
                    model.task.rows(),
                    model.task
                )));
            }
        }
        if let Policy::Track(tracking) = self {
            if tracking.motion.joints() != model.n() {
                return Err(Error::Argument(format!(
                    "the trajectory has {} joints; the arm '{}' has {}",
                    tracking.motion.joints(),
                    model.name,
                    model.n()
                )));
            }
            for (name, v) in [("K_p", tracking.kp), ("K_d", tracking.kd)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Error::Argument(format!(
                        "the gain {name} = {v} must be finite and ≥ 0"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The joint torque τ at time t and state (q, q̇) (model units).
    pub fn torque(&self, model: &Model, t: f64, q: &[f64], qd: &[f64]) -> Result<DVector<f64>> {
        let n = model.n();
        Ok(match self {
            Policy::Free => DVector::zeros(n),
            Policy::Hold => algorithm::gravity(model, &Frames::new(model, q)),
            Policy::DrmPush {
                link,
                dir,
                hand_acc,
            } => {
                let frames = Frames::new(model, q);
                let l = indices::hardest_push(model, q, *link, *dir)?;
                let tau_tilde = indices::null_space_torque(model, q, qd, hand_acc, &l)?;
                tau_tilde
                    + algorithm::coriolis(model, &frames, qd)
                    + algorithm::gravity(model, &frames)
                    + algorithm::damping(model, qd)
            }
            Policy::Track(tracking) => {
                let d = tracking.motion.at(tracking.motion.t0 + t);
                let qdd: Vec<f64> = (0..n)
                    .map(|i| {
                        d.qdd[i] + tracking.kd * (d.qd[i] - qd[i]) + tracking.kp * (d.q[i] - q[i])
                    })
                    .collect();
                // M q̈ + h + g by inverse dynamics, then D q̇.
                algorithm::rnea(model, &Frames::new(model, q), qd, &qdd, 1.0)
                    + algorithm::damping(model, qd)
            }
        })
    }

    /// q̈ at time t and (q, q̇) under this policy; NaN where it is undefined (a non-finite
    /// state, or an inertia matrix that is not positive definite), so that the caller stops
    /// instead of panicking.
    pub fn acceleration(&self, model: &Model, t: f64, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let undefined = || DVector::from_element(model.n(), f64::NAN);
        if !q.iter().chain(qd).all(|x| x.is_finite()) {
            return undefined();
        }
        let Ok(tau) = self.torque(model, t, q, qd) else {
            return undefined();
        };
        if !tau.iter().all(|x| x.is_finite()) {
            return undefined();
        }
        algorithm::forward_dynamics(model, q, qd, tau.as_slice()).unwrap_or_else(undefined)
    }

    /// Whether the arm's damping acts on the motion (it is compensated by `drm-push` and
    /// `track`).
    pub(super) fn damped(&self) -> bool {
        !matches!(self, Policy::DrmPush { .. } | Policy::Track(_))
    }
}

/// The names of the policies, as [`Policy::named`] takes them.
pub const POLICIES: [&str; 3] = ["free", "hold", "drm-push"];

impl Policy {
    /// The policy `free`, `hold` or `drm-push`; drm-push takes the intermediate link whose point
    /// it pushes [default: 2, as in the paper], the push's direction X,Y,Z (Y,Z for a planar
    /// arm) [default: up, +z] and the hand task's commanded acceleration (Y,Z for a planar arm,
    /// X,Y,Z m/s² for `position`, and three angular rad/s² after them for `pose`) [default: 0,
    /// the hand stays]. These are refused with the other policies.
    pub fn named(
        name: &str,
        link: Option<usize>,
        dir: Option<&[f64]>,
        hand_acc: Option<&[f64]>,
        model: &Model,
    ) -> Result<Policy> {
        match name {
            "free" | "hold" => {
                if link.is_some() || dir.is_some() || hand_acc.is_some() {
                    return Err(Error::Argument(
                        "--link, --dir and --hand-acc apply to --policy drm-push only".into(),
                    ));
                }
                Ok(if name == "free" {
                    Policy::Free
                } else {
                    Policy::Hold
                })
            }
            "drm-push" => {
                let rows = model.task.rows();
                let dir = match dir {
                    Some(v) => Vector3::from_column_slice(vector("--dir", v, model, 3)?.as_slice()),
                    None => Vector3::z(),
                };
                let hand_acc = match hand_acc {
                    Some(v) => vector("--hand-acc", v, model, rows)?,
                    None => DVector::zeros(rows),
                };
                Ok(Policy::DrmPush {
                    link: link.unwrap_or(2),
                    dir,
                    hand_acc,
                })
            }
            other => Err(Error::Argument(format!(
                "policy '{other}': expected one of {}",
                POLICIES.join(", ")
            ))),
        }
    }
}

/// The numbers of `flag`, as many as `len`, or for a planar arm its two in-plane (y, z) values.
fn vector(flag: &str, v: &[f64], model: &Model, len: usize) -> Result<DVector<f64>> {
    match *v {
        [y, z] if model.is_planar() && len == 3 => Ok(DVector::from_vec(vec![0.0, y, z])),
        _ if v.len() == len => Ok(DVector::from_vec(v.to_vec())),
        _ if model.is_planar() => Err(Error::Argument(format!(
            "{flag}: expected two numbers Y,Z, got {}",
            v.len()
        ))),
        _ => Err(Error::Argument(format!(
            "{flag}: expected {len} numbers, got {}",
            v.len()
        ))),
    }
}
