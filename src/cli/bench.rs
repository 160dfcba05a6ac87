//! `drmap bench`: throughput of every backend over growing maps, against the machine's limits.

use super::select::PrecisionChoice;
use drmap::analysis::bench::{
    SPATIAL_SHAPES, SpatialShape, fma_peak_f32, linear_fit, operations_per_configuration, peak_rss,
    reset_peak_rss,
};
use drmap::engine::cpu::CpuBackend;
use drmap::engine::reference::ReferenceBackend;
use drmap::engine::{Backend, Job, Precision};
use drmap::model::planar::Robot;
use drmap::run::map::run_map;
use drmap::slice::Slice;
use std::path::PathBuf;

/// Arguments of `drmap bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Backends to measure, comma-separated: gpu, cpu, reference (default: all that exist here).
    #[arg(long, value_delimiter = ',')]
    pub backend: Vec<String>,
    /// Map sizes (samples per axis of the paper slice), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [256, 1024, 2048, 4096, 8192])]
    pub size: Vec<usize>,
    /// Samples per axis of the 3-axis slice (q2, q3, q4; q1 = −q2/2); 0 skips it.
    #[arg(long, default_value_t = 256)]
    pub cube: usize,
    /// Precisions of gpu and cpu, comma-separated.
    #[arg(long, value_delimiter = ',', value_enum, default_values_t = [PrecisionChoice::F32, PrecisionChoice::F64])]
    pub precision: Vec<PrecisionChoice>,
    /// Spatial shapes ARM-TASK-STEPS (the DRMM of every link over q2 × q4 of a URDF preset
    /// across their limits, the other joints mid-range), comma-separated; `none` skips them.
    #[arg(long, value_delimiter = ',', default_values_t = SPATIAL_SHAPES.map(String::from))]
    pub spatial: Vec<String>,
    /// The reference is slow: it runs only planar maps of at most this many configurations.
    #[arg(long, default_value_t = 1 << 16)]
    pub reference_max: u64,
    /// The reference is slower still on spatial arms: it measures each spatial shape on a
    /// sub-grid of the same ranges with about this many configurations (said in the table).
    #[arg(long, default_value_t = 4096)]
    pub reference_spatial: u64,
    /// GPU adapter whose name contains this text.
    #[arg(long)]
    pub adapter: Option<String>,
    /// Where the maps are written while measuring (removed afterwards).
    #[arg(long, default_value = "out/bench-scratch")]
    pub scratch: PathBuf,
    /// Also write the results as JSON to this file (`-`: standard output, after the table).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One measurement. `compute_s` is a run that hands every tile to a sink that writes nothing (a
/// GPU's time includes its readback, shown apart as well): with the map's writing in the same
/// run a GPU would compute its next tile while the last one is written, out of sight. `write_s`
/// and `total_s` are those of the same map made as `drmap map` makes it, in a second run.
/// `kernel_s` is the dispatches alone by the GPU's own clock, where it has timestamps.
#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    backend: String,
    adapter: String,
    precision: &'static str,
    slice: String,
    /// Whether the arm is spatial (a URDF preset).
    spatial: bool,
    /// Where the backend ran a coarser grid of the same ranges than the shape's (the reference
    /// on spatial shapes): its dimensions.
    sub_grid: Option<String>,
    configurations: u64,
    compute_s: f64,
    kernel_s: Option<f64>,
    kernel_rate: Option<f64>,
    readback_s: Option<f64>,
    write_s: f64,
    /// The whole map run, computing and writing overlapped (`map`'s wall time).
    total_s: f64,
    /// total_s / max(compute_s, write_s): 1 where writing hides entirely behind computing (or
    /// the reverse), 2 where they ran one after the other.
    overlap: f64,
    rate: f64,
    rate_per_thread: f64,
    peak_rss_mib: Option<f64>,
    threads: usize,
    /// The CPU twin's arithmetic per configuration of this shape (counted, one FMA as two).
    operations: f64,
}

/// The paper arm's DRMMs over the paper slice at `steps`².
fn paper_job(steps: usize) -> drmap::Result<Job> {
    Job::builder(Robot::preset("paper")?.model()?, Slice::paper(steps)).build()
}

/// The paper arm's DRMMs over a 3-axis cube of `steps`³.
fn cube_job(steps: usize) -> drmap::Result<Job> {
    let axes = [2, 3, 4].map(|k| format!("q{k}=1:179:{steps}"));
    let slice = Slice::parse(4, &axes, &["q1=-q2/2".into()])?;
    Job::builder(Robot::preset("paper")?.model()?, slice).build()
}

/// The slice column: the shape, and the sub-grid the backend ran where it ran one.
fn slice_column(r: &Row) -> String {
    match &r.sub_grid {
        Some(g) => format!("{} ({g})", r.slice),
        None => r.slice.clone(),
    }
}

