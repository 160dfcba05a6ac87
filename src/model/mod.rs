//! The one model of an arm: a spatial serial chain of revolute and prismatic joints, each with
//! its placement, axis, limits and damping, and the rigid body it moves. The planar TOML arm and
//! every URDF become this; the algorithms (`crate::algorithm`) and the indices take it.
//!
//! Like Pinocchio's `Model`, it is constant; what depends on a configuration lives in the
//! workspaces of the algorithms ([`crate::algorithm::Frames`], [`crate::indices::Workspace`]).

pub mod inertia;
pub mod planar;

pub use crate::ranks::{HandAxes, Ranks};
pub use inertia::Inertia;
pub use planar::Robot;

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Unit, Vector3};

/// The fewest movable joints an arm may have (one for the hand's task, one of redundancy).
pub const MIN_JOINTS: usize = 2;
/// The most movable joints of a chain (the reference handles any; this keeps maps meaningful and
/// matches the fixed-size arrays of the spatial engines).
pub const MAX_JOINTS: usize = 12;

/// How a joint moves its body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// A rotation about the axis by q (rad).
    Revolute,
    /// A translation along the axis by q (m).
    Prismatic,
}

/// One movable joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name: `q3` for planar arms, the URDF joint's name otherwise.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Pose of the joint's frame at q = 0 in the frame of the body before it (the world for the
    /// first joint).
    pub placement: Isometry3<f64>,
    /// The joint's axis in its own frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower and upper position limits (rad or m); `None` for continuous joints.
    pub limits: Option<[f64; 2]>,
    /// Viscous damping dᵢ (N·m·s/rad or N·s/m).
    pub damping: f64,
    /// Armature (rotor inertia reflected through the gearing, kg·m² or kg), added to Mᵢᵢ as
    /// MuJoCo does; 0 for URDF and planar arms.
    pub armature: f64,
}

impl Joint {
    /// The unit users give this joint's positions in: `deg` or `m`.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            JointKind::Revolute => "deg",
            JointKind::Prismatic => "m",
        }
    }

    /// A user-facing position (degrees or metres) in the model's units (radians or metres).
    pub fn from_user(&self, value: f64) -> f64 {
        match self.kind {
            JointKind::Revolute => value.to_radians(),
            JointKind::Prismatic => value,
        }
    }

    /// A position in the model's units as users see it (degrees or metres).
    pub fn to_user(&self, value: f64) -> f64 {
        match self.kind {
            JointKind::Revolute => value.to_degrees(),
            JointKind::Prismatic => value,
        }
    }

    /// The range the generic rank rule samples: the limits, or ±180° for a continuous joint
    /// (±0.5 m for a prismatic joint without limits).
    pub fn sample_range(&self) -> [f64; 2] {
        self.limits.unwrap_or(match self.kind {
            JointKind::Revolute => [-std::f64::consts::PI, std::f64::consts::PI],
            JointKind::Prismatic => [-0.5, 0.5],
        })
    }
}

/// What the hand must do while the arm reconfigures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// Hold the hand's position (3 rows).
    Position,
    /// Hold the hand's position and orientation (6 rows: linear, then angular, world axes).
    Pose,
}

impl Task {
    /// Rows of the task Jacobian.
    pub fn rows(self) -> usize {
        match self {
            Task::Position => 3,
            Task::Pose => 6,
        }
    }

    /// Parses `position` or `pose`.
    pub fn parse(text: &str) -> Result<Task> {
        match text {
            "position" => Ok(Task::Position),
            "pose" => Ok(Task::Pose),
            other => Err(Error::Argument(format!(
                "--task '{other}': expected position or pose"
            ))),
        }
    }
}

/// Where a model came from: it decides the column names a user sees.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "format", rename_all = "lowercase")]
pub enum Source {
    /// A planar arm (TOML file or planar preset), kept as written.
    Planar(Robot),
    /// A URDF file (or a spatial preset): the file, the base and tip links of the chain.
    Urdf {
        /// The file, or `preset NAME`.
        file: String,
        /// The chain's base link.
        base: String,
        /// The hand's link.
        tip: String,
    },
    /// An MJCF file (or an MJCF preset): the file, the base body and the hand's body or site.
    Mjcf {
        /// The file, or `preset NAME`.
        file: String,
        /// The chain's base body.
        base: String,
        /// The hand's body or site.
        tip: String,
    },
}

/// A serial chain: movable joints base to hand, the bodies they move, the hand's frame.
#[derive(Debug, Clone)]
pub struct Model {
    /// A name for titles and metadata.
    pub name: String,
    /// The movable joints q₁…qₙ, base to hand.
    pub joints: Vec<Joint>,
    /// Body i (moved by joint i), in joint i's frame: its own link, the links merged into it by
    /// fixed joints and the locked bodies off the chain that hang from it.
    pub bodies: Vec<Inertia>,
    /// The hand's frame in the last body's frame.
    pub tip: Isometry3<f64>,
    /// Gravity's acceleration in the world (base) frame, m/s²; (0, 0, −9.81) by default.
    pub gravity: Vector3<f64>,
    /// The hand's task.
    pub task: Task,
    /// Where it came from.
    pub source: Source,
    /// The generic rank of every index, which the loader samples (`crate::load::check`); empty
    /// (every rank 0) until it has.
    pub ranks: Ranks,
}

