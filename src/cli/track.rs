//! `drmap track`: follow a hand path while keeping an index high (docs/tracking.md).

use super::{Output, RobotArgs};
use anyhow::{Context, bail};
use drmap::analysis::track::{
    self, HandPath, Method, Objective, Settings, Tracked, pictures, trajectory,
};
use drmap::export::csv;
use drmap::export::plot::save_png;
use drmap::indices::IndexOptions;
use drmap::model::{Model, Task};
use std::path::{Path, PathBuf};

/// Arguments of `drmap track`.
#[derive(clap::Args)]
pub struct TrackArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// The hand's path: a CSV with columns t (s, a fixed step) and y, z (planar arm) or x, y, z
    /// (spatial arm), in m (docs/tracking.md#the-path-csv).
    #[arg(long, value_name = "PATH.csv")]
    path: PathBuf,
    /// The start q1,…,qn in degrees (metres for prismatic joints) of pinv and gradient; its hand
    /// must be the path's first point. global chooses its own start.
    #[arg(long, value_name = "DEGS", allow_hyphen_values = true)]
    q0: Option<String>,
    /// The index kept high: drmm:J, rmm:J, drmsi or manip:J (docs/tracking.md#objectives).
    #[arg(long, value_name = "INDEX")]
    objective: String,
    /// How the configurations are chosen, comma-separated for several: pinv (q̇ = J⁺ṙ),
    /// gradient (q̇ = J⁺ṙ + k(I − J⁺J)∇w), global (the best over the whole path, planar arms).
    #[arg(long, value_name = "METHODS", default_value = "gradient")]
    method: String,
    /// gradient's gain k, in rad/s per unit of ∂w/∂q [default: the k whose first null-space
    /// step moves the fastest joint by --max-step].
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    gain: Option<f64>,
    /// The most any joint moves between samples under global, and the bound of gradient's
    /// null-space step, degrees.
    #[arg(long, value_name = "DEG", default_value_t = track::DEFAULT_MAX_STEP_DEG)]
    max_step: f64,
    /// global: values per redundant joint over 360° [default: ⌈360/--max-step⌉].
    #[arg(long, value_name = "G")]
    grid: Option<usize>,
    /// drmsi: singular-value scale s (the paper uses 100).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    scale: f64,
    /// drmsi: weights a1,…,a(n−1) [default: all 1].
    #[arg(long, value_name = "A1,A2,..", allow_hyphen_values = true)]
    weights: Option<String>,
    /// Output TRAJ.csv: t, q1…qn (deg or m), objective, hand_error (m). With several methods,
    /// one file per method, NAME_METHOD.csv beside it. Standard output if omitted (one method).
    #[arg(long, value_name = "TRAJ.csv")]
    out: Option<PathBuf>,
    /// Also draw NAME_objective.png (the objective along the path, every method) and
    /// NAME_arm.png (the arm along the path with the hand's path) beside --out.
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    output: Output,
}

/// Where one method's trajectory goes.
fn traj_file(out: &Path, method: Method, several: bool) -> PathBuf {
    if !several {
        return out.to_path_buf();
    }
    beside(out, method.name(), "csv")
}

/// `DIR/STEM_TAG.EXT` for `DIR/STEM.csv`.
fn beside(out: &Path, tag: &str, ext: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "track".into());
    out.with_file_name(format!("{stem}_{tag}.{ext}"))
}

/// The start configuration in model units.
fn start(text: &str, model: &Model) -> anyhow::Result<Vec<f64>> {
    let v = csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("--q0: {e}"))?;
    Ok(model.checked_from_user("--q0", &v)?)
}

/// Runs `drmap track`.
pub fn run(args: TrackArgs) -> anyhow::Result<()> {
    let model = args.robot.load()?;
    if model.task != Task::Position {
        bail!(
            "drmap track follows the hand's position: use --task position (the default), not {:?}",
            model.task
        );
    }
    let methods = Method::parse_list(&args.method)?;
    check_settings(&args, &methods)?;
    let objective = objective(&args, &model)?;
    let q0 = match &args.q0 {
        Some(text) => Some(start(text, &model)?),
        None => None,
    };
    if q0.is_none()
        && let Some(m) = methods.iter().find(|m| **m != Method::Global)
    {
        bail!(
            "--method {} starts at --q0: give the start configuration (q1,…,qn in degrees)",
            m.name()
        );
    }
    let several = methods.len() > 1;
    check_outputs(&args, &methods)?;
    let path = HandPath::load(&args.path, &model)?;
    let settings = Settings {
        gain: args.gain,
        max_step: args.max_step.to_radians(),
        grid: args.grid,
    };
    let mut runs: Vec<Tracked> = Vec::new();
    for &m in &methods {
        let run = track::track(&model, &path, q0.as_deref(), &objective, m, &settings)?;
        args.output.note(&summary_line(&objective, &run));
        runs.push(run);
    }
    // Everything is computed: write.
    match &args.out {
        None => {
            let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
            trajectory::write(&mut stdout, &model, &runs[0])
                .and_then(|()| std::io::Write::flush(&mut stdout))
                .context("writing to stdout")?;
        }
        Some(out) => write_files(out, &model, &objective, &path, &runs, several, args.png)?,
    }
    if args.output.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary(&objective, &runs))?
        );
    }
    Ok(())
}

