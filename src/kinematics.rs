//! Planar kinematics in the y–z plane (SPEC §1): joint origins, link tips, centres of mass,
//! point Jacobians and the velocity-product term J̇q̇. Reference code in f64.

use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Vector2};

/// Positions of one configuration: absolute angles, link directions, joint origins, centres of mass.
#[derive(Debug, Clone)]
pub struct Pose {
    /// θᵢ = q₁ + … + qᵢ (rad).
    pub theta: Vec<f64>,
    /// eᵢ = (−sin θᵢ, cos θᵢ).
    pub dir: Vec<Vector2<f64>>,
    /// o₁ … oₙ₊₁: joint origins; oⱼ₊₁ is the tip of link j, oₙ₊₁ the hand.
    pub origin: Vec<Vector2<f64>>,
    /// cᵢ: centre of mass of link i.
    pub com: Vec<Vector2<f64>>,
}

impl Pose {
    /// The pose at joint angles `q` (rad, relative).
    pub fn new(robot: &Robot, q: &[f64]) -> Pose {
        let n = robot.n();
        assert_eq!(
            q.len(),
            n,
            "configuration has {} angles, robot {n} links",
            q.len()
        );
        let mut theta = Vec::with_capacity(n);
        let mut dir = Vec::with_capacity(n);
        let mut origin = vec![Vector2::zeros()];
        let mut com = Vec::with_capacity(n);
        let mut t = 0.0;
        for (i, link) in robot.links.iter().enumerate() {
            t += q[i];
            let e = Vector2::new(-t.sin(), t.cos());
            theta.push(t);
            dir.push(e);
            com.push(origin[i] + link.com * e);
            origin.push(origin[i] + link.length * e);
        }
        Pose {
            theta,
            dir,
            origin,
            com,
        }
    }

    /// Tip of link j (1-based), oⱼ₊₁.
    pub fn tip(&self, j: usize) -> Vector2<f64> {
        self.origin[j]
    }

    /// 2×n Jacobian of a point `p` fixed to link `k` (1-based): column i ≤ k is x̂ × (p − oᵢ).
    pub fn point_jacobian(&self, k: usize, p: Vector2<f64>) -> DMatrix<f64> {
        let n = self.theta.len();
        let mut jac = DMatrix::zeros(2, n);
        for i in 0..k {
            let r = p - self.origin[i];
            jac[(0, i)] = -r.y;
            jac[(1, i)] = r.x;
        }
        jac
    }

    /// Jⱼ: the Jacobian of the tip of link j (1-based); j = n is the hand.
    pub fn tip_jacobian(&self, j: usize) -> DMatrix<f64> {
        self.point_jacobian(j, self.tip(j))
    }

    /// Jacobian of the centre of mass of link i (1-based).
    pub fn com_jacobian(&self, i: usize) -> DMatrix<f64> {
        self.point_jacobian(i, self.com[i - 1])
    }

    /// J̇ⱼq̇ for the tip of link j: the tip's acceleration when q̈ = 0, −Σᵢ≤ⱼ lᵢ θ̇ᵢ² eᵢ.
    pub fn tip_jdot_qdot(&self, robot: &Robot, qd: &[f64], j: usize) -> Vector2<f64> {
        let mut acc = Vector2::zeros();
        let mut w = 0.0;
        for i in 0..j {
            w += qd[i];
            acc -= robot.links[i].length * w * w * self.dir[i];
        }
        acc
    }
}

/// Tip velocity of link j, Jⱼ q̇.
pub fn tip_velocity(pose: &Pose, qd: &[f64], j: usize) -> Vector2<f64> {
    let v = pose.tip_jacobian(j) * DVector::from_column_slice(qd);
    Vector2::new(v[0], v[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{random_config, random_robot};
    use rand::{Rng, SeedableRng};

    #[test]
    fn zero_configuration_points_up() {
        let robot = Robot::preset("paper").unwrap();
        let pose = Pose::new(&robot, &[0.0; 4]);
        // Vector2 holds (y, z)
        approx::assert_abs_diff_eq!(pose.tip(4).x, 0.0);
        approx::assert_abs_diff_eq!(pose.tip(4).y, 1.2, epsilon = 1e-15);
        // a positive angle turns the arm towards −y (rotation about +x)
        let pose = Pose::new(&robot, &[0.1, 0.0, 0.0, 0.0]);
        assert!(pose.tip(4).x < 0.0);
    }

    #[test]
    fn jacobians_and_jdot_match_finite_differences() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        for n in 2..=8 {
            let robot = random_robot(&mut rng, n);
            let q = random_config(&mut rng, n);
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let pose = Pose::new(&robot, &q);
            let h = 1e-6;
            for j in 1..=n {
                let jac = pose.tip_jacobian(j);
                for c in 0..n {
                    let mut qp = q.clone();
                    let mut qm = q.clone();
                    qp[c] += h;
                    qm[c] -= h;
                    let d =
                        (Pose::new(&robot, &qp).tip(j) - Pose::new(&robot, &qm).tip(j)) / (2.0 * h);
                    assert!((d.x - jac[(0, c)]).abs() < 1e-8 && (d.y - jac[(1, c)]).abs() < 1e-8);
                }
                // J̇q̇ = d/dt (J(q(t)) q̇) along q(t) = q + t q̇.
                let at = |t: f64| {
                    let qt: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + t * b).collect();
                    tip_velocity(&Pose::new(&robot, &qt), &qd, j)
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                let jdqd = pose.tip_jdot_qdot(&robot, &qd, j);
                assert!(
                    (fd - jdqd).norm() < 1e-6 * (1.0 + jdqd.norm()),
                    "{fd} {jdqd}"
                );
            }
        }
    }
}
