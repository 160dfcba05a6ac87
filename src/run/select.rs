//! What a run computes, as the command line and the Python module both describe it: the arm (a
//! preset, a planar TOML file or a URDF file, and how to cut a URDF's chain), the map's slice and
//! indices ([`JobSpec`]), and the backend that computes it ([`BackendSpec`]). Every check and
//! message lives here once; the command line's flags and Python's keyword arguments only fill
//! these in.

use crate::engine::cpu::CpuBackend;
use crate::engine::fallback::Fallback;
use crate::engine::gpu::{GpuBackend, GpuContext, GpuSelect};
use crate::engine::reference::ReferenceBackend;
use crate::engine::{Backend, Job, Kind, Precision, Quantity};
use crate::error::{Error, Result};
use crate::indices::{IndexOptions, RankRule};
use crate::load::urdf::ChainOptions;
use crate::model::planar::Robot;
use crate::model::{HandAxes, Model, Task};
use crate::slice::{Axis, Slice};
use std::path::{Path, PathBuf};

/// Where an arm's description comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmSource {
    /// A built-in arm: paper, paper-rod (planar); pa10, panda (URDF shipped with drmap).
    Preset(String),
    /// A planar arm's TOML file (docs/conventions.md#planar-toml-format).
    Toml(PathBuf),
    /// A spatial serial arm's URDF file (a xacro file is expanded first).
    Urdf(PathBuf),
    /// A spatial serial arm's MJCF file (MuJoCo's XML).
    Mjcf(PathBuf),
}

/// An arm and how to cut a URDF's chain: `--preset`/`--robot`/`--urdf` with `--tip`, `--base`,
/// `--task`, `--lock` and `--gravity`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// The description.
    pub source: ArmSource,
    /// URDF: the hand's link (required where the tree below the base branches).
    pub tip: Option<String>,
    /// URDF: the chain's base link [default: the URDF's root].
    pub base: Option<String>,
    /// URDF: `position` (3 rows) or `pose` (6) [default: position].
    pub task: Option<String>,
    /// URDF: positions of joints off the chain, degrees or metres.
    pub lock: Vec<(String, f64)>,
    /// xacro: the arguments `NAME:=VALUE` a xacro file given as URDF is expanded with.
    pub xacro_args: Vec<(String, String)>,
    /// Gravity's magnitude along the base's −z, m/s² [default: the arm's, 9.81].
    pub gravity: Option<f64>,
}

impl ArmSpec {
    /// The arm of `source` with every option at its default.
    pub fn new(source: ArmSource) -> ArmSpec {
        ArmSpec {
            source,
            tip: None,
            base: None,
            task: None,
            lock: Vec::new(),
            xacro_args: Vec::new(),
            gravity: None,
        }
    }

    /// Loads the arm as the one chain model.
    pub fn load(&self) -> Result<Model> {
        if let Some(g) = self.gravity
            && !(g.is_finite() && g >= 0.0)
        {
            return Err(Error::Argument(format!(
                "--gravity {g}: expected a finite magnitude ≥ 0 (m/s², along −z)"
            )));
        }
        let opts = self.chain_options()?;
        let spatial_flags = self.tip.is_some()
            || self.base.is_some()
            || self.task.is_some()
            || !self.lock.is_empty();
        if !self.xacro_args.is_empty() && !matches!(self.source, ArmSource::Urdf(_)) {
            return Err(Error::Argument(
                "--xacro-arg applies to a xacro file given to --urdf".into(),
            ));
        }
        let planar = |mut robot: Robot| -> Result<Model> {
            if spatial_flags {
                return Err(Error::Argument(format!(
                    "--tip, --base, --task and --lock apply to URDF arms (and MJCF ones); '{}' is a planar arm",
                    robot.name
                )));
            }
            if let Some(g) = self.gravity {
                robot.gravity = g;
            }
            robot.model()
        };
        match &self.source {
            ArmSource::Preset(name) => match Robot::preset(name) {
                Ok(robot) => planar(robot),
                Err(_) => Model::preset(name, &opts),
            },
            ArmSource::Toml(path) => planar(Robot::load(path)?),
            ArmSource::Urdf(path) => crate::load::xacro::load(path, &self.xacro_args, &opts),
            ArmSource::Mjcf(path) => crate::load::mjcf::load(path, &opts),
        }
    }

