//! Forward kinematics of the chain: every body's frame, joint axis and origin at a configuration
//! ([`Frames`]), and the velocities and accelerations of every body for a motion ([`Motion`]).

use crate::model::{Inertia, JointKind, Model};
use nalgebra::{Isometry3, Point3, Vector3};

/// The pose of every body at one configuration, in the world frame.
#[derive(Debug, Clone)]
pub struct Frames {
    /// Tᵢ: body i's frame (joint i's frame after its motion), i = 0…n−1.
    pub body: Vec<Isometry3<f64>>,
    /// aᵢ: joint i's axis.
    pub axis: Vec<Vector3<f64>>,
    /// The hand's frame.
    pub hand: Isometry3<f64>,
}

impl Frames {
    /// The frames at q (rad for revolute joints, m for prismatic ones).
    pub fn new(model: &Model, q: &[f64]) -> Frames {
        let n = model.n();
        assert_eq!(
            q.len(),
            n,
            "configuration of {} values for {n} joints",
            q.len()
        );
        let mut body = Vec::with_capacity(n);
        let mut axis = Vec::with_capacity(n);
        let mut parent = Isometry3::identity();
        for (joint, &qi) in model.joints.iter().zip(q) {
            let frame = parent * joint.placement;
            axis.push(frame.rotation * joint.axis.into_inner());
            let motion: Isometry3<f64> = match joint.kind {
                JointKind::Revolute => Isometry3::rotation(joint.axis.into_inner() * qi),
                JointKind::Prismatic => {
                    nalgebra::Translation3::from(joint.axis.into_inner() * qi).into()
                }
            };
            parent = frame * motion;
            body.push(parent);
        }
        Frames {
            hand: parent * model.tip,
            body,
            axis,
        }
    }

    /// oᵢ: the origin of body i's frame (a point on joint i's axis).
    pub fn origin(&self, i: usize) -> Vector3<f64> {
        self.body[i].translation.vector
    }

    /// Link j's point pⱼ (1-based): the origin of joint j + 1 at q_{j+1} = 0, or for j = n the
    /// hand. It is fixed to body j − 1.
    pub fn point(&self, model: &Model, j: usize) -> Vector3<f64> {
        if j == model.n() {
            self.hand.translation.vector
        } else {
            (self.body[j - 1] * Point3::from(model.joints[j].placement.translation.vector)).coords
        }
    }

    /// Every link point p₁…pₙ (the hand last).
    pub fn points(&self, model: &Model) -> Vec<Vector3<f64>> {
        (1..=model.n()).map(|j| self.point(model, j)).collect()
    }

    /// The arm as drawn: joint 1's origin, then every link point p₁…pₙ (the hand last).
    pub fn skeleton(&self, model: &Model) -> Vec<Vector3<f64>> {
        std::iter::once(self.origin(0))
            .chain(self.points(model))
            .collect()
    }

    /// Body i's inertia in the world frame.
    pub fn inertia(&self, model: &Model, i: usize) -> Inertia {
        model.bodies[i].transformed(&self.body[i])
    }
}

/// Angular and linear velocities and accelerations of every body for a motion (q, q̇, q̈):
/// the forward pass of recursive Newton–Euler, also what J̇q̇ is (q̈ = 0).
#[derive(Debug, Clone)]
pub struct Motion {
    /// ωᵢ.
    pub omega: Vec<Vector3<f64>>,
    /// ω̇ᵢ.
    pub alpha: Vec<Vector3<f64>>,
    /// Velocity of oᵢ.
    pub vel: Vec<Vector3<f64>>,
    /// Acceleration of oᵢ.
    pub acc: Vec<Vector3<f64>>,
}

impl Motion {
    /// The motion at (`frames`, q̇, q̈) with the base accelerating at `base_acc` (−gravity puts
    /// gravity into every body's acceleration, as RNEA does).
    pub fn new(
        model: &Model,
        frames: &Frames,
        qd: &[f64],
        qdd: &[f64],
        base_acc: Vector3<f64>,
    ) -> Motion {
        let n = model.n();
        let mut m = Motion {
            omega: Vec::with_capacity(n),
            alpha: Vec::with_capacity(n),
            vel: Vec::with_capacity(n),
            acc: Vec::with_capacity(n),
        };
        let (mut w, mut dw, mut v, mut a, mut o) = (
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            base_acc,
            Vector3::zeros(),
        );
        for i in 0..n {
            let oi = frames.origin(i);
            let r = oi - o;
            let ax = frames.axis[i];
            // The point of body i − 1 where oᵢ is.
            let vp = v + w.cross(&r);
            let ap = a + dw.cross(&r) + w.cross(&w.cross(&r));
            match model.joints[i].kind {
                JointKind::Revolute => {
                    v = vp;
                    a = ap;
                    dw += ax * qdd[i] + w.cross(&(ax * qd[i]));
                    w += ax * qd[i];
                }
                JointKind::Prismatic => {
                    v = vp + ax * qd[i];
                    a = ap + 2.0 * w.cross(&(ax * qd[i])) + ax * qdd[i];
                }
            }
            o = oi;
            m.omega.push(w);
            m.alpha.push(dw);
            m.vel.push(v);
            m.acc.push(a);
        }
        m
    }

    /// Velocity of the point `p` fixed to body i.
    pub fn point_velocity(&self, frames: &Frames, i: usize, p: &Vector3<f64>) -> Vector3<f64> {
        self.vel[i] + self.omega[i].cross(&(p - frames.origin(i)))
    }

    /// Acceleration of the point `p` fixed to body i.
    pub fn point_acceleration(&self, frames: &Frames, i: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let r = p - frames.origin(i);
        let w = self.omega[i];
        self.acc[i] + self.alpha[i].cross(&r) + w.cross(&w.cross(&r))
    }
}
