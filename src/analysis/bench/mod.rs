//! Benchmark support: the machine's limits (a measured peak of fused multiply-adds), the
//! kernel's operation count (counted, not estimated), peak memory, a least-squares fit of
//! time against size, and the spatial shapes of `drmap bench` ([`SpatialShape`]).

use crate::engine::Job;
use crate::engine::cpu::lanes::{LANES, Pack, Scalar};
use crate::engine::cpu::planar::{Params, eval_pack};
use crate::model::planar::MAX_LINKS;
use rayon::prelude::*;
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::time::Instant;

/// Measured peak of f32 fused multiply-adds per second on all rayon threads: each thread runs
/// 16 independent chains of [`LANES`]-wide FMAs, enough to keep the vector units busy.
pub fn fma_peak_f32(seconds: f64) -> f64 {
    const CHAINS: usize = 16;
    let threads = rayon::current_num_threads();
    let per_thread: Vec<f64> = (0..threads)
        .into_par_iter()
        .map(|_| {
            let mut acc = [Pack::<f32>::splat(1.0); CHAINS];
            let a = Pack::splat(std::hint::black_box(0.999_999f32));
            let b = Pack::splat(std::hint::black_box(1e-7f32));
            let mut iterations = 0u64;
            let start = Instant::now();
            while start.elapsed().as_secs_f64() < seconds {
                for _ in 0..1_000 {
                    for _ in 0..64 {
                        for x in acc.iter_mut() {
                            *x = x.mul_add(a, b);
                        }
                    }
                    // keeps the compiler from folding the chains
                    acc = std::hint::black_box(acc);
                }
                iterations += 64_000;
            }
            std::hint::black_box(&acc);
            (iterations * (CHAINS * LANES) as u64) as f64 / start.elapsed().as_secs_f64()
        })
        .collect();
    per_thread.iter().sum()
}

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
    const EPSILON: Counted = Counted(f64::EPSILON);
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

/// Arithmetic operations the CPU twin does per configuration for `job` (trigonometry excluded:
/// it comes from tables), counted by running the kernel on [`Counted`] numbers.
pub fn operations_per_configuration(job: &Job) -> crate::error::Result<f64> {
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
    macro_rules! run {
        ($n:literal) => {{
            let c: [Pack<Counted>; $n] = std::array::from_fn(|i| cos[i]);
            let s: [Pack<Counted>; $n] = std::array::from_fn(|i| sin[i]);
            std::hint::black_box(eval_pack::<Counted, $n>(&params, &c, &s));
        }};
    }
    match params.n {
        2 => run!(2),
        3 => run!(3),
        4 => run!(4),
        5 => run!(5),
        6 => run!(6),
        7 => run!(7),
        _ => run!(8),
    }
    Ok(OPERATIONS.with(|c| c.get()) as f64 / LANES as f64)
}

/// [`operations_per_configuration`] for the spatial kernel (`engine::chain`), at the middle
/// cell of the slice.
fn chain_operations(job: &Job) -> crate::error::Result<f64> {
    use crate::engine::cpu::spatial::{ChainParams, JointValues, evaluate};
    let params = ChainParams::<Counted>::new(job)?;
    let user = job.slice.user_config(job.len() / 2);
    let zero: Pack<Counted> = Pack::splat(Counted(0.0));
    let mut q = JointValues {
        cos: [zero; crate::model::MAX_JOINTS],
        sin: [zero; crate::model::MAX_JOINTS],
        disp: [zero; crate::model::MAX_JOINTS],
    };
    for (i, joint) in job.model.joints.iter().enumerate() {
        let value = joint.from_user(user[i]);
        q.cos[i] = Pack::splat(Counted(value.cos()));
        q.sin[i] = Pack::splat(Counted(value.sin()));
        q.disp[i] = Pack::splat(Counted(value));
    }
    OPERATIONS.with(|c| c.set(0));
    std::hint::black_box(evaluate(&params, &q));
    Ok(OPERATIONS.with(|c| c.get()) as f64 / LANES as f64)
}

/// The spatial shapes `drmap bench` measures by default: both URDF presets, both tasks, 1024²
/// and 4096² (`scripts/device-bench.sh` names them too).
pub const SPATIAL_SHAPES: [&str; 8] = [
    "pa10-position-1024",
    "pa10-pose-1024",
    "panda-position-1024",
    "panda-pose-1024",
    "pa10-position-4096",
    "pa10-pose-4096",
    "panda-position-4096",
    "panda-pose-4096",
];