    /// The URDF chain options.
    fn chain_options(&self) -> Result<ChainOptions> {
        Ok(ChainOptions {
            base: self.base.clone(),
            tip: self.tip.clone(),
            task: match &self.task {
                Some(t) => Task::parse(t)?,
                None => Task::Position,
            },
            lock: self.lock.clone(),
            gravity: self.gravity.unwrap_or(9.81),
        })
    }
}

/// Parses one `--lock NAME=VALUE` (degrees or metres).
pub fn parse_lock(text: &str) -> Result<(String, f64)> {
    let (name, value) = text.split_once('=').ok_or_else(|| {
        Error::Argument(format!(
            "--lock '{text}': expected NAME=VALUE (degrees or metres)"
        ))
    })?;
    let value: f64 = value.trim().parse().map_err(|_| {
        Error::Argument(format!(
            "--lock '{text}': '{}' is not a number",
            value.trim()
        ))
    })?;
    Ok((name.trim().to_string(), value))
}

/// A map's slice, indices and options, as given (`--slice`, `--axis`, `--set`, `--index`,
/// `--link`, `--scale`, `--weights`, `--rank`, `--reach-dir`, `--ignore-limits`).
#[derive(Debug, Clone, PartialEq)]
pub struct JobSpec {
    /// A named slice (`paper`) or a slice file (TOML).
    pub slice: Option<String>,
    /// Swept joints, `qK=from:to:steps` (degrees); with `slice`, each replaces that slice's axis
    /// of the same joint.
    pub axes: Vec<String>,
    /// Joints fixed or set to a linear expression of the axes, `qK=EXPR` (degrees).
    pub set: Vec<String>,
    /// Index names: drmm, rmm, drmsi, manip, dynmanip, reach.
    pub index: Vec<String>,
    /// Links (1-based); empty: every link each index exists for.
    pub links: Vec<usize>,
    /// DRMSI singular-value scale s.
    pub scale: f64,
    /// DRMSI weights a₁,…,aₙ₋₁ [default: all 1].
    pub weights: Option<Vec<f64>>,
    /// Rank rule of the reconfiguration products.
    pub rank: RankRule,
    /// Which rows of a pose task's Jacobian the hand's own indices take.
    pub hand_axes: HandAxes,
    /// Direction u of reach_j(u): `X,Y,Z` (or `Y,Z` for a planar arm) [default: z].
    pub reach_dir: Option<String>,
    /// Compute cells outside the URDF joint limits too (default: NaN there).
    pub ignore_limits: bool,
}

impl Default for JobSpec {
    fn default() -> JobSpec {
        JobSpec {
            slice: None,
            axes: Vec::new(),
            set: Vec::new(),
            index: vec!["drmm".into()],
            links: Vec::new(),
            scale: 1.0,
            weights: None,
            rank: RankRule::Generic,
            hand_axes: HandAxes::All,
            reach_dir: None,
            ignore_limits: false,
        }
    }
}

impl JobSpec {
    /// The slice of an arm whose joints are `names` (q1 first): axes, settings and expressions
    /// name a joint by its own name or as `qK`.
    pub fn slice(&self, names: &[String]) -> Result<Slice> {
        let n = names.len();
        match &self.slice {
            Some(name) => {
                // A built-in name first (a folder called `paper` must not shadow it), else a file.
                let mut slice = if crate::slice::NAMED.contains(&name.as_str()) {
                    Slice::named(name, n)?
                } else if Path::new(name).exists() || name.ends_with(".toml") {
                    Slice::load_named(Path::new(name), names)?
                } else {
                    Slice::named(name, n)?
                };
                for a in &self.axes {
                    slice = slice.with_axis(Axis::parse_named(a, names)?)?;
                }
                if !self.set.is_empty() {
                    return Err(Error::Argument(
                        "--set cannot change a --slice; give the whole slice with --axis and --set"
                            .into(),
                    ));
                }
                Ok(slice)
            }
            None => {
                if self.axes.is_empty() {
                    return Err(Error::Argument(
                        "no slice: give --slice NAME|FILE or at least one --axis qK=from:to:steps"
                            .into(),
                    ));
                }
                Slice::parse_named(names, &self.axes, &self.set)
            }
        }
    }

