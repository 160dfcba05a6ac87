//! `drmap bench`'s measuring ([`measure`]): every backend asked for, warmed up, then timed on
//! every shape, computing alone and as `drmap map` makes the map; the fits of time against size
//! and the figures the table compares the rates with ([`Report`]).

use super::count::operations_per_configuration;
use super::machine::{fma_peak_f32, linear_fit, peak_rss, reset_peak_rss};
use super::shapes::{SpatialShape, cube_job, paper_job};
use crate::engine::cpu::CpuBackend;
use crate::engine::gpu::{Bandwidth, GpuContext, GpuSelect};
use crate::engine::reference::ReferenceBackend;
use crate::engine::{collect, tiles};
use crate::error::{Error, Result};
use crate::run::map::run_map;
use crate::run::select::open_gpu;
use crate::run::{Backend, BackendInfo, Job, Precision};
use std::path::PathBuf;
use std::time::Instant;

/// What to measure (the flags of `drmap bench`).
#[derive(Debug, Clone, PartialEq)]
pub struct BenchOptions {
    /// Backends to measure, by name (gpu, cpu, reference); empty: all that exist here.
    pub backends: Vec<String>,
    /// Precisions of gpu and cpu.
    pub precisions: Vec<Precision>,
    /// What every backend is measured on.
    pub shapes: Shapes,
    /// The reference runs only planar maps of at most this many configurations.
    pub reference_max: u64,
    /// The reference measures each spatial shape on a sub-grid of about this many
    /// configurations.
    pub reference_spatial: u64,
    /// GPU adapter whose name contains this text.
    pub adapter: Option<String>,
    /// Where the maps are written while measuring (removed afterwards).
    pub scratch: PathBuf,
}

/// The shapes measured, in order: the paper maps, the 3-axis slice, the spatial shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct Shapes {
    /// Map sizes (samples per axis of the paper slice).
    pub sizes: Vec<usize>,
    /// Samples per axis of the 3-axis slice; 0 skips it.
    pub cube: usize,
    /// Spatial shapes by name, ARM-TASK-STEPS ([`SpatialShape::parse`]); `none` or empty names
    /// are left out.
    pub spatial: Vec<String>,
}

impl Shapes {
    /// Each shape's name, job and spatial shape (if it is one), in order, and the spatial shapes
    /// alone.
    fn jobs(&self) -> Result<(Vec<Shape>, Vec<SpatialShape>)> {
        let mut shapes: Vec<Shape> = self
            .sizes
            .iter()
            .map(|&s| Ok((format!("paper {s}²"), paper_job(s)?, None)))
            .collect::<Result<_>>()?;
        if self.cube > 0 {
            shapes.push((format!("3-axis {}³", self.cube), cube_job(self.cube)?, None));
        }
        let spatial: Vec<SpatialShape> = self
            .spatial
            .iter()
            .filter(|s| !s.is_empty() && s.as_str() != "none")
            .map(|s| SpatialShape::parse(s.trim()))
            .collect::<Result<_>>()?;
        for shape in &spatial {
            shapes.push((shape.name(), shape.job(shape.steps)?, Some(shape.clone())));
        }
        Ok((shapes, spatial))
    }
}

impl BenchOptions {
    /// Whether the backend `name` is to be measured.
    fn wants(&self, name: &str) -> bool {
        self.backends.is_empty() || self.backends.iter().any(|b| b == name)
    }
}

/// One measurement. `compute_s` is a run that hands every tile to a sink that writes nothing (a
/// GPU's time includes its readback, shown apart as well): with the map's writing in the same
/// run a GPU would compute its next tile while the last one is written, out of sight. `write_s`
/// and `total_s` are those of the same map made as `drmap map` makes it, in a second run.
/// `kernel_s` is the dispatches alone by the GPU's own clock, where it has timestamps.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    /// `gpu`, `cpu` or `reference`.
    pub backend: String,
    /// The adapter (GPU name and API) or the CPU and its threads.
    pub adapter: String,
    /// `f32` or `f64`.
    pub precision: &'static str,
    /// The shape: `paper 1024²`, `3-axis 256³`, `panda-position-1024`.
    pub slice: String,
    /// Whether the arm is spatial (a URDF preset).
    pub spatial: bool,
    /// Where the backend ran a coarser grid of the same ranges than the shape's (the reference
    /// on spatial shapes): its dimensions.
    pub sub_grid: Option<String>,
    /// Configurations computed.
    pub configurations: u64,
    /// Seconds computing, the tiles handed to a sink that writes nothing.
    pub compute_s: f64,
    /// Seconds in the kernel by the GPU's own clock, where it has timestamps.
    pub kernel_s: Option<f64>,
    /// Configurations per second in the kernel alone.
    pub kernel_rate: Option<f64>,
    /// Seconds copying results back from the GPU.
    pub readback_s: Option<f64>,
    /// Seconds writing, in the map run.
    pub write_s: f64,
    /// The whole map run, computing and writing overlapped (`map`'s wall time).
    pub total_s: f64,
    /// total_s / max(compute_s, write_s): 1 where writing hides entirely behind computing (or
    /// the reverse), 2 where they ran one after the other.
    pub overlap: f64,
    /// Configurations per second computing.
    pub rate: f64,
    /// The same per rayon thread.
    pub rate_per_thread: f64,
    /// Peak resident memory of the map run, MiB (Linux).
    pub peak_rss_mib: Option<f64>,
    /// rayon's threads.
    pub threads: usize,
    /// The CPU twin's arithmetic per configuration of this shape (counted, one FMA as two).
    pub operations: f64,
}

