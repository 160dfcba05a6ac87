//! Integrating the arm's dynamics (paper Eq. 1) under a torque policy: the `simulate` command of
//! docs/outputs.md#simulate-csv and the paper's §3.2 experiment, with the classic RK4 step of [`algorithm::rk4_step`].
//!
//! The policy is a feedback of the time and the state: its torque is evaluated at every RK4
//! stage, from the stage's (t, q, q̇), and turned into q̈ by [`algorithm::forward_dynamics`].

pub mod csv;
pub mod motion;
mod policy;

pub use policy::{POLICIES, Policy, Tracking};

use crate::algorithm::{self, Frames, State};
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{DVector, Vector3};

/// The most integration steps one simulation may take (duration / dt).
pub const MAX_STEPS: usize = 10_000_000;

/// |hλ| along the negative real axis inside RK4's region of stability.
pub const RK4_STABLE: f64 = 2.785;

/// One classic fourth-order Runge–Kutta step of q̈ = `accel`(t, q, q̇) from time t: the stages
/// of [`algorithm::rk4_step`], each told its time (t, t + dt/2, t + dt/2, t + dt).
pub fn rk4_step_at(
    state: &State,
    t: f64,
    dt: f64,
    mut accel: impl FnMut(f64, &[f64], &[f64]) -> DVector<f64>,
) -> State {
    let mut stage = 0usize;
    let times = [t, t + dt / 2.0, t + dt / 2.0, t + dt];
    algorithm::rk4_step(state, dt, |q, qd| {
        let at = times[stage.min(3)];
        stage += 1;
        accel(at, q, qd)
    })
}

/// The largest RK4 step that is stable for the damping of the arm at q: RK4's stability bound
/// over the largest rate of decay, the largest eigenvalue of M(q)⁻¹D. `None` without damping.
pub fn stable_step(model: &Model, q: &[f64]) -> Option<f64> {
    let m = algorithm::crba(model, &Frames::new(model, q));
    let l = m.cholesky()?.l();
    let l_inv = l.clone().try_inverse()?;
    let d = nalgebra::DMatrix::from_diagonal(&DVector::from_iterator(
        model.n(),
        model.joints.iter().map(|j| j.damping),
    ));
    // M⁻¹D is similar to L⁻¹ D L⁻ᵀ, which is symmetric.
    let rate = (&l_inv * d * l_inv.transpose())
        .symmetric_eigen()
        .eigenvalues
        .max();
    (rate > 0.0).then(|| RK4_STABLE / rate)
}

/// The state at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Joint angles (rad) and rates (rad/s).
    pub state: State,
}

impl Sample {
    /// The point of every link j = 1…n (the hand last) at this sample, m.
    pub fn points(&self, model: &Model) -> Vec<Vector3<f64>> {
        Frames::new(model, &self.state.q).points(model)
    }
}

/// Every sample of a simulation, from t = 0 to its duration.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The samples, in time order; the first is the initial state.
    pub samples: Vec<Sample>,
}

/// A simulation in progress: an iterator over its samples, the initial state first, so that long
/// runs can be written as they go. It yields an error, then stops, if the state stops being finite.
pub struct Simulation<'a> {
    model: &'a Model,
    policy: Policy,
    state: State,
    dt: f64,
    duration: f64,
    steps: usize,
    /// Samples yielded so far.
    done: usize,
    failed: bool,
}

/// Number of steps of `dt` that cover `duration`: the ratio rounded when it is an integer up to
/// rounding, else rounded up (the last step is then shorter, so the run ends at `duration`).
fn step_count(duration: f64, dt: f64) -> Result<usize> {
    let ratio = duration / dt;
    // duration and dt are finite, dt > 0: the ratio is a number, possibly +∞
    if ratio > MAX_STEPS as f64 + 0.5 {
        return Err(Error::Argument(format!(
            "duration {duration} s at dt {dt} s is {ratio:.3e} steps; at most {MAX_STEPS} \
             (raise dt or shorten the duration)"
        )));
    }
    let nearest = ratio.round();
    let steps = if (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0) {
        nearest
    } else {
        ratio.ceil()
    };
    Ok(steps as usize)
}

