//! The inertia of a rigid body: mass, centre of mass and rotational inertia about it, in the
//! frame of the body it belongs to. Merging bodies (fixed joints, locked off-chain links) and
//! moving them between frames is all the spatial algebra the chain needs.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// Mass, centre of mass and 3×3 inertia about the centre of mass, in some body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m, in the frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, kg·m², in the frame's axes.
    pub rot: Matrix3<f64>,
}

/// [a]ₓ [a]ₓᵀ = |a|² I − a aᵀ: the parallel-axis term of a unit mass at offset a.
fn parallel_axis(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * a.norm_squared() - a * a.transpose()
}

impl Inertia {
    /// A body with no mass (a frame).
    pub fn zero() -> Inertia {
        Inertia {
            mass: 0.0,
            com: Vector3::zeros(),
            rot: Matrix3::zeros(),
        }
    }

    /// The same body described in the frame that `pose` maps this body's frame into
    /// (x_outer = pose · x_inner).
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Inertia {
        let r = pose.rotation.to_rotation_matrix();
        Inertia {
            mass: self.mass,
            com: pose.transform_point(&Point3::from(self.com)).coords,
            rot: r.matrix() * self.rot * r.matrix().transpose(),
        }
    }

    /// Two bodies rigidly joined, in the same frame.
    pub fn merged(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                rot: self.rot + other.rot,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let rot = self.rot
            + self.mass * parallel_axis(&(self.com - com))
            + other.rot
            + other.mass * parallel_axis(&(other.com - com));
        Inertia { mass, com, rot }
    }

    /// Rotational inertia about the frame's origin.
    pub fn about_origin(&self) -> Matrix3<f64> {
        self.rot + self.mass * parallel_axis(&self.com)
    }
}