impl Row {
    /// The slice column: the shape, and the sub-grid the backend ran where it ran one.
    pub fn slice_column(&self) -> String {
        match &self.sub_grid {
            Some(g) => format!("{} ({g})", self.slice),
            None => self.slice.clone(),
        }
    }
}

/// A backend's warm-up: the compiles and first dispatches of one small map of each shape.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmUp {
    /// `gpu`, `cpu` or `reference`.
    pub backend: String,
    /// `f32` or `f64`.
    pub precision: &'static str,
    /// Seconds it took.
    pub seconds: f64,
}

/// A backend's compute time on the paper maps fitted as a line of the configurations.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// `gpu`, `cpu` or `reference`.
    pub backend: String,
    /// `f32` or `f64`.
    pub precision: &'static str,
    /// Seconds at no configurations.
    pub intercept_s: f64,
    /// Seconds per configuration.
    pub slope_s: f64,
    /// The fit's coefficient of determination.
    pub r2: f64,
}

/// Everything `drmap bench` measured.
#[derive(Debug, Clone)]
pub struct Report {
    /// rayon's threads.
    pub threads: usize,
    /// The measured peak of f32 FMAs per second, all threads.
    pub fma: f64,
    /// The CPU twin's operations per configuration of the paper arm's DRMMs.
    pub operations: f64,
    /// The GPU's copy bandwidths, with its adapter's name, where a GPU was measured.
    pub bandwidth: Option<(String, Bandwidth)>,
    /// Each backend's warm-up, in the order measured.
    pub warm_up: Vec<WarmUp>,
    /// Every measurement, backend by backend, shape by shape.
    pub rows: Vec<Row>,
    /// The spatial shapes measured.
    pub spatial: Vec<SpatialShape>,
    /// The fits of the backends with at least three paper maps.
    pub fits: Vec<Fit>,
}

impl Report {
    /// The operations per configuration of each slice measured, once each, in the order of the
    /// rows.
    pub fn operations_by_slice(&self) -> Vec<(&str, f64)> {
        let mut counted: Vec<(&str, f64)> = Vec::new();
        for r in &self.rows {
            if !counted.iter().any(|(slice, _)| *slice == r.slice) {
                counted.push((&r.slice, r.operations));
            }
        }
        counted
    }

    /// A row's rate as a share of its backend's limit, in per cent: the CPU's arithmetic (the
    /// operations at twice the FMA peak), a GPU's readback of the results; `None` for others.
    pub fn of_peak(&self, r: &Row) -> Option<f64> {
        let bytes_per_config = 3.0 * if r.precision == "f64" { 8.0 } else { 4.0 };
        match (r.backend.as_str(), &self.bandwidth) {
            ("cpu", _) => Some(100.0 * r.rate * r.operations / (2.0 * self.fma)),
            ("gpu", Some((_, bw))) => Some(100.0 * r.rate * bytes_per_config / bw.readback),
            _ => None,
        }
    }

    /// The longest a whole spatial map would take, s, at the rate measured on its sub-grid (0
    /// where none ran on a sub-grid).
    pub fn whole_spatial_s(&self) -> f64 {
        self.rows
            .iter()
            .filter(|r| r.sub_grid.is_some())
            .filter_map(|r| {
                let shape = self.spatial.iter().find(|s| s.name() == r.slice)?;
                Some((shape.steps * shape.steps) as f64 / r.rate)
            })
            .fold(0.0, f64::max)
    }

    /// The report as `--json` writes it.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "threads": self.threads,
            "fma_peak_f32_per_s": self.fma,
            "operations_per_configuration": self.operations,
            "gpu_bandwidth": self.bandwidth.as_ref().map(|(name, bw)| serde_json::json!({"adapter": name, "bytes_per_s": bw})),
            "warm_up": self.warm_up.iter().map(|w| serde_json::json!({"backend": w.backend, "precision": w.precision, "seconds": w.seconds})).collect::<Vec<_>>(),
            "rows": self.rows,
            "scaling": self.fits.iter().map(|f| serde_json::json!({"backend": f.backend, "precision": f.precision, "intercept_s": f.intercept_s, "slope_s": f.slope_s, "r2": f.r2})).collect::<Vec<_>>(),
        })
    }
}

