//! What `drmap bench` measures: the paper arm's maps over the paper slice ([`paper_job`]) and a
//! 3-axis cube ([`cube_job`]), and the spatial shapes ([`SpatialShape`]).

use crate::error::{Error, Result};
use crate::load::preset_urdf;
use crate::load::urdf::ChainOptions;
use crate::model::planar::Robot;
use crate::model::{Model, Task};
use crate::run::pair::{middle, pair_slice};
use crate::run::{Job, Kind, Quantity};
use crate::slice::Slice;

/// The paper arm's DRMMs over the paper slice at `steps`².
pub fn paper_job(steps: usize) -> Result<Job> {
    Job::builder(Robot::preset("paper")?.model()?, Slice::paper(steps)).build()
}

/// The paper arm's DRMMs over a 3-axis cube of `steps`³.
pub fn cube_job(steps: usize) -> Result<Job> {
    let axes = [2, 3, 4].map(|k| format!("q{k}=1:179:{steps}"));
    let slice = Slice::parse(4, &axes, &["q1=-q2/2".into()])?;
    Job::builder(Robot::preset("paper")?.model()?, slice).build()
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
    pub task: Task,
    /// Samples per axis.
    pub steps: usize,
}

impl SpatialShape {
    /// Parses `panda-position-1024`.
    pub fn parse(name: &str) -> Result<SpatialShape> {
        let bad = |why: String| {
            Error::Argument(format!(
                "spatial shape '{name}': {why} (expected ARM-TASK-STEPS, e.g. panda-position-1024; \
                 ARM a spatial preset, TASK position or pose)"
            ))
        };
        let mut parts = name.rsplitn(3, '-');
        let (Some(steps), Some(task), Some(arm)) = (parts.next(), parts.next(), parts.next())
        else {
            return Err(bad("not three parts".into()));
        };
        if preset_urdf(arm).is_none() {
            return Err(bad(format!("'{arm}' is not a spatial preset")));
        }
        let task = Task::parse(task).map_err(|e| bad(e.to_string()))?;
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
            Task::Position => "position",
            Task::Pose => "pose",
        };
        format!("{}-{task}-{}", self.arm, self.steps)
    }

    /// The job it measures, at `steps` samples per axis (the shape's own, or fewer for a warm-up
    /// or the slow reference).
    pub fn job(&self, steps: usize) -> Result<Job> {
        let opts = ChainOptions {
            task: self.task,
            ..Default::default()
        };
        let model = Model::preset(&self.arm, &opts)?;
        let home = middle(&model);
        let slice = pair_slice(&model, [1, 3], &home, steps)?;
        let quantities = Quantity::select(model.ranks(), &[Kind::Drmm], &[])?;
        Job::builder(model, slice).quantities(quantities).build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
