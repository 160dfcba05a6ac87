//! ∇w(q): the exact gradient of an index with respect to the joint positions
//! (docs/tracking.md#gradients).
//!
//! TEMPORARY: until the spatial CPU twin (`engine::chain`) lands on main, this computes central
//! differences of the reference so that the trackers can be built and tried. It is replaced by
//! forward-mode dual numbers through the closed form before this branch is handed over.

use super::objective::Objective;
use crate::error::Result;
use crate::model::Model;

/// The value and gradient of one objective on one arm.
#[derive(Debug, Clone)]
pub struct Gradient<'a> {
    model: &'a Model,
    objective: Objective,
}

impl<'a> Gradient<'a> {
    /// The evaluator of `objective` on `model`.
    pub fn new(model: &'a Model, objective: &Objective) -> Result<Gradient<'a>> {
        Ok(Gradient {
            model,
            objective: objective.clone(),
        })
    }

    /// w(q) (rad or m); NaN where it is undefined.
    pub fn value(&self, q: &[f64]) -> f64 {
        self.objective
            .reference(self.model, q)
            .unwrap_or(f64::NAN)
    }

    /// w(q) and ∂w/∂qₖ (per rad or per m).
    pub fn value_and_gradient(&self, q: &[f64]) -> (f64, Vec<f64>) {
        let w = self.value(q);
        let h = 1e-6;
        let g = (0..q.len())
            .map(|k| {
                let mut a = q.to_vec();
                let mut b = q.to_vec();
                a[k] += h;
                b[k] -= h;
                (self.value(&a) - self.value(&b)) / (2.0 * h)
            })
            .collect();
        (w, g)
    }
}
