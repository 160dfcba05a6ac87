//! The selection shared by `map`, `check` and `bench`: robot, slice, indices, backend.

use super::RobotArgs;
use drmap::indices::RankRule;
use drmap::model::HandAxes;
use drmap::run::select::{BackendChoice as Choice, BackendSpec, JobSpec};
use drmap::run::{Backend, Job, Precision};

/// Which backend computes.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// The GPU if one is found, else the CPU fast path (saying why).
    Auto,
    /// The WGSL shader on a GPU adapter.
    Gpu,
    /// The CPU fast path (closed form, SIMD, all cores).
    Cpu,
    /// The literal f64 formulas (slow; the yardstick).
    Reference,
}

/// f32 or f64.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PrecisionChoice {
    /// 32-bit floats (default for gpu and cpu).
    F32,
    /// 64-bit floats (the reference always uses f64).
    F64,
}

impl From<PrecisionChoice> for Precision {
    fn from(p: PrecisionChoice) -> Precision {
        match p {
            PrecisionChoice::F32 => Precision::F32,
            PrecisionChoice::F64 => Precision::F64,
        }
    }
}

/// The rank rule of `drmm_j` and `rmm_j`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum RankChoice {
    /// The generic rank, min(2, j, n − j) on planar arms (docs/indices.md#rank-rule; continuous
    /// at singularities).
    Generic,
    /// The paper-literal count of singular values above 1e-9 σ₁ (reference backend only).
    Numerical,
}

/// Robot, slice and indices.
#[derive(clap::Args, Debug, Clone)]
pub struct JobArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// A named slice (`paper`) or a slice file (TOML: axes = ["q2=1:179:179", …], set = ["q1=-q2/2", …]).
    #[arg(long)]
    pub slice: Option<String>,
    /// A swept joint, `qK=from:to:steps` in degrees (linspace, both ends). With --slice, replaces
    /// that slice's axis of the same joint (e.g. to change the resolution).
    #[arg(long = "axis", value_name = "qK=FROM:TO:STEPS")]
    pub axes: Vec<String>,
    /// A joint fixed or set to a linear expression of the axes, degrees: `q1=-q2/2`, `q3=30`.
    /// Joints neither swept nor set are 0°.
    #[arg(long = "set", value_name = "qK=EXPR", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Indices to compute, comma-separated: drmm, rmm, drmsi, manip, dynmanip, reach, and beside
    /// each product its smallest singular value and inverse condition number (drmm_minsv,
    /// drmm_invcond, rmm_…, manip_…, dynmanip_…).
    #[arg(long, value_delimiter = ',', default_value = "drmm")]
    pub index: Vec<String>,
    /// Links (1-based), comma-separated; default every link each index exists for.
    #[arg(long, value_delimiter = ',')]
    pub link: Vec<usize>,
    /// DRMSI singular-value scale s (the paper uses 100).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// DRMSI weights a₁,…,aₙ₋₁ (default all 1).
    #[arg(long, value_delimiter = ',')]
    pub weights: Option<Vec<f64>>,
    /// Rank rule of the reconfiguration products.
    #[arg(long, value_enum, default_value_t = RankChoice::Generic)]
    pub rank: RankChoice,
    /// Under a pose task, which rows of the hand's Jacobian its own indices (manip, dynmanip of
    /// the hand and their minsv, invcond) take: all six, the linear three (`trans`) or the
    /// angular three (`rot`), as Robotics Toolbox's `axes=`. Not the slice's `--axis`.
    #[arg(long = "axes", value_name = "all|trans|rot", default_value = "all", value_parser = parse_hand_axes)]
    pub hand_axes: HandAxes,
    /// Direction u of reach_j(u): X,Y,Z (or Y,Z for a planar arm), normalised [default: z].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub reach_dir: Option<String>,
    /// Compute cells outside the URDF joint limits too (default: NaN there).
    #[arg(long)]
    pub ignore_limits: bool,
}

impl JobArgs {
    /// The slice, indices and options as the library describes them.
    pub fn spec(&self) -> JobSpec {
        JobSpec {
            slice: self.slice.clone(),
            axes: self.axes.clone(),
            set: self.set.clone(),
            index: self.index.clone(),
            links: self.link.clone(),
            scale: self.scale,
            weights: self.weights.clone(),
            rank: match self.rank {
                RankChoice::Generic => RankRule::Generic,
                RankChoice::Numerical => RankRule::Numerical { tol: 1e-9 },
            },
            hand_axes: self.hand_axes,
            reach_dir: self.reach_dir.clone(),
            ignore_limits: self.ignore_limits,
        }
    }

    /// Builds and checks the job.
    pub fn job(&self) -> anyhow::Result<Job> {
        let model = self.robot.load()?;
        Ok(self.spec().job(model)?)
    }
}

/// Backend, precision, adapter.
#[derive(clap::Args, Debug, Clone)]
pub struct BackendArgs {
    /// Which backend computes.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Precision of gpu and cpu (the reference is f64).
    #[arg(long, value_enum, default_value_t = PrecisionChoice::F32)]
    pub precision: PrecisionChoice,
    /// GPU adapter whose name contains this text (default: the first high-performance one).
    #[arg(long)]
    pub adapter: Option<String>,
}

impl BackendArgs {
    /// The backend as the library describes it.
    pub fn spec(&self) -> BackendSpec {
        BackendSpec {
            choice: match self.backend {
                BackendChoice::Auto => Choice::Auto,
                BackendChoice::Gpu => Choice::Gpu,
                BackendChoice::Cpu => Choice::Cpu,
                BackendChoice::Reference => Choice::Reference,
            },
            precision: self.precision.into(),
            adapter: self.adapter.clone(),
        }
    }

    /// Opens the backend for `job` ([`BackendSpec::open`]).
    pub fn open(
        &self,
        job: &Job,
        note: &mut dyn FnMut(String),
    ) -> anyhow::Result<Box<dyn Backend>> {
        self.context(self.spec().open(job, note))
    }

    /// Opens the backend for planar arms ([`BackendSpec::open_planar`]).
    pub fn open_planar(&self, note: &mut dyn FnMut(String)) -> anyhow::Result<Box<dyn Backend>> {
        self.context(self.spec().open_planar(note))
    }

    /// A failure to open `--backend gpu` names the flag.
    fn context(&self, opened: drmap::Result<Box<dyn Backend>>) -> anyhow::Result<Box<dyn Backend>> {
        match opened {
            Err(e @ (drmap::Error::NoAdapter(_) | drmap::Error::Device(_)))
                if self.backend == BackendChoice::Gpu =>
            {
                Err(anyhow::Error::new(e).context("--backend gpu"))
            }
            other => Ok(other?),
        }
    }
}

/// `--axes` as clap reads it.
pub fn parse_hand_axes(text: &str) -> Result<HandAxes, String> {
    HandAxes::parse(text).map_err(|e| e.to_string())
}
