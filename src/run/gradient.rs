//! ∇w(q): the exact gradient of an index with respect to the joint positions
//! (docs/tracking.md#gradients), by forward-mode dual numbers ([`Dual`]) through the spatial
//! closed form of the map engine ([`spatial::evaluate`]) — the same code that computes maps,
//! run on numbers that carry their derivatives. Planar arms go through it as chains too. Used by
//! `eval --gradient` ([`super::eval::gradients`]) and by the trackers of
//! [`crate::analysis::track`].

use super::dual::Dual;
use crate::engine::cpu::spatial::{self, ChainParams, JointValues};
use crate::error::Result;
use crate::indices::Quantity;
use crate::model::{JointKind, MAX_JOINTS, Model};

/// The value and gradient of one or more indices on one arm.
#[derive(Debug, Clone)]
pub struct Gradient<'a> {
    model: &'a Model,
    quantities: Vec<Quantity>,
    params: ChainParams<f64>,
}

/// The joint values of q as K-input duals: input k is joint k (its angle for cos and sin,
/// its displacement for a prismatic joint).
fn joint_values<const K: usize>(model: &Model, q: &[f64], seeded: bool) -> JointValues<Dual<K>> {
    let zero = Dual::<K>::constant(0.0);
    let mut v = JointValues {
        cos: [zero; MAX_JOINTS],
        sin: [zero; MAX_JOINTS],
        disp: [zero; MAX_JOINTS],
    };
    for (k, (joint, &x)) in model.joints.iter().zip(q).enumerate() {
        match (joint.kind, seeded) {
            (JointKind::Revolute, true) => (v.cos[k], v.sin[k]) = Dual::cos_sin(x, k),
            (JointKind::Revolute, false) => {
                let (s, c) = x.sin_cos();
                (v.cos[k], v.sin[k]) = (Dual::constant(c), Dual::constant(s));
            }
            (JointKind::Prismatic, true) => v.disp[k] = Dual::input(x, k),
            (JointKind::Prismatic, false) => v.disp[k] = Dual::constant(x),
        }
    }
    v
}

/// Every quantity's value and gradient at q, through the closed form with duals of
/// [`MAX_JOINTS`] inputs ([`spatial::evaluate_any`]: one instance of the closed form for every
/// arm, the inputs past n left at 0 and out of the result). An arm of n joints pays for
/// MAX_JOINTS derivatives rather than n; a gradient is one configuration, not a map, and this
/// keeps the library's build from compiling the closed form once per arm size.
fn differentiate(g: &Gradient, q: &[f64]) -> Vec<(f64, Vec<f64>)> {
    let n = g.model.n();
    let values = joint_values::<MAX_JOINTS>(g.model, q, true);
    let res = spatial::evaluate_any::<Dual<MAX_JOINTS>>(&g.params, &values);
    g.quantities
        .iter()
        .map(|&qty| {
            let d = res.get(qty);
            (d.re, d.du[..n].to_vec())
        })
        .collect()
}

/// The first quantity's value at q through the closed form, on plain numbers (duals without
/// inputs).
fn value_of(g: &Gradient, q: &[f64]) -> f64 {
    let res = spatial::evaluate_any::<Dual<0>>(&g.params, &joint_values::<0>(g.model, q, false));
    res.get(g.quantities[0]).re
}

impl<'a> Gradient<'a> {
    /// The evaluator of several quantities (reach along `reach_dir`).
    pub fn of(
        model: &'a Model,
        quantities: &[Quantity],
        opts: &crate::indices::IndexOptions,
        reach_dir: [f64; 3],
    ) -> Result<Gradient<'a>> {
        Ok(Gradient {
            model,
            quantities: quantities.to_vec(),
            params: ChainParams::for_model(model, quantities, opts, reach_dir)?,
        })
    }

    /// w(q) (rad or m) of the first quantity; NaN where it is undefined.
    pub fn value(&self, q: &[f64]) -> f64 {
        value_of(self, q)
    }

    /// w(q) and ∂w/∂qₖ (per rad or per m) of the first quantity.
    pub fn value_and_gradient(&self, q: &[f64]) -> (f64, Vec<f64>) {
        self.all(q).swap_remove(0)
    }

    /// Every quantity's value and gradient at q, in the order given.
    pub fn all(&self, q: &[f64]) -> Vec<(f64, Vec<f64>)> {
        assert_eq!(q.len(), self.model.n(), "one value per joint");
        differentiate(self, q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::indices::{IndexOptions, Kind, Workspace};
    use nalgebra::Vector3;

    #[test]
    fn values_are_the_references_on_the_paper_arm() {
        let model = crate::testing::preset("paper");
        let q = [-0.26, 0.52, -1.05, 1.75];
        let opts = IndexOptions::default();
        let ws = Workspace::new(&model, &q).unwrap();
        let reference = ws.indices(&opts);
        for (kind, link) in [
            (Kind::Drmm, 2),
            (Kind::Rmm, 1),
            (Kind::Drmsi, 0),
            (Kind::Manip, 4),
            (Kind::Manip, 1),
        ] {
            let quantity = Quantity { kind, link };
            let text = quantity.name();
            let g = Gradient::of(&model, &[quantity], &opts, [0.0, 0.0, 1.0]).unwrap();
            let want = ws.value(&reference, quantity, &Vector3::z());
            let (v, grad) = g.value_and_gradient(&q);
            assert!((v - want).abs() <= 1e-9 * want.abs(), "{text}: {v} {want}");
            assert_eq!(g.value(&q), v);
            // planar indices do not depend on q1
            // (to rounding: a constant index, manip:1, has a gradient of rounding errors only)
            let largest = grad.iter().map(|x| x.abs()).fold(0.0, f64::max);
            assert!(
                grad[0].abs() <= 1e-9 * largest + 1e-12,
                "{text}: ∂w/∂q1 = {:e} of {largest:e}",
                grad[0]
            );
        }
    }
}
