//! Random robots and configurations for tests (also used by integration tests and benches).

use crate::engine::{Job, Kind, Quantity};
use crate::indices::IndexOptions;
use crate::robot::{Link, Robot};
use crate::slice::Slice;
use rand::Rng;

/// A random arm of `n` links with plausible, well-conditioned parameters.
pub fn random_robot(rng: &mut impl Rng, n: usize) -> Robot {
    let links = (0..n)
        .map(|_| {
            let length = rng.random_range(0.1..0.6);
            let mass = rng.random_range(0.3..3.0);
            Link {
                length,
                mass,
                com: rng.random_range(0.1..0.9) * length,
                inertia: mass * length * length * rng.random_range(0.02..0.3),
                friction: rng.random_range(0.0..3.0),
            }
        })
        .collect();
    Robot {
        name: format!("random-{n}"),
        gravity: 9.81,
        links,
    }
}

/// Random joint angles (rad) that keep away from the stretched, singular arm.
pub fn random_config(rng: &mut impl Rng, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let a = rng.random_range(0.3..2.6);
            if i == 0 || rng.random_bool(0.5) {
                a
            } else {
                -a
            }
        })
        .collect()
}

/// A job of `kinds` for `links` (all links where empty) with the paper's DRMSI scale s = 100
/// and an oblique reach direction, so that every option is exercised.
pub fn job(robot: Robot, slice: Slice, kinds: &[Kind], links: &[usize]) -> Job {
    let n = robot.n();
    let opts = IndexOptions {
        scale: 100.0,
        ..Default::default()
    };
    let quantities = Quantity::select(n, kinds, links).expect("valid selection");
    Job::new(robot, slice, quantities, opts, [0.3, 1.0]).expect("valid job")
}
