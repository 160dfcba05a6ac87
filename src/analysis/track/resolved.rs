//! Resolved-rate tracking from a start configuration (docs/tracking.md#pinv-and-gradient):
//! `pinv`, q̇ = Jₙ⁺ṙ, and `gradient`, q̇ = Jₙ⁺ṙ + k(I − Jₙ⁺Jₙ)∇w, discretised sample by sample
//! with a step control that keeps the hand on the path.
//!
//! From sample i to i + 1 the hand's target moves along the straight segment between the two
//! path points in m substeps; at each substep the joints move by J⁺ (target − hand) — the
//! task's rate and the correction of whatever error is left, so that drift never accumulates —
//! and Newton's correction ([`Hand::correct`]) then puts the hand on the target to 1e−10 m. A
//! substep whose correction fails (near a singular arm) halves the substeps and retries.
//! `gradient` adds its null-space step Δt·k(I − J⁺J)∇w at the first substep, shortened so that
//! no joint moves more than 95 % of `max_step` in the sample, and halved while it leaves w
//! lower at the next sample than the plain pseudo-inverse step would.

use super::hand::{Hand, max_change};
use super::path::HandPath;
use crate::error::{Error, Result};
use crate::run::gradient::Gradient;
use nalgebra::{DVector, Vector3};

/// The largest joint change of one substep of the task's motion, rad (1°).
const SUBSTEP: f64 = std::f64::consts::PI / 180.0;

/// The most substeps between two samples before the path is declared impossible to follow.
const MAX_SUBSTEPS: usize = 1 << 12;

/// The most halvings of the null-space step per sample.
const HALVINGS: usize = 8;

/// What a resolved-rate run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// q at every sample (rad or m).
    pub q: Vec<Vec<f64>>,
    /// The gain k used (`gradient` only).
    pub gain: Option<f64>,
    /// The most substeps any sample needed.
    pub substeps: usize,
}

/// Moves q from the hand at `from` to the hand at `to`, adding `null` (a joint motion in the null
/// space) at the first substep. Returns the configuration with the hand on `to`, or the smallest
/// hand error reached where no subdivision of the segment could be followed.
pub(crate) fn follow(
    hand: &Hand,
    q: &[f64],
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    null: Option<&DVector<f64>>,
) -> std::result::Result<(Vec<f64>, usize), f64> {
    let (jac, _) = hand.jacobian(q);
    let predicted = (hand.pinv(&jac) * hand.task(&(to - from))).amax();
    let mut m = if predicted.is_finite() {
        ((predicted / SUBSTEP).ceil() as usize).clamp(1, MAX_SUBSTEPS)
    } else {
        1
    };
    let mut worst = f64::INFINITY;
    loop {
        let mut x = q.to_vec();
        let mut ok = true;
        for s in 1..=m {
            let target = from + (to - from) * (s as f64 / m as f64);
            let (jac, at) = hand.jacobian(&x);
            let mut dq = hand.pinv(&jac) * hand.task(&(target - at));
            if s == 1
                && let Some(d) = null
            {
                dq += d;
            }
            for (a, b) in x.iter_mut().zip(dq.iter()) {
                *a += b;
            }
            let (y, err, reached) = hand.correct(&x, &target);
            x = y;
            if !reached {
                worst = worst.min(err);
                ok = false;
                break;
            }
        }
        if ok {
            return Ok((x, m));
        }
        if m >= MAX_SUBSTEPS {
            return Err(worst);
        }
        m *= 2;
    }
}

/// The error of a path that cannot be followed from sample `i` to `i + 1`.
fn lost(path: &HandPath, i: usize, err: f64) -> Error {
    Error::Argument(format!(
        "the hand cannot follow the path from {} to {}: the closest it comes to the point \
         ({:.6}, {:.6}, {:.6}) m is {err:.3e} m (beyond the arm's reach, or through a singular \
         configuration)",
        path.describe(i),
        path.describe(i + 1),
        path.points[i + 1].x,
        path.points[i + 1].y,
        path.points[i + 1].z,
    ))
}