/// Refuses settings out of range and flags of methods not asked for.
fn check_settings(args: &TrackArgs, methods: &[Method]) -> anyhow::Result<()> {
    if !(args.max_step.is_finite() && args.max_step > 0.0 && args.max_step <= 90.0) {
        bail!("--max-step {}: expected degrees in (0, 90]", args.max_step);
    }
    if let Some(k) = args.gain
        && !(k.is_finite() && k >= 0.0)
    {
        bail!("--gain {k}: expected a finite gain ≥ 0");
    }
    if args.gain.is_some() && !methods.contains(&Method::Gradient) {
        bail!("--gain applies to --method gradient");
    }
    if args.grid.is_some() && !methods.contains(&Method::Global) {
        bail!("--grid applies to --method global");
    }
    if !(args.scale.is_finite() && args.scale > 0.0) {
        bail!("--scale {}: expected a positive number", args.scale);
    }
    Ok(())
}

/// The objective of `--objective`, with the DRMSI scale and weights.
fn objective(args: &TrackArgs, model: &Model) -> anyhow::Result<Objective> {
    let weights = match &args.weights {
        Some(text) => {
            Some(csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("--weights: {e}"))?)
        }
        None => None,
    };
    let opts = IndexOptions {
        scale: args.scale,
        weights,
        ..IndexOptions::default()
    };
    Ok(Objective::parse(&args.objective, model, opts)?)
}

/// Refuses outputs that cannot be written before anything is computed: a missing `--out`
/// where files go beside it, standard output where it cannot serve, files that cannot be
/// replaced.
fn check_outputs(args: &TrackArgs, methods: &[Method]) -> anyhow::Result<()> {
    let several = methods.len() > 1;
    let out = args.out.as_deref();
    if out.is_none() && (several || args.png) {
        bail!("--out TRAJ.csv is needed for several methods or --png (the files go beside it)");
    }
    if args.png && out == Some(Path::new("-")) {
        bail!("--png writes pictures beside --out, which cannot be standard output");
    }
    if several && out == Some(Path::new("-")) {
        bail!("several methods write one file each: --out must name a file, not -");
    }
    if args.output.json && out.is_none_or(|o| o == Path::new("-")) {
        bail!("--json prints the summary on standard output: give --out a file for the trajectory");
    }
    if let Some(out) = out {
        for &m in methods {
            csv::check_output(&traj_file(out, m, several))?;
        }
        if args.png {
            for tag in ["objective", "arm"] {
                csv::check_output(&beside(out, tag, "png"))?;
            }
        }
    }
    Ok(())
}

/// Every method's trajectory beside `out` (or as `out` for one), and with `png` the pictures.
fn write_files(
    out: &Path,
    model: &Model,
    objective: &Objective,
    path: &HandPath,
    runs: &[Tracked],
    several: bool,
    png: bool,
) -> anyhow::Result<()> {
    for run in runs {
        let file = traj_file(out, run.method, several);
        let mut w = csv::create_output(&file)?;
        trajectory::write(&mut w, model, run).map_err(|e| drmap::Error::io(&file, e))?;
        w.commit()?;
    }
    if png {
        save_png(
            &pictures::objective_plot(model, &objective.name(), runs),
            &beside(out, "objective", "png"),
        )?;
        save_png(
            &pictures::arm_picture(model, path, runs),
            &beside(out, "arm", "png"),
        )?;
    }
    Ok(())
}

/// A number for the summary: six significant digits, an exponent only where it is needed.
fn num(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.5e}")
    } else {
        format!(
            "{:.1$}",
            v,
            (5 - v.abs().log10().floor().max(0.0) as usize).min(5)
        )
    }
}

/// One line per method for stderr.
fn summary_line(objective: &Objective, run: &Tracked) -> String {
    let mut line = format!(
        "{}: {} mean {}, min {}; hand error ≤ {:.1e} m; largest joint step {:.3}° between \
         samples; {}",
        run.method.name(),
        objective.name(),
        num(run.mean()),
        num(run.min()),
        run.max_hand_error(),
        run.largest_step().to_degrees(),
        if run.seconds < 1.0 {
            format!("{:.2} ms", 1e3 * run.seconds)
        } else {
            format!("{:.2} s", run.seconds)
        }
    );
    if let Some(k) = run.gain {
        line += &format!("; gain {}", num(k));
    }
    if let Some(g) = &run.global {
        line += &format!(
            "; grid {} values × {} redundant joint(s) ({:.4}° apart) × 2 elbow branches, {} \
             configurations evaluated; refinement raised the mean from {} to {}, moving joints \
             by up to {:.3}°{}",
            g.grid.steps,
            g.grid.redundant,
            g.grid.spacing.to_degrees(),
            g.evaluated,
            num(g.grid_mean),
            num(g.refined_mean),
            g.largest_change.to_degrees(),
            if g.held_back > 0 {
                format!(
                    " ({} samples held back towards the grid to keep --max-step)",
                    g.held_back
                )
            } else {
                String::new()
            }
        );
    }
    line
}

/// The summary of every method as JSON.
fn summary(objective: &Objective, runs: &[Tracked]) -> serde_json::Value {
    serde_json::json!({
        "objective": objective.name(),
        "methods": runs.iter().map(|r| serde_json::json!({
            "method": r.method.name(),
            "mean": r.mean(),
            "min": r.min(),
            "max_hand_error_m": r.max_hand_error(),
            "largest_step_deg": r.largest_step().to_degrees(),
            "seconds": r.seconds,
            "gain": r.gain,
            "global": r.global.as_ref().map(|g| serde_json::json!({
                "grid_steps": g.grid.steps,
                "redundant_joints": g.grid.redundant,
                "spacing_deg": g.grid.spacing.to_degrees(),
                "window_cells": g.grid.window,
                "evaluated": g.evaluated,
                "grid_mean": g.grid_mean,
                "refined_mean": g.refined_mean,
                "largest_change_deg": g.largest_change.to_degrees(),
                "held_back": g.held_back,
            })),
        })).collect::<Vec<_>>(),
    })
}