/// Runs `drmap bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let threads = rayon::current_num_threads();
    eprintln!("measuring the FMA peak of {threads} threads …");
    let fma = fma_peak_f32(0.5);
    let ops = operations_per_configuration(&paper_job(16)?)?;
    let wanted = |name: &str| args.backend.is_empty() || args.backend.iter().any(|b| b == name);
    let bandwidth = if wanted("gpu") {
        let select = drmap::engine::gpu::GpuSelect {
            name: args.adapter.clone(),
            ..Default::default()
        };
        drmap::engine::gpu::GpuContext::new(&select)
            .and_then(|ctx| Ok((ctx.info.name.clone(), ctx.bandwidth(256 << 20)?)))
            .ok()
    } else {
        None
    };
    let mut backends: Vec<(Box<dyn Backend>, bool)> = Vec::new();
    for p in &args.precision {
        let precision = Precision::from(*p);
        if wanted("gpu") {
            match drmap::run::select::open_gpu(args.adapter.as_deref(), precision) {
                Ok(b) => backends.push((b, false)),
                Err(e) => eprintln!("gpu {}: skipped ({e:#})", precision.name()),
            }
        }
        if wanted("cpu") {
            backends.push((Box::new(CpuBackend { precision }), false));
        }
    }
    if wanted("reference") {
        backends.push((Box::new(ReferenceBackend), true));
    }
    let mut rows = Vec::new();
    let mut jobs: Vec<(String, Job, Option<SpatialShape>)> = args
        .size
        .iter()
        .map(|&s| Ok((format!("paper {s}²"), paper_job(s)?, None)))
        .collect::<drmap::Result<_>>()?;
    if args.cube > 0 {
        jobs.push((format!("3-axis {}³", args.cube), cube_job(args.cube)?, None));
    }
    let spatial: Vec<SpatialShape> = args
        .spatial
        .iter()
        .filter(|s| !s.is_empty() && s.as_str() != "none")
        .map(|s| SpatialShape::parse(s.trim()))
        .collect::<drmap::Result<_>>()?;
    for shape in &spatial {
        jobs.push((shape.name(), shape.job(shape.steps)?, Some(shape.clone())));
    }
    // The reference's sub-grid of the spatial shapes: the same ranges, fewer steps.
    let sub_steps = ((args.reference_spatial.max(4) as f64).sqrt().floor() as usize).max(2);
    // Small maps first, unmeasured, one of each shape (the GPU compiles a pipeline per shape):
    // shader compiles and first dispatches are not throughput.
    let mut small = vec![paper_job(16)?];
    if args.cube > 0 {
        small.push(cube_job(4)?);
    }
    let mut warm_up = Vec::new();
    // Per backend: why it cannot compute the spatial shapes, if it cannot.
    let mut no_spatial: Vec<Option<String>> = Vec::new();
    for (backend, _) in &mut backends {
        let info = backend.info();
        let t = std::time::Instant::now();
        for job in &small {
            drmap::engine::collect(backend.as_mut(), job)?;
        }
        let mut refused = None;
        for shape in &spatial {
            if let Err(e) = drmap::engine::collect(backend.as_mut(), &shape.job(4)?) {
                refused = Some(e.to_string());
                break;
            }
        }
        let seconds = t.elapsed().as_secs_f64();
        eprintln!(
            "{:<10} {:<4} warm-up (compile, first dispatch) {seconds:.3}s",
            info.backend,
            info.precision.name()
        );
        if let Some(why) = &refused {
            eprintln!(
                "{:<10} {:<4} spatial shapes skipped: {why}",
                info.backend,
                info.precision.name()
            );
        }
        no_spatial.push(refused);
        warm_up.push(serde_json::json!({"backend": info.backend, "precision": info.precision.name(), "seconds": seconds}));
    }
    for ((backend, is_reference), refused) in backends.iter_mut().zip(&no_spatial) {
        for (name, job, shape) in &jobs {
            if shape.is_some() && refused.is_some() {
                continue;
            }
            let coarse;
            let (job, sub_grid) = match shape {
                Some(shape) if *is_reference && sub_steps < shape.steps => {
                    coarse = shape.job(sub_steps)?;
                    (&coarse, Some(format!("{sub_steps}×{sub_steps}")))
                }
                None if *is_reference && job.len() > args.reference_max => continue,
                _ => (job, None),
            };
            let info = backend.info();
            let dir = args
                .scratch
                .join(format!("{}-{}", info.backend, info.precision.name()));
            let tiles = drmap::engine::tiles(job.len(), backend.tile_len(job));
            let start = std::time::Instant::now();
            backend.run(job, &tiles, &mut |_, _| drmap::interrupt::check())?;
            let compute_s = start.elapsed().as_secs_f64();
            let readback_s = backend.readback_seconds();
            let kernel_s = backend.kernel_seconds();
            reset_peak_rss();
            let meta = run_map(backend.as_mut(), job, &dir, None, &mut |_, _| {});
            let _ = std::fs::remove_dir_all(&dir);
            let meta = meta?;
            let t = meta.timings;
            let operations = operations_per_configuration(job)?;
            let row = Row {
                backend: info.backend.clone(),
                adapter: info.adapter.clone(),
                precision: info.precision.name(),
                slice: name.clone(),
                spatial: shape.is_some(),
                sub_grid,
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
            };
            let kernel = row
                .kernel_rate
                .map_or(String::new(), |k| format!(" ({k:.3e}/s in the kernel)"));
            eprintln!(
                "{:<10} {:<4} {:<26} {:>12.3e} configurations/s{kernel}",
                row.backend,
                row.precision,
                slice_column(&row),
                row.rate
            );
            rows.push(row);
        }
    }
    let _ = std::fs::remove_dir_all(&args.scratch);

    println!(
        "machine: {threads} threads; measured peak {:.3e} f32 FMA/s ({:.3e} per thread)",
        fma,
        fma / threads as f64
    );
    let mut counted: Vec<(&str, f64)> = Vec::new();
    for r in &rows {
        if !counted.iter().any(|(slice, _)| *slice == r.slice) {
            counted.push((&r.slice, r.operations));
        }
    }
    let counted: Vec<String> = counted
        .iter()
        .map(|(slice, ops)| format!("{ops:.0} ({slice})"))
        .collect();
    println!(
        "CPU twin: arithmetic operations per configuration, counted (an FMA as 2; `of peak` is \
         the rate times these over twice the FMA peak): {}",
        counted.join(", ")
    );
    if let Some((name, bw)) = &bandwidth {
        println!(
            "GPU {name}: device copy {:.2} GB/s, readback to the host {:.2} GB/s (256 MiB buffers)",
            bw.device_copy / 1e9,
            bw.readback / 1e9
        );
    }
    println!(
        "{:<10} {:<4} {:<26} {:>12} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>12} {:>12} {:>9} {:>8}",
        "backend",
        "prec",
        "slice",
        "configs",
        "compute",
        "kernel",
        "readback",
        "write",
        "end2end",
        "/max",
        "configs/s",
        "per thread",
        "RSS MiB",
        "of peak"
    );
    for r in &rows {
        // The CPU's limit is its arithmetic; a GPU's is copying the results back.
        let bytes_per_config = 3.0 * if r.precision == "f64" { 8.0 } else { 4.0 };
        let of_peak = match (r.backend.as_str(), &bandwidth) {
            ("cpu", _) => format!("{:.1}%", 100.0 * r.rate * r.operations / (2.0 * fma)),
            ("gpu", Some((_, bw))) => {
                format!("{:.1}%", 100.0 * r.rate * bytes_per_config / bw.readback)
            }
            _ => "-".into(),
        };
        println!(
            "{:<10} {:<4} {:<26} {:>12} {:>8.3}s {:>9} {:>9} {:>8.3}s {:>8.3}s {:>7.2} {:>12.3e} {:>12.3e} {:>9.0} {:>8}",
            r.backend,
            r.precision,
            slice_column(r),
            r.configurations,
            r.compute_s,
            r.kernel_s.map_or("-".into(), |s| format!("{s:.4}s")),
            r.readback_s.map_or("-".into(), |s| format!("{s:.3}s")),
            r.write_s,
            r.total_s,
            r.overlap,
            r.rate,
            r.rate_per_thread,
            r.peak_rss_mib.unwrap_or(f64::NAN),
            of_peak
        );
    }
    let whole_s = rows
        .iter()
        .filter(|r| r.sub_grid.is_some())
        .filter_map(|r| {
            let shape = spatial.iter().find(|s| s.name() == r.slice)?;
            Some((shape.steps * shape.steps) as f64 / r.rate)
        })
        .fold(0.0, f64::max);
    if whole_s > 0.0 {
        println!(
            "(N×N): the reference ran a sub-grid of the shape's ranges, about {} configurations \
             (--reference-spatial); at the rates it measured there, the whole maps would take up \
             to {:.0} s each",
            args.reference_spatial, whole_s
        );
    }
    if !spatial.is_empty() {
        println!(
            "spatial shapes ARM-TASK-STEPS: the DRMM of every link that has one over q2 × q4 across \
             their limits, STEPS² cells, the other joints at the middle of their ranges"
        );
    }
    let mut fits = Vec::new();
    for (backend, _) in &backends {
        let info = backend.info();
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
            println!(
                "scaling {} {}: compute time = {a:.3e} s + {b:.3e} s × configurations (R² = {r2:.5})",
                info.backend,
                info.precision.name()
            );
            fits.push(serde_json::json!({"backend": info.backend, "precision": info.precision.name(), "intercept_s": a, "slope_s": b, "r2": r2}));
        }
    }
    if let Some(path) = &args.json {
        let out = serde_json::json!({
            "threads": threads,
            "fma_peak_f32_per_s": fma,
            "operations_per_configuration": ops,
            "gpu_bandwidth": bandwidth.as_ref().map(|(name, bw)| serde_json::json!({"adapter": name, "bytes_per_s": bw})),
            "warm_up": warm_up,
            "rows": rows,
            "scaling": fits,
        });
        drmap::export::atomic::write_bytes(path, serde_json::to_string_pretty(&out)?.as_bytes())?;
    }
    Ok(())
}