/// `pinv`: q̇ = J⁺ṙ from q0 (whose hand must be on the path's first point).
pub fn pinv(hand: &Hand, path: &HandPath, q0: &[f64]) -> Result<Resolved> {
    let mut q = vec![q0.to_vec()];
    let mut substeps = 1;
    for i in 0..path.len() - 1 {
        let (next, m) = follow(hand, &q[i], &path.points[i], &path.points[i + 1], None)
            .map_err(|err| lost(path, i, err))?;
        substeps = substeps.max(m);
        q.push(next);
    }
    Ok(Resolved {
        q,
        gain: None,
        substeps,
    })
}

/// The largest s ∈ [0, 1] with |aᵢ + s dᵢ| ≤ limit for every joint (0 where a alone is beyond).
fn room(a: &DVector<f64>, d: &DVector<f64>, limit: f64) -> f64 {
    let mut s: f64 = 1.0;
    for (&ai, &di) in a.iter().zip(d.iter()) {
        if ai.abs() > limit {
            return 0.0;
        }
        if di > 0.0 {
            s = s.min((limit - ai) / di);
        } else if di < 0.0 {
            s = s.min((-limit - ai) / di);
        }
    }
    s.max(0.0)
}

/// The default gain: the k whose null-space step from q0 moves its fastest joint by `max_step`
/// in one sample, k = max_step / (Δt ‖(I − J⁺J)∇w(q0)‖∞); 0 where the step vanishes.
pub fn default_gain(hand: &Hand, grad: &Gradient, q0: &[f64], dt: f64, max_step: f64) -> f64 {
    let (_, g) = grad.value_and_gradient(q0);
    let (jac, _) = hand.jacobian(q0);
    let null = hand.null_projector(&jac, &hand.pinv(&jac)) * DVector::from_vec(g);
    let top = null.amax();
    if top.is_finite() && top > 0.0 {
        max_step / (dt * top)
    } else {
        0.0
    }
}

/// `gradient`: q̇ = J⁺ṙ + k(I − J⁺J)∇w from q0, with gain `gain` (or [`default_gain`]) and no
/// joint moving more than `max_step` (rad) per sample through the null-space term.
pub fn gradient(
    hand: &Hand,
    grad: &Gradient,
    path: &HandPath,
    q0: &[f64],
    gain: Option<f64>,
    max_step: f64,
) -> Result<Resolved> {
    let dt = path.dt();
    let k = gain.unwrap_or_else(|| default_gain(hand, grad, q0, dt, max_step));
    let mut q = vec![q0.to_vec()];
    let mut substeps = 1;
    for i in 0..path.len() - 1 {
        let (from, to) = (&path.points[i], &path.points[i + 1]);
        let qi = &q[i];
        let (plain, m) = follow(hand, qi, from, to, None).map_err(|err| lost(path, i, err))?;
        substeps = substeps.max(m);
        let w_plain = grad.value(&plain);
        let (_, g) = grad.value_and_gradient(qi);
        let (jac, at) = hand.jacobian(qi);
        let pinv = hand.pinv(&jac);
        let task = &pinv * hand.task(&(to - at));
        let mut d = hand.null_projector(&jac, &pinv) * DVector::from_vec(g) * (dt * k);
        if !d.iter().all(|x| x.is_finite()) {
            d.fill(0.0);
        }
        d *= room(&task, &d, 0.95 * max_step);
        let mut chosen = plain;
        for _ in 0..HALVINGS {
            if d.amax() == 0.0 {
                break;
            }
            if let Ok((x, m)) = follow(hand, qi, from, to, Some(&d)) {
                let w = grad.value(&x);
                // NaN (a singular hand) never wins; a finite w beats an undefined plain step
                if w >= w_plain || (w.is_finite() && !w_plain.is_finite()) {
                    substeps = substeps.max(m);
                    chosen = x;
                    break;
                }
            }
            d *= 0.5;
        }
        debug_assert!(max_change(&chosen, qi).is_finite());
        q.push(chosen);
    }
    Ok(Resolved {
        q,
        gain: Some(k),
        substeps,
    })
}
