//! The selection shared by `map`, `check` and `bench`: robot, slice, indices, backend.

use super::RobotArgs;
use anyhow::Context;
use drmap::engine::cpu::CpuBackend;
use drmap::engine::fallback::Fallback;
use drmap::engine::reference::ReferenceBackend;
use drmap::engine::{Backend, Job, Kind, Precision, Quantity};
use drmap::indices::{IndexOptions, RankRule};
use drmap::slice::{Axis, Slice};
use std::path::Path;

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
    /// A swept joint, `qK=from:to:steps` in degrees (metres for a prismatic joint; linspace,
    /// both ends); a URDF arm's joints may also be named (`panda_joint4=-170:-10:161`). 1 to 3
    /// axes. With --slice, replaces that slice's axis of the same joint (e.g. to change the
    /// resolution).
    #[arg(long = "axis", value_name = "qK=FROM:TO:STEPS")]
    pub axes: Vec<String>,
    /// A joint fixed or set to a linear expression of the axes, degrees: `q1=-q2/2`, `q3=30`,
    /// `panda_joint6=90`, `q1=-panda_joint2/2`. Joints neither swept nor set are 0°.
    #[arg(long = "set", value_name = "qK=EXPR", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Indices to compute, comma-separated: drmm, rmm, drmsi, manip, dynmanip, reach.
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
    /// Direction u of reach_j(u): X,Y,Z (or Y,Z for a planar arm), normalised [default: z].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub reach_dir: Option<String>,
    /// Compute cells outside the URDF joint limits too (default: NaN there).
    #[arg(long)]
    pub ignore_limits: bool,
}

impl JobArgs {
    /// Builds and checks the job.
    pub fn job(&self) -> anyhow::Result<Job> {
        let model = self.robot.load()?;
        let n = model.n();
        let names = model.joint_names();
        let slice = match &self.slice {
            Some(name) => {
                // A built-in name first (a folder called `paper` must not shadow it), else a file.
                let mut slice = if drmap::slice::NAMED.contains(&name.as_str()) {
                    Slice::named(name, n)?
                } else if Path::new(name).exists() || name.ends_with(".toml") {
                    Slice::load_named(Path::new(name), &names)?
                } else {
                    Slice::named(name, n)?
                };
                for a in &self.axes {
                    slice = slice.with_axis(Axis::parse_named(a, &names)?)?;
                }
                if !self.set.is_empty() {
                    anyhow::bail!(
                        "--set cannot change a --slice; give the whole slice with --axis and --set"
                    );
                }
                slice
            }
            None => {
                if self.axes.is_empty() {
                    anyhow::bail!(
                        "no slice: give --slice NAME|FILE or at least one --axis qK=from:to:steps"
                    );
                }
                Slice::parse_named(&names, &self.axes, &self.set)?
            }
        };
        let kinds = self
            .index
            .iter()
            .map(|k| Kind::parse(k.trim()))
            .collect::<drmap::Result<Vec<_>>>()?;
        let quantities = Quantity::select(model.ranks(), &kinds, &self.link)?;
        if !(self.scale.is_finite() && self.scale > 0.0) {
            anyhow::bail!("--scale {}: expected a positive number", self.scale);
        }
        if let Some(w) = &self.weights
            && w.iter().any(|x| !x.is_finite())
        {
            anyhow::bail!("--weights: expected finite numbers, got {w:?}");
        }
        let opts = IndexOptions {
            rank: match self.rank {
                RankChoice::Generic => RankRule::Generic,
                RankChoice::Numerical => RankRule::Numerical { tol: 1e-9 },
            },
            scale: self.scale,
            weights: self.weights.clone(),
        };
        let reach_dir = match &self.reach_dir {
            Some(text) => super::eval::parse_dir(text, &model).context("--reach-dir")?,
            None => nalgebra::Vector3::z(),
        };
        Ok(Job::builder(model, slice)
            .quantities(quantities)
            .options(opts)
            .reach_dir(reach_dir.into())
            .ignore_limits(self.ignore_limits)
            .build()?)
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
    /// Opens the backend for `job`; `note` receives messages such as why `auto` fell back to
    /// the CPU. Planar and spatial arms alike: each backend runs the planar or the spatial closed form.
    pub fn open(
        &self,
        _job: &Job,
        note: &mut dyn FnMut(String),
    ) -> anyhow::Result<Box<dyn Backend>> {
        self.open_planar(note)
    }

    /// Opens the backend for planar arms.
    pub fn open_planar(&self, note: &mut dyn FnMut(String)) -> anyhow::Result<Box<dyn Backend>> {
        let precision = Precision::from(self.precision);
        match self.backend {
            BackendChoice::Reference => Ok(Box::new(ReferenceBackend)),
            BackendChoice::Cpu => Ok(Box::new(CpuBackend { precision })),
            BackendChoice::Gpu => {
                super::gpu::open(self.adapter.as_deref(), precision).context("--backend gpu")
            }
            BackendChoice::Auto => {
                match super::gpu::open_hardware(self.adapter.as_deref(), precision) {
                    // A GPU lost mid-map leaves the rest of the tiles to the CPU fast path.
                    Ok(b) => Ok(Box::new(Fallback::new(
                        b,
                        Box::new(CpuBackend { precision }),
                    ))),
                    Err(e) => {
                        note(format!("no GPU backend ({e:#}); using the CPU fast path"));
                        Ok(Box::new(CpuBackend { precision }))
                    }
                }
            }
        }
    }
}