impl<'a> Simulation<'a> {
    /// Validates the inputs and sets up the run: `q0` (rad) and `qd0` (rad/s) have one entry per
    /// joint, `dt` > 0 (s), `duration` ≥ 0 (s), at most [`MAX_STEPS`] steps.
    pub fn new(
        model: &'a Model,
        q0: &[f64],
        qd0: &[f64],
        policy: Policy,
        duration: f64,
        dt: f64,
    ) -> Result<Simulation<'a>> {
        let n = model.n();
        for (name, v) in [("q0", q0), ("qd0", qd0)] {
            if v.len() != n {
                return Err(Error::Argument(format!(
                    "{name} has {} values; the arm '{}' has {n} joints",
                    v.len(),
                    model.name
                )));
            }
            if !v.iter().all(|x| x.is_finite()) {
                return Err(Error::Argument(format!("{name} must be finite")));
            }
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::Argument(format!(
                "dt must be a finite time > 0 s, got {dt}"
            )));
        }
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(Error::Argument(format!(
                "duration must be a finite time ≥ 0 s, got {duration}"
            )));
        }
        let steps = step_count(duration, dt)?;
        policy.validate(model)?;
        if let Policy::Track(tracking) = &policy {
            let rate = tracking.rate();
            if dt * rate > RK4_STABLE {
                return Err(Error::Argument(format!(
                    "dt {dt} s is beyond RK4's stable step for the gains K_p = {}, K_d = {}:                      {:.3e} s (use --dt {:.1e} or smaller)",
                    tracking.kp,
                    tracking.kd,
                    RK4_STABLE / rate,
                    0.9 * RK4_STABLE / rate
                )));
            }
        }
        if policy.damped()
            && let Some(bound) = stable_step(model, q0)
            && dt > bound
        {
            return Err(Error::Argument(format!(
                "dt {dt} s is beyond RK4's stable step for this arm's joint damping, {bound:.3e} s \
                 at q0 (stiff: large damping on joints that move little inertia); use --dt \
                 {:.1e} or smaller",
                bound * 0.9
            )));
        }
        Ok(Simulation {
            model,
            policy,
            state: State {
                q: q0.to_vec(),
                qd: qd0.to_vec(),
            },
            dt,
            duration,
            steps,
            done: 0,
            failed: false,
        })
    }

    /// Number of integration steps; the simulation yields one more sample than this.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The policy's torque at a sample (what the arm's motors apply there).
    pub fn torque(&self, sample: &Sample) -> Result<DVector<f64>> {
        self.policy
            .torque(self.model, sample.t, &sample.state.q, &sample.state.qd)
    }

    /// Time of sample k: k·dt, and exactly the duration for the last.
    fn time(&self, k: usize) -> f64 {
        if k == self.steps {
            self.duration
        } else {
            k as f64 * self.dt
        }
    }
}

impl Iterator for Simulation<'_> {
    type Item = Result<Sample>;

    fn next(&mut self) -> Option<Result<Sample>> {
        if self.failed || self.done > self.steps {
            return None;
        }
        if self.done > 0 {
            let (t0, t1) = (self.time(self.done - 1), self.time(self.done));
            let h = if self.done == self.steps {
                t1 - t0
            } else {
                self.dt
            };
            let (model, policy) = (self.model, &self.policy);
            self.state = rk4_step_at(&self.state, t0, h, |t, q, qd| {
                policy.acceleration(model, t, q, qd)
            });
            let finite = self
                .state
                .q
                .iter()
                .chain(&self.state.qd)
                .all(|x| x.is_finite());
            if !finite {
                self.failed = true;
                return Some(Err(Error::Simulation(format!(
                    "the simulation diverged between t = {t0} s and {t1} s (the state is no \
                     longer finite); try a smaller dt"
                ))));
            }
        }
        let sample = Sample {
            t: self.time(self.done),
            state: self.state.clone(),
        };
        self.done += 1;
        Some(Ok(sample))
    }
}

/// Simulates the arm from (`q0`, `qd0`) (rad, rad/s) under `policy` for `duration` s with RK4
/// steps of `dt` s, and returns every sample; see [`Simulation::new`] for what is checked.
pub fn simulate(
    model: &Model,
    q0: &[f64],
    qd0: &[f64],
    policy: Policy,
    duration: f64,
    dt: f64,
) -> Result<Trajectory> {
    let samples = Simulation::new(model, q0, qd0, policy, duration, dt)?.collect::<Result<_>>()?;
    Ok(Trajectory { samples })
}