/// What the measuring is doing, for progress messages.
#[derive(Debug)]
pub enum Step<'a> {
    /// Measuring the FMA peak of this many threads.
    Peak {
        /// rayon's threads.
        threads: usize,
    },
    /// A GPU of this precision could not be opened: it is left out.
    GpuSkipped {
        /// The precision asked for.
        precision: Precision,
        /// Why.
        error: &'a Error,
    },
    /// A backend warmed up.
    WarmedUp {
        /// The backend.
        info: &'a BackendInfo,
        /// Seconds it took.
        seconds: f64,
    },
    /// A backend refused the spatial shapes: they are left out on it.
    NoSpatial {
        /// The backend.
        info: &'a BackendInfo,
        /// Its error.
        why: &'a str,
    },
    /// One measurement done.
    Measured(&'a Row),
}

/// A backend to measure, whether it is the slow reference, and why it cannot compute the
/// spatial shapes, if it cannot.
struct Measuring {
    backend: Box<dyn Backend>,
    is_reference: bool,
    no_spatial: Option<String>,
}

/// A shape to measure: its name, its job, and the spatial shape it is, if it is one.
type Shape = (String, Job, Option<SpatialShape>);

/// Measures every backend of `opts` on every shape (the module's docs say how); `progress`
/// hears of each step. The scratch folder is removed afterwards.
pub fn measure(opts: &BenchOptions, progress: &mut dyn FnMut(Step)) -> Result<Report> {
    let threads = rayon::current_num_threads();
    progress(Step::Peak { threads });
    let fma = fma_peak_f32(0.5);
    let operations = operations_per_configuration(&paper_job(16)?)?;
    let bandwidth = if opts.wants("gpu") {
        gpu_bandwidth(opts.adapter.as_deref())
    } else {
        None
    };
    let mut backends = open_backends(opts, progress);
    let (shapes, spatial) = opts.shapes.jobs()?;
    let warm_up = warm_up(&mut backends, opts, &spatial, progress)?;
    let mut rows = Vec::new();
    for m in &mut backends {
        measure_backend(m, &shapes, opts, threads, &mut rows, progress)?;
    }
    let _ = std::fs::remove_dir_all(&opts.scratch);
    let fits = fits(&backends, &rows);
    Ok(Report {
        threads,
        fma,
        operations,
        bandwidth,
        warm_up,
        rows,
        spatial,
        fits,
    })
}

/// The copy bandwidths of the GPU `adapter` names (the first one without), where one opens.
fn gpu_bandwidth(adapter: Option<&str>) -> Option<(String, Bandwidth)> {
    let select = GpuSelect {
        name: adapter.map(str::to_string),
        ..Default::default()
    };
    GpuContext::new(&select)
        .and_then(|ctx| Ok((ctx.info.name.clone(), ctx.bandwidth(256 << 20)?)))
        .ok()
}

/// The backends asked for, each precision's GPU and CPU, then the reference; a GPU that does
/// not open is left out (said).
fn open_backends(opts: &BenchOptions, progress: &mut dyn FnMut(Step)) -> Vec<Measuring> {
    let measured = |backend: Box<dyn Backend>, is_reference| Measuring {
        backend,
        is_reference,
        no_spatial: None,
    };
    let mut backends = Vec::new();
    for &precision in &opts.precisions {
        if opts.wants("gpu") {
            match open_gpu(opts.adapter.as_deref(), precision) {
                Ok(b) => backends.push(measured(b, false)),
                Err(error) => progress(Step::GpuSkipped {
                    precision,
                    error: &error,
                }),
            }
        }
        if opts.wants("cpu") {
            backends.push(measured(Box::new(CpuBackend { precision }), false));
        }
    }
    if opts.wants("reference") {
        backends.push(measured(Box::new(ReferenceBackend), true));
    }
    backends
}