impl Model {
    /// A model from its parts, checked: 2…[`MAX_JOINTS`] joints, one body each, finite numbers,
    /// non-negative damping, ordered limits, and an inertia matrix that is positive definite (every
    /// joint moves some mass) at the configurations the rank rule samples.
    pub fn new(
        name: String,
        joints: Vec<Joint>,
        bodies: Vec<Inertia>,
        tip: Isometry3<f64>,
        gravity: Vector3<f64>,
        task: Task,
        source: Source,
    ) -> Result<Model> {
        let n = joints.len();
        let bad = |m: String| Error::Model(format!("{name}: {m}"));
        if n < MIN_JOINTS {
            return Err(bad(format!(
                "the chain has {n} movable joint(s); drmap needs at least {MIN_JOINTS} (a task and \
                 one redundant joint)"
            )));
        }
        if n > MAX_JOINTS {
            return Err(bad(format!(
                "the chain has {n} movable joints; drmap handles at most {MAX_JOINTS}"
            )));
        }
        assert_eq!(bodies.len(), n, "one body per joint");
        for j in &joints {
            if !(j.damping.is_finite() && j.damping >= 0.0) {
                return Err(bad(format!(
                    "joint '{}': damping {} must be finite and ≥ 0",
                    j.name, j.damping
                )));
            }
            if !(j.armature.is_finite() && j.armature >= 0.0) {
                return Err(bad(format!(
                    "joint '{}': armature {} must be finite and ≥ 0",
                    j.name, j.armature
                )));
            }
            if let Some([lo, hi]) = j.limits
                && !(lo.is_finite() && hi.is_finite() && lo <= hi)
            {
                return Err(bad(format!(
                    "joint '{}': limits [{lo}, {hi}] must be finite with lower ≤ upper",
                    j.name
                )));
            }
        }
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(bad("gravity must be finite".into()));
        }
        let model = Model {
            name,
            joints,
            bodies,
            tip,
            gravity,
            task,
            source,
            ranks: Ranks::default(),
        };
        Ok(model)
    }

    /// Number of movable joints n.
    pub fn n(&self) -> usize {
        self.joints.len()
    }

    /// The joints' names, q₁ first.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Whether the arm came from a planar description (its files then use the planar columns).
    pub fn is_planar(&self) -> bool {
        matches!(self.source, Source::Planar(_))
    }

    /// The joint index (0-based) of `q3` or of a joint's name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name).or_else(|| {
            name.strip_prefix('q')
                .and_then(|k| k.parse::<usize>().ok())
                .filter(|k| (1..=self.n()).contains(k))
                .map(|k| k - 1)
        })
    }

    /// Joint positions (or rates) as users give them, degrees or metres, q1 first, in the
    /// model's units, rad or m (values past the n-th are ignored: [`Model::checked_from_user`]
    /// checks them first).
    pub fn from_user(&self, values: &[f64]) -> Vec<f64> {
        (values.iter().zip(&self.joints))
            .map(|(&v, joint)| joint.from_user(v))
            .collect()
    }

    /// [`Model::from_user`] of `values`, checked first: one finite number per joint; `what`
    /// names them in the error (`--at`, `q`).
    pub fn checked_from_user(&self, what: &str, values: &[f64]) -> Result<Vec<f64>> {
        let n = self.n();
        if values.len() != n {
            return Err(Error::Argument(format!(
                "{what} has {} values; the arm '{}' has {n} joints ({}, q1 first)",
                values.len(),
                self.name,
                self.joint_names().join(", ")
            )));
        }
        match values.iter().position(|v| !v.is_finite()) {
            Some(k) => Err(Error::Argument(format!(
                "{what}: q{} ({}) = {} is not a finite number",
                k + 1,
                self.joints[k].name,
                values[k]
            ))),
            None => Ok(self.from_user(values)),
        }
    }

    /// Whether q (model units) lies within every joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.joints.iter().zip(q).all(|(j, &x)| match j.limits {
            Some([lo, hi]) => x >= lo && x <= hi,
            None => true,
        })
    }

    /// The generic ranks of every index (as the loader sampled them).
    pub fn ranks(&self) -> &Ranks {
        &self.ranks
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_user_configuration_is_checked_then_converted_joint_by_joint() {
        let panda = crate::testing::preset("panda");
        let q = panda
            .checked_from_user("--at", &[90.0, 0.0, -45.0, -90.0, 0.0, 180.0, 30.0])
            .unwrap();
        assert_eq!(q.len(), 7);
        for (got, deg) in q.iter().zip([90.0f64, 0.0, -45.0, -90.0, 0.0, 180.0, 30.0]) {
            assert!((got - deg * std::f64::consts::PI / 180.0).abs() < 1e-15);
        }
        let short = panda.checked_from_user("--at", &[0.0; 3]).unwrap_err();
        assert!(
            short
                .to_string()
                .starts_with("--at has 3 values; the arm 'panda' has 7 joints (panda_joint1"),
            "{short}"
        );
        let mut nan = [0.0; 7];
        nan[4] = f64::NAN;
        let nan = panda.checked_from_user("q", &nan).unwrap_err();
        assert_eq!(
            nan.to_string(),
            "q: q5 (panda_joint5) = NaN is not a finite number"
        );
        // a prismatic joint's metres stay metres
        use rand::SeedableRng;
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let chains = (0..20).map(|_| crate::testing::random_chain(&mut rng, 6, super::Task::Pose));
        let mixed = chains
            .into_iter()
            .find(|m| {
                m.joints
                    .iter()
                    .any(|j| j.kind == super::JointKind::Prismatic)
            })
            .expect("a random chain with a prismatic joint");
        let q = mixed.from_user(&[10.0; 6]);
        for (x, joint) in q.iter().zip(&mixed.joints) {
            let expected = match joint.kind {
                super::JointKind::Revolute => 10f64.to_radians(),
                super::JointKind::Prismatic => 10.0,
            };
            assert_eq!(*x, expected);
        }
    }
}