#[cfg(test)]
mod tests {
    use super::motion::DesiredMotion;
    use super::*;
    use crate::testing::preset;

    fn paper_q0() -> Vec<f64> {
        let (q2, q4) = (90f64, 130f64);
        [-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4]
            .map(f64::to_radians)
            .to_vec()
    }

    #[test]
    fn steps_cover_the_duration() {
        assert_eq!(step_count(0.2, 1e-3).unwrap(), 200);
        assert_eq!(step_count(0.3, 0.1).unwrap(), 3);
        assert_eq!(step_count(0.25, 0.1).unwrap(), 3);
        assert_eq!(step_count(0.0, 0.1).unwrap(), 0);
        assert!(step_count(1e3, 1e-5).is_err());
        // without friction (a step of 0.1 s is beyond RK4's bound for the paper arm's friction)
        let mut robot = preset("paper");
        for j in &mut robot.joints {
            j.damping = 0.0;
        }
        let t = simulate(&robot, &paper_q0(), &[0.0; 4], Policy::Free, 0.25, 0.1).unwrap();
        let times: Vec<f64> = t.samples.iter().map(|s| s.t).collect();
        assert_eq!(times, [0.0, 0.1, 0.2, 0.25]);
        let t = simulate(&robot, &paper_q0(), &[0.0; 4], Policy::Free, 0.0, 0.1).unwrap();
        assert_eq!(t.samples.len(), 1);
    }

    #[test]
    fn hold_stays_and_free_falls() {
        let robot = preset("paper");
        let q0 = paper_q0();
        let hold = simulate(&robot, &q0, &[0.0; 4], Policy::Hold, 0.1, 1e-3).unwrap();
        let last = &hold.samples.last().unwrap().state;
        for i in 0..4 {
            assert!((last.q[i] - q0[i]).abs() < 1e-12 && last.qd[i].abs() < 1e-10);
        }
        let free = simulate(&robot, &q0, &[0.0; 4], Policy::Free, 0.1, 1e-3).unwrap();
        let last = &free.samples.last().unwrap().state;
        assert!((0..4).any(|i| (last.q[i] - q0[i]).abs() > 1e-3));
    }

    #[test]
    fn drm_push_keeps_the_hand_and_raises_link_2() {
        let robot = preset("paper");
        let q0 = paper_q0();
        let policy = Policy::DrmPush {
            link: 2,
            dir: Vector3::z(),
            hand_acc: DVector::zeros(3),
        };
        let traj = simulate(&robot, &q0, &[0.0; 4], policy, 0.1, 1e-3).unwrap();
        let start = Frames::new(&robot, &q0);
        let end = Frames::new(&robot, &traj.samples.last().unwrap().state.q);
        assert!((end.point(&robot, 4) - start.point(&robot, 4)).norm() < 1e-8);
        assert!(end.point(&robot, 2).z - start.point(&robot, 2).z > 1e-4);
    }

