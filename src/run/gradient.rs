//! ∇w(q): the exact gradient of an index with respect to the joint positions
//! (docs/tracking.md#gradients), by forward-mode dual numbers ([`Dual`]) through the spatial
//! closed form of the map engine ([`spatial::evaluate`]) — the same code that computes maps,
//! run on numbers that carry their derivatives. Planar arms go through it as chains too. Used by
//! `eval --gradient` ([`super::eval::Evaluation::gradients`]) and by the trackers of
//! [`crate::analysis::track`].

use super::dual::Dual;
use crate::engine::cpu::lanes::{Lanes, Real, Wide};
use crate::engine::cpu::spatial::{self, ChainParams, JointValues};
use crate::error::Result;
use crate::indices::Quantity;
use crate::model::{JointKind, Model};

/// The value and gradient of one or more indices on one arm.
#[derive(Debug, Clone)]
pub struct Gradient<'a> {
    model: &'a Model,
    quantities: Vec<Quantity>,
    params: ChainParams<f64>,
}

/// Derivatives a pass of the closed form carries: the gradient of an n-joint arm takes ⌈n/4⌉
/// passes, each with the joints of one group of four as its inputs.
const INPUTS: usize = 4;

/// Joint k of kind `kind` at position `x` (rad or m) as a constant of `v`.
fn set_constant<L: Real<Scalar = f64>>(v: &mut JointValues<L>, k: usize, kind: JointKind, x: f64) {
    match kind {
        JointKind::Revolute => {
            let (s, c) = x.sin_cos();
            (v.cos[k], v.sin[k]) = (L::splat(c), L::splat(s));
        }
        JointKind::Prismatic => v.disp[k] = L::splat(x),
    }
}

/// The joint values of q as duals whose K inputs are joints `first`, `first` + 1, … (the angle
/// for cos and sin, the displacement of a prismatic joint); the other joints are constants.
fn joint_values<const K: usize>(model: &Model, q: &[f64], first: usize) -> JointValues<Dual<K>> {
    let mut v = JointValues::default();
    for (k, (joint, &x)) in model.joints.iter().zip(q).enumerate() {
        match (joint.kind, k.checked_sub(first).filter(|&i| i < K)) {
            (JointKind::Revolute, Some(i)) => (v.cos[k], v.sin[k]) = Dual::cos_sin(x, i),
            (JointKind::Prismatic, Some(i)) => v.disp[k] = Dual::input(x, i),
            (kind, None) => set_constant(&mut v, k, kind, x),
        }
    }
    v
}

/// Every quantity's value and gradient at q, through the closed form on duals of [`INPUTS`]
/// inputs ([`spatial::evaluate_any`]: one instance for every arm), one pass per group of
/// [`INPUTS`] joints. Each derivative is computed by the same operations whichever pass carries
/// it, so the passes give the gradient one pass of n inputs would, bit for bit, and the value is
/// the same in each. Four inputs fill one 256-bit register; the library's build compiled the
/// closed form on duals of [`MAX_JOINTS`](crate::model::MAX_JOINTS) inputs in about 6 s
/// more.
fn differentiate(g: &Gradient, q: &[f64]) -> Vec<(f64, Vec<f64>)> {
    let n = g.model.n();
    let mut out: Vec<(f64, Vec<f64>)> = g
        .quantities
        .iter()
        .map(|_| (f64::NAN, Vec::with_capacity(n)))
        .collect();
    for first in (0..n).step_by(INPUTS) {
        let values = joint_values::<INPUTS>(g.model, q, first);
        let res = spatial::evaluate_any::<Dual<INPUTS>>(&g.params, &values);
        for (o, &qty) in out.iter_mut().zip(&g.quantities) {
            let d = res.get(qty);
            o.0 = d.re;
            o.1.extend_from_slice(&d.du[..INPUTS.min(n - first)]);
        }
    }
    out
}

/// The first quantity's value at q through the closed form, on the f64 pack of the map
/// engine (every lane the same configuration): the instance of
/// [`MAX_JOINTS`](crate::model::MAX_JOINTS) joints that maps longer chains, not one of its own.
/// A dual number's value is computed by the same operations on f64, so this is the value
/// [`differentiate`] gives, bit for bit.
fn value_of(g: &Gradient, q: &[f64]) -> f64 {
    type P = <f64 as Wide>::Pack;
    let mut v = JointValues::<P>::default();
    for (k, (joint, &x)) in g.model.joints.iter().zip(q).enumerate() {
        set_constant(&mut v, k, joint.kind, x);
    }
    spatial::evaluate_any::<P>(&g.params, &v)
        .get(g.quantities[0])
        .lane(0)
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
