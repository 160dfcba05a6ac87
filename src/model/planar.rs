//! The planar arm: its description ([`Robot`], as the TOML file gives it; read by
//! `crate::load::toml`) and the chain it is: every joint turns about +x, every link points along +z at q = 0,
//! gravity along −z. [`Model::planar`] builds it from the TOML description; [`Model::as_planar`]
//! recognises it in any model (a URDF written that way too), which is what the planar fast path
//! (closed form in the shader and its twin) needs.

use super::{Inertia, Joint, JointKind, Model, Ranks, Source, Task};
use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};

/// How far from the planar form a number may be and still count as planar.
const PLANAR_TOL: f64 = 1e-12;

/// The smallest and largest number of links drmap handles.
pub const MIN_LINKS: usize = 2;
/// The largest number of links (the shader's fixed array size).
pub const MAX_LINKS: usize = 8;

/// One rigid link, turning about +x at its own joint.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Link {
    /// Length lᵢ from its joint to its tip, m.
    pub length: f64,
    /// Mass mᵢ, kg.
    pub mass: f64,
    /// Distance of the centre of mass from the link's joint along the link, m.
    pub com: f64,
    /// Moment of inertia about the centre of mass, normal to the plane, kg·m².
    pub inertia: f64,
    /// Viscous joint friction dᵢ, N·m·s/rad.
    pub friction: f64,
}

/// A planar serial arm of 2…8 revolute joints in the y–z plane.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Robot {
    /// A name for titles and metadata.
    pub name: String,
    /// Gravity along −z, m/s².
    pub gravity: f64,
    /// The links, base to hand.
    pub links: Vec<Link>,
}

impl Robot {
    /// Number of links n.
    pub fn n(&self) -> usize {
        self.links.len()
    }
}

impl Model {
    /// The chain of a planar arm: joint i at the tip of link i − 1, axis +x, link i along +z with
    /// its centre of mass at `com` and the moment of inertia `inertia` about +x (a thin rod:
    /// diag(I, I, 0), which satisfies the triangle inequality; only Ixx enters planar motion).
    /// Its generic ranks are the planar closed form; the mass-matrix check is the loader's
    /// (`crate::load::check`).
    pub fn planar(robot: &Robot) -> crate::error::Result<Model> {
        let mut joints = Vec::with_capacity(robot.n());
        let mut bodies = Vec::with_capacity(robot.n());
        let mut offset = 0.0;
        for (i, link) in robot.links.iter().enumerate() {
            joints.push(Joint {
                name: format!("q{}", i + 1),
                kind: JointKind::Revolute,
                placement: Translation3::new(0.0, 0.0, offset).into(),
                axis: Vector3::x_axis(),
                limits: None,
                damping: link.friction,
                armature: 0.0,
            });
            bodies.push(Inertia {
                mass: link.mass,
                com: Vector3::new(0.0, 0.0, link.com),
                rot: Matrix3::from_diagonal(&Vector3::new(link.inertia, link.inertia, 0.0)),
            });
            offset = link.length;
        }
        Model::new(
            robot.name.clone(),
            joints,
            bodies,
            Translation3::new(0.0, 0.0, offset).into(),
            Vector3::new(0.0, 0.0, -robot.gravity),
            Task::Position,
            Source::Planar(robot.clone()),
        )
        .map(|mut model| {
            // A planar arm's generic ranks have a closed form (the loader samples them anyway,
            // and the two agree: indices::tests::sampled_ranks_reproduce_the_planar_rule).
            model.ranks = Ranks::planar(robot.n());
            model
        })
    }

    /// The planar arm this model is, if it is one: revolute joints about +x whose frames are
    /// not rotated, links along +z, centres of mass on the links, no armature, gravity along −z
    /// and the `position` task. Only the inertia about +x is kept (the others play no part in planar
    /// motion).
    pub fn as_planar(&self) -> Option<Robot> {
        if let Source::Planar(robot) = &self.source {
            return Some(robot.clone());
        }
        let small = |x: f64| x.abs() <= PLANAR_TOL;
        let along_z = |p: &Isometry3<f64>| {
            p.rotation.angle() <= PLANAR_TOL
                && small(p.translation.x)
                && small(p.translation.y)
                && p.translation.z > 0.0
        };
        if self.task != Task::Position
            || !(small(self.gravity.x) && small(self.gravity.y) && self.gravity.z <= 0.0)
            || self.joints[0].placement.rotation.angle() > PLANAR_TOL
            || !small(self.joints[0].placement.translation.y)
            || !small(self.joints[0].placement.translation.z)
        {
            return None;
        }
        let mut links = Vec::with_capacity(self.n());
        for (i, (joint, body)) in self.joints.iter().zip(&self.bodies).enumerate() {
            let next = self.joints.get(i + 1).map_or(&self.tip, |j| &j.placement);
            if joint.kind != JointKind::Revolute
                || joint.armature != 0.0
                || (joint.axis.into_inner() - Vector3::x()).norm() > PLANAR_TOL
                || !along_z(next)
                || !small(body.com.y)
                || body.com.z < 0.0
                || body.com.z > next.translation.z
            {
                return None;
            }
            links.push(Link {
                length: next.translation.z,
                mass: body.mass,
                com: body.com.z,
                inertia: body.rot[(0, 0)],
                friction: joint.damping,
            });
        }
        Some(Robot {
            name: self.name.clone(),
            gravity: -self.gravity.z,
            links,
        })
    }
}