    /// Builds and checks the job of `model`.
    pub fn job(&self, model: Model) -> Result<Job> {
        let slice = self.slice(&model.joint_names())?;
        let kinds = self
            .index
            .iter()
            .map(|k| Kind::parse(k.trim()))
            .collect::<Result<Vec<_>>>()?;
        let quantities = Quantity::select(model.ranks(), &kinds, &self.links)?;
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(Error::Argument(format!(
                "--scale {}: expected a positive number",
                self.scale
            )));
        }
        if let Some(w) = &self.weights
            && w.iter().any(|x| !x.is_finite())
        {
            return Err(Error::Argument(format!(
                "--weights: expected finite numbers, got {w:?}"
            )));
        }
        let opts = IndexOptions {
            rank: self.rank,
            scale: self.scale,
            weights: self.weights.clone(),
            hand_axes: self.hand_axes,
        };
        let reach_dir = match &self.reach_dir {
            Some(text) => crate::run::eval::parse_dir(text, &model)
                .map_err(|e| Error::Argument(format!("--reach-dir: {e}")))?,
            None => nalgebra::Vector3::z(),
        };
        Job::builder(model, slice)
            .quantities(quantities)
            .options(opts)
            .reach_dir(reach_dir.into())
            .ignore_limits(self.ignore_limits)
            .build()
    }
}

/// Which backend computes a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

impl BackendChoice {
    /// The names, in the order of the variants.
    pub const NAMES: [&'static str; 4] = ["auto", "gpu", "cpu", "reference"];

    /// Parses `auto`, `gpu`, `cpu` or `reference`.
    pub fn parse(name: &str) -> Result<BackendChoice> {
        match name {
            "auto" => Ok(BackendChoice::Auto),
            "gpu" => Ok(BackendChoice::Gpu),
            "cpu" => Ok(BackendChoice::Cpu),
            "reference" => Ok(BackendChoice::Reference),
            other => Err(Error::Argument(format!(
                "backend '{other}': expected one of {}",
                Self::NAMES.join(", ")
            ))),
        }
    }
}

/// Backend, precision and adapter (`--backend`, `--precision`, `--adapter`).
#[derive(Debug, Clone, PartialEq)]
pub struct BackendSpec {
    /// Which backend computes.
    pub choice: BackendChoice,
    /// Precision of gpu and cpu (the reference is f64).
    pub precision: Precision,
    /// GPU adapter whose name contains this text (default: the first high-performance one).
    pub adapter: Option<String>,
}

impl BackendSpec {
    /// Opens the backend for `job`; `note` receives messages such as why `auto` fell back to
    /// the CPU. Planar and spatial arms alike: each backend runs the planar or the spatial
    /// closed form. What a closed form does not compute (the numerical rank rule, the hand's
    /// minsv of a pose task's six rows) is refused here, before anything is computed or said.
    pub fn open(&self, job: &Job, note: &mut dyn FnMut(String)) -> Result<Box<dyn Backend>> {
        if self.choice != BackendChoice::Reference && job.planar.is_none() {
            crate::engine::cpu::spatial::ChainParams::<f64>::new(job)?;
        }
        self.open_planar(note)
    }