/// Small maps first, unmeasured, one of each shape (the GPU compiles a pipeline per shape):
/// shader compiles and first dispatches are not throughput. Notes which backends refuse the
/// spatial shapes.
fn warm_up(
    backends: &mut [Measuring],
    opts: &BenchOptions,
    spatial: &[SpatialShape],
    progress: &mut dyn FnMut(Step),
) -> Result<Vec<WarmUp>> {
    let mut small = vec![paper_job(16)?];
    if opts.shapes.cube > 0 {
        small.push(cube_job(4)?);
    }
    let mut warm_up = Vec::new();
    for m in backends {
        let backend = m.backend.as_mut();
        let info = backend.info();
        let t = Instant::now();
        for job in &small {
            collect(backend, job)?;
        }
        for shape in spatial {
            if let Err(e) = collect(backend, &shape.job(4)?) {
                m.no_spatial = Some(e.to_string());
                break;
            }
        }
        let seconds = t.elapsed().as_secs_f64();
        progress(Step::WarmedUp {
            info: &info,
            seconds,
        });
        if let Some(why) = &m.no_spatial {
            progress(Step::NoSpatial { info: &info, why });
        }
        warm_up.push(WarmUp {
            backend: info.backend.clone(),
            precision: info.precision.name(),
            seconds,
        });
    }
    Ok(warm_up)
}

/// Every shape on one backend: the reference on a sub-grid of the spatial shapes and only on
/// planar maps of at most `opts.reference_max` configurations.
fn measure_backend(
    m: &mut Measuring,
    shapes: &[Shape],
    opts: &BenchOptions,
    threads: usize,
    rows: &mut Vec<Row>,
    progress: &mut dyn FnMut(Step),
) -> Result<()> {
    // The reference's sub-grid of the spatial shapes: the same ranges, fewer steps.
    let sub_steps = ((opts.reference_spatial.max(4) as f64).sqrt().floor() as usize).max(2);
    for (name, job, shape) in shapes {
        if shape.is_some() && m.no_spatial.is_some() {
            continue;
        }
        let coarse;
        let (job, sub_grid) = match shape {
            Some(shape) if m.is_reference && sub_steps < shape.steps => {
                coarse = shape.job(sub_steps)?;
                (&coarse, Some(format!("{sub_steps}×{sub_steps}")))
            }
            None if m.is_reference && job.len() > opts.reference_max => continue,
            _ => (job, None),
        };
        let mut row = measure_one(m.backend.as_mut(), job, opts, threads)?;
        row.slice = name.clone();
        row.spatial = shape.is_some();
        row.sub_grid = sub_grid;
        progress(Step::Measured(&row));
        rows.push(row);
    }
    Ok(())
}

/// One measurement of `job` on `backend`: computing alone, then the map as `drmap map` makes it
/// (written under the scratch folder, then removed). The row's slice is left to the caller.
fn measure_one(
    backend: &mut dyn Backend,
    job: &Job,
    opts: &BenchOptions,
    threads: usize,
) -> Result<Row> {
    let info = backend.info();
    let dir = opts
        .scratch
        .join(format!("{}-{}", info.backend, info.precision.name()));
    let tiles = tiles(job.len(), backend.tile_len(job));
    let start = Instant::now();
    backend.run(job, &tiles, &mut |_, _| crate::interrupt::check())?;
    let compute_s = start.elapsed().as_secs_f64();
    let readback_s = backend.readback_seconds();
    let kernel_s = backend.kernel_seconds();
    reset_peak_rss();
    let meta = run_map(backend, job, &dir, None, &mut |_, _| {});
    let _ = std::fs::remove_dir_all(&dir);
    let t = meta?.timings;
    let operations = operations_per_configuration(job)?;
    Ok(Row {
        backend: info.backend.clone(),
        adapter: info.adapter.clone(),
        precision: info.precision.name(),
        slice: String::new(),
        spatial: false,
        sub_grid: None,
        configurations: job.len(),
        compute_s,
        kernel_s,
        kernel_rate: kernel_s.map(|k| job.len() as f64 / k),
        readback_s,
        write_s: t.write_s,
        total_s: t.total_s,
        overlap: t.total_s / compute_s.max(t.write_s),
        rate: job.len() as f64 / compute_s,
        rate_per_thread: job.len() as f64 / compute_s / threads as f64,
        peak_rss_mib: peak_rss().map(|b| b as f64 / (1 << 20) as f64),
        threads,
        operations,
    })
}

/// Per backend with at least three paper maps: compute time against configurations, a line.
fn fits(backends: &[Measuring], rows: &[Row]) -> Vec<Fit> {
    let mut fits = Vec::new();
    for m in backends {
        let info = m.backend.info();
        let mine: Vec<&Row> = rows
            .iter()
            .filter(|r| {
                r.backend == info.backend
                    && r.precision == info.precision.name()
                    && r.slice.starts_with("paper")
            })
            .collect();
        if mine.len() >= 3 {
            let x: Vec<f64> = mine.iter().map(|r| r.configurations as f64).collect();
            let y: Vec<f64> = mine.iter().map(|r| r.compute_s).collect();
            let (a, b, r2) = linear_fit(&x, &y);
            fits.push(Fit {
                backend: info.backend.clone(),
                precision: info.precision.name(),
                intercept_s: a,
                slope_s: b,
                r2,
            });
        }
    }
    fits
}