/// A spatial shape of `drmap bench`, named `ARM-TASK-STEPS` (`panda-position-1024`): the DRMM
/// of every link that has one over q2 × q4 (shoulder × elbow of the PA-10 and the Panda)
/// across both joints' limits, `STEPS` samples each, every other joint at the middle of its
/// range.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialShape {
    /// A spatial preset (`pa10`, `panda`).
    pub arm: String,
    /// The hand's task.
    pub task: crate::model::Task,
    /// Samples per axis.
    pub steps: usize,
}

impl SpatialShape {
    /// Parses `panda-position-1024`.
    pub fn parse(name: &str) -> crate::error::Result<SpatialShape> {
        let bad = |why: String| {
            crate::error::Error::Argument(format!(
                "spatial shape '{name}': {why} (expected ARM-TASK-STEPS, e.g. panda-position-1024; \
                 ARM a spatial preset, TASK position or pose)"
            ))
        };
        let mut parts = name.rsplitn(3, '-');
        let (Some(steps), Some(task), Some(arm)) = (parts.next(), parts.next(), parts.next())
        else {
            return Err(bad("not three parts".into()));
        };
        if crate::load::preset_urdf(arm).is_none() {
            return Err(bad(format!("'{arm}' is not a spatial preset")));
        }
        let task = crate::model::Task::parse(task).map_err(|e| bad(e.to_string()))?;
        let steps: usize = steps
            .parse()
            .ok()
            .filter(|s| (2..=1 << 16).contains(s))
            .ok_or_else(|| bad(format!("'{steps}' is not a number of steps, 2…65536")))?;
        Ok(SpatialShape {
            arm: arm.to_string(),
            task,
            steps,
        })
    }

    /// Its name, `panda-position-1024`.
    pub fn name(&self) -> String {
        let task = match self.task {
            crate::model::Task::Position => "position",
            crate::model::Task::Pose => "pose",
        };
        format!("{}-{task}-{}", self.arm, self.steps)
    }

    /// The job it measures, at `steps` samples per axis (the shape's own, or fewer for a warm-up
    /// or the slow reference).
    pub fn job(&self, steps: usize) -> crate::error::Result<Job> {
        let opts = crate::load::urdf::ChainOptions {
            task: self.task,
            ..Default::default()
        };
        let model = crate::model::Model::preset(&self.arm, &opts)?;
        let home = crate::run::pair::middle(&model);
        let slice = crate::run::pair::pair_slice(&model, [1, 3], &home, steps)?;
        let quantities =
            crate::engine::Quantity::select(model.ranks(), &[crate::engine::Kind::Drmm], &[])?;
        Job::builder(model, slice).quantities(quantities).build()
    }
}

/// Resets the peak resident set size of this process (Linux: `5` into /proc/self/clear_refs).
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Peak resident set size of this process since start or the last reset, bytes (Linux).
pub fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Least-squares line y = a + b x with its coefficient of determination: (a, b, R²).
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let b = sxy / sxx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    (my - b * mx, b, r2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{Kind, Quantity};
    use crate::slice::Slice;

    #[test]
    fn counting_sees_more_work_for_more_indices_and_links() {
        let model = crate::model::planar::Robot::preset("paper")
            .unwrap()
            .model()
            .unwrap();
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

    #[test]
    fn spatial_shapes_name_their_jobs() {
        for name in SPATIAL_SHAPES {
            let shape = SpatialShape::parse(name).unwrap();
            assert_eq!(shape.name(), name);
            let job = shape.job(8).unwrap();
            assert_eq!(job.slice.dims(), [8, 8]);
            assert_eq!(
                job.slice.axes.iter().map(|a| a.joint).collect::<Vec<_>>(),
                [1, 3]
            );
            // every link that has a DRMM, and nothing outside the limits
            assert_eq!(
                job.quantities.iter().map(|q| q.link).collect::<Vec<_>>(),
                job.model.ranks().links(Kind::Drmm)
            );
            assert!(!job.quantities.is_empty() && job.planar.is_none());
            for c in 0..job.len() {
                assert!(
                    job.model
                        .within_limits(&crate::engine::reference::config(&job, c))
                );
            }
        }
        for bad in [
            "panda-1024",
            "paper-position-64",
            "panda-grip-64",
            "panda-pose-1",
        ] {
            assert!(SpatialShape::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn fit_recovers_a_line() {
        let x = [1.0, 2.0, 4.0, 8.0];
        let y: Vec<f64> = x.iter().map(|v| 0.5 + 3.0 * v).collect();
        let (a, b, r2) = linear_fit(&x, &y);
        assert!((a - 0.5).abs() < 1e-12 && (b - 3.0).abs() < 1e-12 && (r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn peak_rss_is_read() {
        assert!(peak_rss().is_some_and(|b| b > 1 << 20));
    }
}