    /// Opens the backend for planar arms.
    pub fn open_planar(&self, note: &mut dyn FnMut(String)) -> Result<Box<dyn Backend>> {
        let precision = self.precision;
        match self.choice {
            BackendChoice::Reference => Ok(Box::new(ReferenceBackend)),
            BackendChoice::Cpu => Ok(Box::new(CpuBackend { precision })),
            BackendChoice::Gpu => open_gpu(self.adapter.as_deref(), precision),
            BackendChoice::Auto => match open_hardware_gpu(self.adapter.as_deref(), precision) {
                // A GPU lost mid-map leaves the rest of the tiles to the CPU fast path.
                Ok(b) => Ok(Box::new(Fallback::new(
                    b,
                    Box::new(CpuBackend { precision }),
                ))),
                Err(e) => {
                    note(format!("no GPU backend ({e}); using the CPU fast path"));
                    Ok(Box::new(CpuBackend { precision }))
                }
            },
        }
    }
}

/// The adapter whose name contains `adapter` (the preferred one if None; `WGPU_ADAPTER_NAME`
/// and `WGPU_BACKEND` narrow the choice too), with SHADER_F64 when f64 is asked for.
fn gpu_context(adapter: Option<&str>, precision: Precision) -> Result<GpuContext> {
    GpuContext::new(&GpuSelect {
        name: adapter.map(str::to_string),
        shader_f64: precision == Precision::F64,
        ..GpuSelect::default()
    })
}

/// The GPU backend (`--backend gpu`): any adapter, software ones included.
pub fn open_gpu(adapter: Option<&str>, precision: Precision) -> Result<Box<dyn Backend>> {
    let ctx = gpu_context(adapter, precision)?;
    Ok(Box::new(GpuBackend::new(&ctx, precision)?))
}

/// The GPU backend for `--backend auto`: a software adapter (lavapipe, llvmpipe, WARP — a CPU
/// posing as a GPU) is refused unless named with `--adapter`: on the same cores the CPU fast path
/// is at least as fast and compiles nothing first.
pub fn open_hardware_gpu(adapter: Option<&str>, precision: Precision) -> Result<Box<dyn Backend>> {
    let ctx = gpu_context(adapter, precision)?;
    if adapter.is_none() && ctx.info.device_type == wgpu::DeviceType::Cpu {
        return Err(Error::NoAdapter(format!(
            "only a software adapter, {}, which runs on the CPU's cores like the CPU fast path; \
             --backend gpu uses it",
            ctx.info.name
        )));
    }
    Ok(Box::new(GpuBackend::new(&ctx, precision)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arms_load_from_each_source_and_refuse_misplaced_options() {
        let paper = ArmSpec::new(ArmSource::Preset("paper".into()))
            .load()
            .unwrap();
        assert!(paper.is_planar() && paper.n() == 4);
        let panda = ArmSpec {
            task: Some("pose".into()),
            ..ArmSpec::new(ArmSource::Preset("panda".into()))
        }
        .load()
        .unwrap();
        assert_eq!((panda.n(), panda.task), (7, Task::Pose));
        let e = ArmSpec {
            tip: Some("hand".into()),
            ..ArmSpec::new(ArmSource::Preset("paper".into()))
        }
        .load()
        .unwrap_err();
        assert!(e.to_string().contains("apply to URDF arms"), "{e}");
        let e = ArmSpec {
            gravity: Some(-1.0),
            ..ArmSpec::new(ArmSource::Preset("paper".into()))
        }
        .load()
        .unwrap_err();
        assert!(e.to_string().starts_with("--gravity -1"), "{e}");
        assert_eq!(
            parse_lock(" finger = 0.02").unwrap(),
            ("finger".to_string(), 0.02)
        );
        assert!(parse_lock("finger").is_err() && parse_lock("finger=x").is_err());
    }

    #[test]
    fn a_job_spec_builds_the_clis_job() {
        let model = crate::testing::preset("paper");
        let spec = JobSpec {
            axes: vec!["q2=1:179:5".into()],
            set: vec!["q1=-q2/2".into()],
            index: vec!["drmm".into(), " rmm".into()],
            links: vec![2],
            ..JobSpec::default()
        };
        let job = spec.job(model.clone()).unwrap();
        let names: Vec<String> = job.quantities.iter().map(Quantity::name).collect();
        assert_eq!(names, ["drmm_2", "rmm_2"]);
        assert_eq!(job.len(), 5);
        // the named slice, its axis replaced; but not changed by `set`
        let named = JobSpec {
            slice: Some("paper".into()),
            axes: vec!["q2=1:179:7".into()],
            ..JobSpec::default()
        };
        assert_eq!(named.job(model.clone()).unwrap().slice.dims(), [7, 179]);
        let e = JobSpec {
            set: vec!["q1=0".into()],
            ..named
        }
        .job(model.clone())
        .unwrap_err();
        assert!(
            e.to_string().contains("--set cannot change a --slice"),
            "{e}"
        );
        assert!(JobSpec::default().job(model).is_err(), "no slice");
    }

    #[test]
    fn backend_names_parse_and_the_reference_opens_for_any_arm() {
        for (k, name) in BackendChoice::NAMES.iter().enumerate() {
            let choice = BackendChoice::parse(name).unwrap();
            assert_eq!(BackendChoice::NAMES[choice as usize], *name, "{k}");
        }
        assert!(BackendChoice::parse("tpu").is_err());
        let panda = crate::testing::preset("panda");
        let job = JobSpec {
            axes: vec!["q2=0:10:2".into()],
            ..JobSpec::default()
        }
        .job(panda)
        .unwrap();
        let spec = BackendSpec {
            choice: BackendChoice::Reference,
            precision: Precision::F32,
            adapter: None,
        };
        let backend = spec.open(&job, &mut |_| {}).unwrap();
        assert_eq!(backend.info().backend, "reference");
    }
}
