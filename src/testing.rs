//! The shipped presets and random robots and configurations for tests (also used by integration
//! tests and benches).

use crate::engine::{Job, Kind, Quantity};
use crate::indices::IndexOptions;
use crate::load::urdf::ChainOptions;
use crate::model::planar::{Link, Robot};
use crate::model::{Inertia, Joint, JointKind, Model, Source, Task};
use crate::slice::Slice;
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;

/// A shipped preset as `--preset NAME` loads it with no other flag.
pub fn preset(name: &str) -> Model {
    Model::preset(name, &ChainOptions::default()).expect("a shipped preset loads")
}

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
    let model = robot.model().expect("a valid planar arm");
    let opts = IndexOptions {
        scale: 100.0,
        ..Default::default()
    };
    // The kinds this arm has (a 2-link arm has no reconfiguration index); manip where none.
    let ranks = model.ranks();
    let mut have: Vec<Kind> = kinds
        .iter()
        .copied()
        .filter(|&k| !ranks.links(k).is_empty() || (!k.per_link() && ranks.has(k, 0)))
        .collect();
    if have.is_empty() {
        have.push(Kind::Manip);
    }
    let quantities = Quantity::select(ranks, &have, links).expect("valid selection");
    Job::builder(model, slice)
        .quantities(quantities)
        .options(opts)
        .reach_dir([0.0, 0.3, 1.0])
        .build()
        .expect("valid job")
}

/// A random unit vector.
fn random_unit(rng: &mut impl Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        if v.norm() > 0.2 && v.norm() <= 1.0 {
            return v.normalize();
        }
    }
}

/// A random spatial chain of `n` joints: random placements (offsets up to 0.4 m, any rotation),
/// random axes, about one joint in four prismatic, bodies of 0.2…3 kg with random centres of mass
/// and physical inertias (random principal moments that satisfy the triangle inequality, in a
/// random orientation), random damping and limits.
pub fn random_chain(rng: &mut impl Rng, n: usize, task: Task) -> Model {
    let joints = (0..n)
        .map(|i| {
            let rotation = UnitQuaternion::from_scaled_axis(
                random_unit(rng) * rng.random_range(0.0..std::f64::consts::PI),
            );
            let offset = random_unit(rng) * rng.random_range(0.05..0.4);
            let prismatic = i > 0 && rng.random_bool(0.25);
            Joint {
                name: format!("j{}", i + 1),
                kind: if prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                placement: Isometry3::from_parts(Translation3::from(offset), rotation),
                axis: Unit::new_normalize(random_unit(rng)),
                limits: Some(if prismatic { [-0.3, 0.3] } else { [-2.5, 2.5] }),
                damping: rng.random_range(0.0..2.0),
                armature: 0.0,
            }
        })
        .collect();
    let bodies = (0..n)
        .map(|_| {
            let mass = rng.random_range(0.2..3.0);
            // Principal moments of a box of random sides: always physical.
            let [a, b, c] = [0; 3].map(|_| rng.random_range(0.03..0.3f64).powi(2));
            let moments = Vector3::new(b + c, a + c, a + b) * mass / 12.0;
            let r = UnitQuaternion::from_scaled_axis(random_unit(rng) * rng.random_range(0.0..3.0))
                .to_rotation_matrix();
            Inertia {
                mass,
                com: Vector3::from_fn(|_, _| rng.random_range(-0.2..0.2)),
                rot: r.matrix() * Matrix3::from_diagonal(&moments) * r.matrix().transpose(),
            }
        })
        .collect();
    let tip = Isometry3::from_parts(
        Translation3::from(random_unit(rng) * rng.random_range(0.05..0.3)),
        UnitQuaternion::identity(),
    );
    Model::new(
        format!("chain-{n}"),
        joints,
        bodies,
        tip,
        Vector3::new(0.0, 0.0, -9.81),
        task,
        Source::Urdf {
            file: "random".into(),
            base: "base".into(),
            tip: "tip".into(),
        },
    )
    .and_then(crate::load::check)
    .expect("a random chain with mass everywhere is valid")
}

/// A random configuration within the model's sampling range.
pub fn random_q(rng: &mut impl Rng, model: &Model) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| {
            let [lo, hi] = j.sample_range();
            rng.random_range(lo..=hi)
        })
        .collect()
}