    #[test]
    fn invalid_inputs_are_refused() {
        let robot = preset("paper");
        let q0 = paper_q0();
        let z = Vector3::z();
        let push = |link, dir| Policy::DrmPush {
            link,
            dir,
            hand_acc: DVector::zeros(3),
        };
        // q0, qd0, policy, duration, dt, what the error says
        type Case<'a> = (&'a [f64], &'a [f64], Policy, f64, f64, &'a str);
        let cases: [Case; 8] = [
            (
                &q0[..3],
                &[0.0; 4],
                Policy::Free,
                1.0,
                1e-3,
                "q0 has 3 values",
            ),
            (&q0, &[0.0; 5], Policy::Free, 1.0, 1e-3, "qd0 has 5 values"),
            (&q0, &[0.0; 4], Policy::Free, 1.0, 0.0, "dt must be"),
            (&q0, &[0.0; 4], Policy::Free, -1.0, 1e-3, "duration must be"),
            (&q0, &[0.0; 4], Policy::Free, 1e9, 1e-3, "at most 10000000"),
            (
                &q0,
                &[0.0; 4],
                push(0, z),
                1.0,
                1e-3,
                "link 0 is out of range",
            ),
            (
                &q0,
                &[0.0; 4],
                push(4, z),
                1.0,
                1e-3,
                "link 4 is out of range",
            ),
            (&q0, &[0.0; 4], push(2, Vector3::zeros()), 1.0, 1e-3, "dir"),
        ];
        for (q, qd, policy, duration, dt, expected) in cases {
            let e = Simulation::new(&robot, q, qd, policy, duration, dt)
                .err()
                .unwrap()
                .to_string();
            assert!(e.contains(expected), "{e}");
        }
    }

    #[test]
    fn a_step_beyond_rk4s_bound_for_the_damping_is_refused_with_the_bound() {
        let robot = preset("paper");
        let bound = stable_step(&robot, &paper_q0()).unwrap();
        let e = Simulation::new(
            &robot,
            &paper_q0(),
            &[0.0; 4],
            Policy::Free,
            1.0,
            bound * 1.1,
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains(&format!("{bound:.3e} s")), "{e}");
        // at the bound's 0.9 the free fall stays finite and decays as it should
        assert!(
            simulate(
                &robot,
                &paper_q0(),
                &[0.0; 4],
                Policy::Free,
                1.0,
                bound * 0.9
            )
            .is_ok()
        );
        // and a step 30 % beyond it does diverge (integrated here without the check): the bound
        // is not a guess
        let mut state = State {
            q: paper_q0(),
            qd: vec![0.1; 4],
        };
        for _ in 0..400 {
            state = algorithm::rk4_step(&state, bound * 1.3, |q, qd| {
                Policy::Hold.acceleration(&robot, 0.0, q, qd)
            });
        }
        assert!(
            state.qd.iter().any(|v| v.is_nan() || v.abs() >= 1e3),
            "{:?}",
            state.qd
        );
    }

    #[test]
    fn each_rk4_stage_is_told_its_time() {
        // q̈ = cos t from rest at t0: q(t) = cos t0 − cos t − (t − t0) sin t0, integrated to
        // RK4's order (here 6·10⁻⁹) only if the stages see t, t + h/2, t + h/2, t + h (every
        // stage at t would be 10⁻² off)
        let (t0, h) = (0.4, 0.05);
        let mut state = State {
            q: vec![0.0],
            qd: vec![0.0],
        };
        for k in 0..20 {
            state = rk4_step_at(&state, t0 + k as f64 * h, h, |t, _, _| {
                DVector::from_element(1, t.cos())
            });
        }
        let t = t0 + 20.0 * h;
        let exact = t0.cos() - t.cos() - (t - t0) * t0.sin();
        assert!((state.q[0] - exact).abs() < 1e-7, "{} {exact}", state.q[0]);
        assert!((state.qd[0] - (t.sin() - t0.sin())).abs() < 1e-7);
    }

    #[test]
    fn track_control_removes_an_initial_error_at_the_gains_rate() {
        // a desired motion at rest: the error obeys ë + K_d ė + K_p e = 0 (critically damped)
        let robot = preset("paper");
        let q0 = paper_q0();
        let motion = DesiredMotion::new(0.0, 0.1, vec![q0.clone(); 3]).unwrap();
        let tracking = Tracking::new(motion);
        let mut start = q0.clone();
        start[2] += 0.01;
        let policy = Policy::Track(Box::new(tracking.clone()));
        let traj = simulate(&robot, &start, &[0.0; 4], policy, 0.2, 1e-3).unwrap();
        let w = Tracking::OMEGA;
        for s in &traj.samples {
            let want = 0.01 * (1.0 + w * s.t) * (-w * s.t).exp();
            assert!((s.state.q[2] - q0[2] - want).abs() < 1e-7, "t = {}", s.t);
            assert!((s.state.q[0] - q0[0]).abs() < 1e-7);
        }
        // a step beyond RK4's bound for the gains is refused, with it
        let e = Simulation::new(
            &robot,
            &q0,
            &[0.0; 4],
            Policy::Track(Box::new(tracking)),
            1.0,
            0.2,
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("stable step for the gains"), "{e}");
    }

    #[test]
    fn divergence_is_an_error_not_a_panic() {
        let robot = preset("paper");
        let e = simulate(&robot, &paper_q0(), &[1e200; 4], Policy::Free, 0.1, 1e-2).unwrap_err();
        assert!(e.to_string().contains("diverged"), "{e}");
    }
}
