//! The hand's position task as the trackers use it: forward kinematics, the task Jacobian and
//! its pseudo-inverse, the null-space projector, and Newton's correction of the hand onto a
//! point of the path (docs/tracking.md#hand-error).

use crate::algorithm::{self, Frames};
use crate::indices::pinv_of_rank;
use crate::model::Model;
use nalgebra::{DMatrix, DVector, Vector3};

/// The hand error under which Newton's correction stops, m (far below the 1e−6 m promised).
pub const SETTLED: f64 = 1e-12;

/// The hand error a corrected configuration must reach, m.
pub const ON_PATH: f64 = 1e-10;

/// The largest joint change of one Newton step, rad: longer steps are shortened (a damped step
/// near singular configurations, where J⁺ is large).
const MAX_NEWTON_STEP: f64 = 0.2;

/// The hand's position task of an arm: rows y, z of a planar arm, x, y, z of a spatial one.
#[derive(Debug, Clone)]
pub struct Hand<'a> {
    /// The arm.
    pub model: &'a Model,
    /// The world axes of the task (1, 2 for a planar arm).
    rows: Vec<usize>,
}

impl<'a> Hand<'a> {
    /// The position task of `model` (planar: y–z).
    pub fn new(model: &'a Model) -> Hand<'a> {
        let rows = if model.is_planar() {
            vec![1, 2]
        } else {
            vec![0, 1, 2]
        };
        Hand { model, rows }
    }

    /// Rows of the task (2 or 3).
    pub fn rows(&self) -> usize {
        self.rows.len()
    }

    /// The hand's position at q, by forward kinematics.
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        Frames::new(self.model, q).hand.translation.vector
    }

    /// The task's coordinates of a point.
    pub fn task(&self, p: &Vector3<f64>) -> DVector<f64> {
        DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&r| p[r]))
    }

    /// The task Jacobian at q (rows × n) and the hand's position.
    pub fn jacobian(&self, q: &[f64]) -> (DMatrix<f64>, Vector3<f64>) {
        let frames = Frames::new(self.model, q);
        let full = algorithm::link_jacobian(self.model, &frames, self.model.n());
        let jac = DMatrix::from_fn(self.rows.len(), self.model.n(), |r, c| {
            full[(self.rows[r], c)]
        });
        (jac, frames.hand.translation.vector)
    }

    /// J⁺ with the task's rank.
    pub fn pinv(&self, jac: &DMatrix<f64>) -> DMatrix<f64> {
        pinv_of_rank(jac, self.rows.len())
    }

    /// I − J⁺J: the projector onto joint motions that leave the hand where it is.
    pub fn null_projector(&self, jac: &DMatrix<f64>, pinv: &DMatrix<f64>) -> DMatrix<f64> {
        let n = self.model.n();
        DMatrix::identity(n, n) - pinv * jac
    }

    /// Moves q onto `target` by Newton steps Δq = J⁺(target − hand(q)) (each at most
    /// `MAX_NEWTON_STEP` in every joint): the correction of the drift, which leaves the
    /// null-space motion alone to first order. Returns the corrected q and its hand error, or
    /// the best q found and its error if it did not reach [`ON_PATH`].
    pub fn correct(&self, q: &[f64], target: &Vector3<f64>) -> (Vec<f64>, f64, bool) {
        let mut q = q.to_vec();
        let goal = self.task(target);
        let mut best = (q.clone(), f64::INFINITY);
        for _ in 0..60 {
            let (jac, hand) = self.jacobian(&q);
            let e = &goal - self.task(&hand);
            let err = e.norm();
            if !err.is_finite() {
                break;
            }
            if err < best.1 {
                best = (q.clone(), err);
            }
            if err <= SETTLED {
                break;
            }
            let mut dq = self.pinv(&jac) * e;
            let big = dq.amax();
            if !big.is_finite() {
                break;
            }
            if big > MAX_NEWTON_STEP {
                dq *= MAX_NEWTON_STEP / big;
            }
            for (x, d) in q.iter_mut().zip(dq.iter()) {
                *x += d;
            }
        }
        let (q, err) = best;
        (q, err, err <= ON_PATH)
    }
}

/// The largest |aᵢ − bᵢ| over the joints.
pub fn max_change(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_puts_the_hand_on_a_point_and_the_projector_holds_it() {
        let model = crate::testing::preset("paper");
        let hand = Hand::new(&model);
        let q = [-0.3, 0.6, -1.0, 1.7];
        let p = hand.position(&q);
        let target = p + Vector3::new(0.0, 0.02, -0.03);
        let (q2, err, ok) = hand.correct(&q, &target);
        assert!(ok && err <= ON_PATH);
        assert!((hand.position(&q2) - target).norm() < 1e-10);
        // a null-space motion moves the hand only to second order
        let (jac, _) = hand.jacobian(&q2);
        let null = hand.null_projector(&jac, &hand.pinv(&jac));
        let v = null * DVector::from_vec(vec![1.0, -1.0, 0.5, 0.2]);
        let eps = 1e-6;
        let moved: Vec<f64> = q2.iter().zip(v.iter()).map(|(a, b)| a + eps * b).collect();
        assert!((hand.position(&moved) - target).norm() < 1e-10);
        // a point beyond reach is not reached
        let (_, err, ok) = hand.correct(&q, &Vector3::new(0.0, 0.0, 1.5));
        assert!(!ok && err > 0.29, "{err}");
    }
}
