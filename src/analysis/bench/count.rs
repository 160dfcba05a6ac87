//! The kernel's operation count, counted, not estimated ([`operations_per_configuration`]):
//! the CPU twin run on numbers that count the arithmetic done on them ([`Counted`]).

use crate::engine::Job;
use crate::engine::cpu::lanes::{LANES, Pack, Real, Scalar};
use crate::engine::cpu::planar::{self, Params};
use crate::engine::cpu::spatial::{ChainParams, JointValues, evaluate_any};
use crate::error::Result;
use crate::model::planar::MAX_LINKS;
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};

thread_local! {
    static OPERATIONS: Cell<u64> = const { Cell::new(0) };
}

/// An f64 that counts the arithmetic done on it (add, sub, mul, div, neg, sqrt: one each).
#[derive(Debug, Clone, Copy, Default, PartialEq, PartialOrd, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(transparent)]
pub struct Counted(pub f64);

fn count() {
    OPERATIONS.with(|c| c.set(c.get() + 1));
}

macro_rules! counted {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Counted {
            type Output = Counted;
            fn $method(self, rhs: Counted) -> Counted {
                count();
                Counted(self.0 $op rhs.0)
            }
        }
    };
}

counted!(Add, add, +);
counted!(Sub, sub, -);
counted!(Mul, mul, *);
counted!(Div, div, /);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        count();
        Counted(-self.0)
    }
}

impl Scalar for Counted {
    const EPSILON: f64 = f64::EPSILON;
    const NAN: Counted = Counted(f64::NAN);
    fn of(x: f64) -> Counted {
        Counted(x)
    }
    fn sqrt(self) -> Counted {
        count();
        Counted(self.0.sqrt())
    }
    fn mul_add(self, a: Counted, b: Counted) -> Counted {
        count();
        count();
        Counted(self.0.mul_add(a.0, b.0))
    }
}

/// One counted number (the spatial closed form's [`Real`]): each operation counts as it does
/// on [`Scalar`]; a comparison counts nothing, as on a [`Pack`].
impl Real for Counted {
    type Scalar = Counted;
    fn splat(x: Counted) -> Counted {
        x
    }
    fn sqrt(self) -> Counted {
        Scalar::sqrt(self)
    }
    fn mul_add(self, a: Counted, b: Counted) -> Counted {
        Scalar::mul_add(self, a, b)
    }
    fn select_gt(a: Counted, b: Counted, yes: Counted, no: Counted) -> Counted {
        if a.0 > b.0 { yes } else { no }
    }
}

/// Arithmetic operations the CPU twin does per configuration for `job` (trigonometry excluded:
/// it comes from tables), counted by running the kernel on [`Counted`] numbers.
pub fn operations_per_configuration(job: &Job) -> Result<f64> {
    if job.planar.is_none() {
        return chain_operations(job);
    }
    let params = Params::<Counted>::new(job)?;
    let q = job.slice.config(job.len() / 2);
    let zero = Pack::splat(Counted(0.0));
    let (mut cos, mut sin) = ([zero; MAX_LINKS], [zero; MAX_LINKS]);
    let mut theta = 0.0;
    for i in 0..params.n {
        theta += q[i];
        cos[i] = Pack::splat(Counted(theta.cos()));
        sin[i] = Pack::splat(Counted(theta.sin()));
    }
    OPERATIONS.with(|c| c.set(0));
    std::hint::black_box(planar::evaluate_any(&params, &cos, &sin));
    Ok(OPERATIONS.with(|c| c.get()) as f64 / LANES as f64)
}

/// [`operations_per_configuration`] for the spatial kernel (`engine::cpu::spatial`), at the middle
/// cell of the slice. The spatial closed form is generic over [`Real`], so it runs on one
/// counted number rather than a pack of eight: the same operations, counted once rather than
/// eight times, in a smaller instance to compile.
fn chain_operations(job: &Job) -> Result<f64> {
    let params = ChainParams::<Counted>::new(job)?;
    let user = job.slice.user_config(job.len() / 2);
    let mut q = JointValues::<Counted>::default();
    for (i, joint) in job.model.joints.iter().enumerate() {
        let value = joint.from_user(user[i]);
        q.cos[i] = Counted(value.cos());
        q.sin[i] = Counted(value.sin());
        q.disp[i] = Counted(value);
    }
    OPERATIONS.with(|c| c.set(0));
    std::hint::black_box(evaluate_any(&params, &q));
    Ok(OPERATIONS.with(|c| c.get()) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{Kind, Quantity};
    use crate::slice::Slice;

    #[test]
    fn counting_sees_more_work_for_more_indices_and_links() {
        let model = crate::testing::preset("paper");
        let job = |kinds: &[Kind]| {
            let q = Quantity::select(model.ranks(), kinds, &[]).unwrap();
            Job::builder(model.clone(), Slice::paper(9))
                .quantities(q)
                .build()
                .unwrap()
        };
        let drmm = operations_per_configuration(&job(&[Kind::Drmm])).unwrap();
        let all = operations_per_configuration(&job(&Kind::ALL)).unwrap();
        assert!(drmm > 100.0 && all > drmm * 1.3, "{drmm} {all}");
        // an 8-link arm costs more than a 4-link arm
        let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(1);
        let big = crate::testing::random_robot(&mut rng, 8).model().unwrap();
        let slice = Slice::parse(8, &["q2=1:179:9".into()], &[]).unwrap();
        let eight =
            operations_per_configuration(&Job::builder(big, slice).build().unwrap()).unwrap();
        assert!(eight > 3.0 * drmm, "{eight} {drmm}");
    }
}
