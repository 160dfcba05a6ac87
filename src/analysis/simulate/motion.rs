//! The desired motion between a trajectory's samples (docs/tracking.md#simulating-a-tracked-trajectory):
//! quintic Hermite interpolation, C² — positions, rates and accelerations continuous — so that
//! computed-torque control asks for continuous torques.
//!
//! At each sample the rate and acceleration are estimated by finite differences of the samples
//! (central inside, second-order one-sided at the ends); between samples tₖ and tₖ₊₁ each joint
//! follows the quintic polynomial that matches position, rate and acceleration at both. Before
//! the first sample the motion is the first sample at rest, after the last the last at rest.

use crate::error::{Error, Result};

/// The desired motion q_d(t), q̇_d(t), q̈_d(t) of every joint.
#[derive(Debug, Clone, PartialEq)]
pub struct DesiredMotion {
    /// The first sample's time, s.
    pub t0: f64,
    /// The step between samples, s.
    pub h: f64,
    /// Position, rate and acceleration of every joint at every sample: `[sample][joint]`.
    q: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
}

/// q_d, q̇_d and q̈_d at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Desired {
    /// Positions (rad or m).
    pub q: Vec<f64>,
    /// Rates.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
}

impl DesiredMotion {
    /// The motion through `q` (at least two samples, each of the same joints) at times
    /// t0, t0 + h, ….
    pub fn new(t0: f64, h: f64, q: Vec<Vec<f64>>) -> Result<DesiredMotion> {
        let len = q.len();
        if len < 2 || !(h.is_finite() && h > 0.0) {
            return Err(Error::Argument(format!(
                "a desired motion needs at least 2 samples at a positive step ({len} at {h} s)"
            )));
        }
        let n = q[0].len();
        let at = |k: usize, j: usize| q[k][j];
        let v = (0..len)
            .map(|k| {
                (0..n)
                    .map(|j| match (k, len) {
                        (_, 2) => (at(1, j) - at(0, j)) / h,
                        (0, _) => (-3.0 * at(0, j) + 4.0 * at(1, j) - at(2, j)) / (2.0 * h),
                        (k, _) if k == len - 1 => {
                            (3.0 * at(k, j) - 4.0 * at(k - 1, j) + at(k - 2, j)) / (2.0 * h)
                        }
                        (k, _) => (at(k + 1, j) - at(k - 1, j)) / (2.0 * h),
                    })
                    .collect()
            })
            .collect();
        let h2 = h * h;
        let a = (0..len)
            .map(|k| {
                (0..n)
                    .map(|j| match (k, len) {
                        (_, 2) => 0.0,
                        (_, 3) => (at(2, j) - 2.0 * at(1, j) + at(0, j)) / h2,
                        (0, _) => {
                            (2.0 * at(0, j) - 5.0 * at(1, j) + 4.0 * at(2, j) - at(3, j)) / h2
                        }
                        (k, _) if k == len - 1 => {
                            (2.0 * at(k, j) - 5.0 * at(k - 1, j) + 4.0 * at(k - 2, j)
                                - at(k - 3, j))
                                / h2
                        }
                        (k, _) => (at(k + 1, j) - 2.0 * at(k, j) + at(k - 1, j)) / h2,
                    })
                    .collect()
            })
            .collect();
        Ok(DesiredMotion { t0, h, q, v, a })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// Whether there are no samples (never).
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.q[0].len()
    }

    /// Time of the last sample, s.
    pub fn end(&self) -> f64 {
        self.t0 + self.h * (self.len() - 1) as f64
    }

    /// q_d, q̇_d, q̈_d at time t.
    pub fn at(&self, t: f64) -> Desired {
        let n = self.joints();
        let last = self.len() - 1;
        let rest = |k: usize| Desired {
            q: self.q[k].clone(),
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        let u = (t - self.t0) / self.h;
        if u.is_nan() || u < 0.0 {
            return rest(0);
        }
        if u > last as f64 {
            return rest(last);
        }
        let k = (u.floor() as usize).min(last - 1);
        let s = u - k as f64;
        let h = self.h;
        let mut out = Desired {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        for j in 0..n {
            let (p0, p1) = (self.q[k][j], self.q[k + 1][j]);
            let (v0, v1) = (h * self.v[k][j], h * self.v[k + 1][j]);
            let (a0, a1) = (h * h * self.a[k][j], h * h * self.a[k + 1][j]);
            let dp = p1 - p0;
            // p(s) = c0 + c1 s + … + c5 s⁵ matching p, p', p'' at s = 0 and 1
            let c = [
                p0,
                v0,
                0.5 * a0,
                10.0 * dp - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                -15.0 * dp + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                6.0 * dp - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1,
            ];
            let (mut p, mut d, mut dd) = (0.0, 0.0, 0.0);
            for i in (0..6).rev() {
                p = p * s + c[i];
                if i >= 1 {
                    d = d * s + i as f64 * c[i];
                }
                if i >= 2 {
                    dd = dd * s + (i * (i - 1)) as f64 * c[i];
                }
            }
            out.q[j] = p;
            out.qd[j] = d / h;
            out.qdd[j] = dd / (h * h);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_motion_passes_the_samples_and_is_twice_continuously_differentiable() {
        let h = 0.05;
        let f = |t: f64| [t.sin(), (2.0 * t).cos() + t * t];
        let q: Vec<Vec<f64>> = (0..40).map(|k| f(0.3 + k as f64 * h).to_vec()).collect();
        let m = DesiredMotion::new(0.3, h, q.clone()).unwrap();
        for k in 0..40 {
            let d = m.at(0.3 + k as f64 * h);
            assert!((d.q[0] - q[k][0]).abs() < 1e-13 && (d.q[1] - q[k][1]).abs() < 1e-13);
        }
        // continuity of q, q̇, q̈ across a knot, from both sides
        let knot = 0.3 + 17.0 * h;
        let (a, b) = (m.at(knot - 1e-9), m.at(knot + 1e-9));
        for j in 0..2 {
            assert!((a.q[j] - b.q[j]).abs() < 1e-8);
            assert!((a.qd[j] - b.qd[j]).abs() < 1e-6);
            assert!(
                (a.qdd[j] - b.qdd[j]).abs() < 1e-4,
                "{} {}",
                a.qdd[j],
                b.qdd[j]
            );
        }
        // between samples it follows the function it sampled, to the order of the estimates
        // (linear interpolation would be h²/8 · |q''| ≈ 3·10⁻⁴ off)
        for i in 0..200 {
            let t = 0.3 + h + i as f64 * 0.0085;
            let (d, want) = (m.at(t), f(t));
            assert!((d.q[0] - want[0]).abs() < 1e-5, "{t}: {}", d.q[0] - want[0]);
            assert!((d.qd[0] - t.cos()).abs() < 2e-3, "{t}");
            assert!((d.qdd[0] + t.sin()).abs() < 5e-2, "{t}");
        }
        // the rate is the derivative of the position
        let t = 0.3 + 7.4 * h;
        let num = (m.at(t + 1e-6).q[1] - m.at(t - 1e-6).q[1]) / 2e-6;
        assert!((num - m.at(t).qd[1]).abs() < 1e-6);
        // at rest outside the samples
        let after = m.at(100.0);
        assert_eq!(after.q, q[39]);
        assert_eq!(after.qd, [0.0, 0.0]);
    }
}
