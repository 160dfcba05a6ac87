//! `drmap bench`: throughput of every backend over growing maps, against the machine's limits.

use super::select::PrecisionChoice;
use drmap::analysis::bench::{BenchOptions, Report, Row, SPATIAL_SHAPES, Shapes, Step, measure};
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

impl BenchArgs {
    /// What to measure, as the library describes it.
    fn options(&self) -> BenchOptions {
        BenchOptions {
            backends: self.backend.clone(),
            precisions: self.precision.iter().map(|&p| p.into()).collect(),
            shapes: Shapes {
                sizes: self.size.clone(),
                cube: self.cube,
                spatial: self.spatial.clone(),
            },
            reference_max: self.reference_max,
            reference_spatial: self.reference_spatial,
            adapter: self.adapter.clone(),
            scratch: self.scratch.clone(),
        }
    }
}

/// Runs `drmap bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let report = measure(&args.options(), &mut |step| {
        eprintln!("{}", step_line(step))
    })?;
    print_limits(&report);
    print_table(&report);
    print_notes(&report, args.reference_spatial);
    for f in &report.fits {
        println!(
            "scaling {} {}: compute time = {:.3e} s + {:.3e} s × configurations (R² = {:.5})",
            f.backend, f.precision, f.intercept_s, f.slope_s, f.r2
        );
    }
    if let Some(path) = &args.json {
        drmap::export::atomic::write_bytes(
            path,
            serde_json::to_string_pretty(&report.json())?.as_bytes(),
        )?;
    }
    Ok(())
}

/// The progress line of a step, for stderr.
fn step_line(step: Step) -> String {
    match step {
        Step::Peak { threads } => format!("measuring the FMA peak of {threads} threads …"),
        Step::GpuSkipped { precision, error } => {
            format!("gpu {}: skipped ({error:#})", precision.name())
        }
        Step::WarmedUp { info, seconds } => format!(
            "{:<10} {:<4} warm-up (compile, first dispatch) {seconds:.3}s",
            info.backend,
            info.precision.name()
        ),
        Step::NoSpatial { info, why } => format!(
            "{:<10} {:<4} spatial shapes skipped: {why}",
            info.backend,
            info.precision.name()
        ),
        Step::Measured(row) => {
            let kernel = row
                .kernel_rate
                .map_or(String::new(), |k| format!(" ({k:.3e}/s in the kernel)"));
            format!(
                "{:<10} {:<4} {:<26} {:>12.3e} configurations/s{kernel}",
                row.backend,
                row.precision,
                row.slice_column(),
                row.rate
            )
        }
    }
}

/// The machine's limits: its FMA peak, the CPU twin's operation counts, the GPU's bandwidths.
fn print_limits(report: &Report) {
    let threads = report.threads;
    println!(
        "machine: {threads} threads; measured peak {:.3e} f32 FMA/s ({:.3e} per thread)",
        report.fma,
        report.fma / threads as f64
    );
    let counted: Vec<String> = report
        .operations_by_slice()
        .iter()
        .map(|(slice, ops)| format!("{ops:.0} ({slice})"))
        .collect();
    println!(
        "CPU twin: arithmetic operations per configuration, counted (an FMA as 2; `of peak` is \
         the rate times these over twice the FMA peak): {}",
        counted.join(", ")
    );
    if let Some((name, bw)) = &report.bandwidth {
        println!(
            "GPU {name}: device copy {:.2} GB/s, readback to the host {:.2} GB/s (256 MiB buffers)",
            bw.device_copy / 1e9,
            bw.readback / 1e9
        );
    }
}

/// The table, one row per measurement.
fn print_table(report: &Report) {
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
    for r in &report.rows {
        print_row(report, r);
    }
}

/// One row of the table; `of peak` is the CPU's arithmetic or a GPU's readback.
fn print_row(report: &Report, r: &Row) {
    let of_peak = report.of_peak(r).map_or("-".into(), |p| format!("{p:.1}%"));
    println!(
        "{:<10} {:<4} {:<26} {:>12} {:>8.3}s {:>9} {:>9} {:>8.3}s {:>8.3}s {:>7.2} {:>12.3e} {:>12.3e} {:>9.0} {:>8}",
        r.backend,
        r.precision,
        r.slice_column(),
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

/// What the table's sub-grids and spatial shapes are.
fn print_notes(report: &Report, reference_spatial: u64) {
    let whole_s = report.whole_spatial_s();
    if whole_s > 0.0 {
        println!(
            "(N×N): the reference ran a sub-grid of the shape's ranges, about {} configurations \
             (--reference-spatial); at the rates it measured there, the whole maps would take up \
             to {:.0} s each",
            reference_spatial, whole_s
        );
    }
    if !report.spatial.is_empty() {
        println!(
            "spatial shapes ARM-TASK-STEPS: the DRMM of every link that has one over q2 × q4 across \
             their limits, STEPS² cells, the other joints at the middle of their ranges"
        );
    }
}
