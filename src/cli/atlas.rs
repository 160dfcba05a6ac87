//! `drmap atlas`: every link's DRMM over the pair of joints it depends on most, the peaks, the
//! arm in three views with its DRMEs, and a summary ([`drmap::analysis::atlas::atlas`],
//! docs/atlas.md#atlas).

use super::select::BackendArgs;
use super::{Output, RobotArgs};
use anyhow::Context;
use drmap::analysis::atlas::{AtlasOptions, Step, Summary, atlas, probe_job};
use drmap::export::plot::Colormap;
use std::path::PathBuf;

/// Arguments of `drmap atlas`.
#[derive(clap::Args, Debug)]
pub struct AtlasArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Output folder (created if missing; not `-`) [default: out/atlas-NAME].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The home configuration, where the joints not mapped stay: degrees (metres for prismatic
    /// joints), comma-separated, q1 first [default: the middle of each joint's range].
    #[arg(long, value_name = "DEGS", allow_hyphen_values = true)]
    pub at: Option<String>,
    /// Samples per axis of each link's map [default: 128; 64 where the maps run on the slow
    /// f64 reference].
    #[arg(long)]
    pub steps: Option<usize>,
    /// Random configurations of the sensitivity estimate that picks each link's pair
    /// (docs/atlas.md#choosing-the-pair).
    #[arg(long, default_value_t = 1024)]
    pub samples: usize,
    /// Compute map cells outside the joint limits too (the axes span the limits; this matters
    /// only for an --at outside them).
    #[arg(long)]
    pub ignore_limits: bool,
    /// Colour map of the heatmaps: viridis (default), magma, inferno, plasma, cividis, turbo.
    #[arg(long, value_name = "NAME")]
    pub colormap: Option<String>,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub output: Output,
}

/// Runs `drmap atlas`.
pub fn run(args: AtlasArgs) -> anyhow::Result<()> {
    let model = args.robot.load()?;
    let out = args.out.clone().unwrap_or_else(|| default_out(&model.name));
    drmap::export::atomic::refuse_stdout_folder(&out)?;
    let at = args
        .at
        .as_deref()
        .map(|text| drmap::export::csv::parse_numbers(text).map_err(anyhow::Error::msg))
        .transpose()
        .context("--at")?;
    let mut opts = AtlasOptions {
        steps: args.steps.unwrap_or(128),
        at,
        samples: args.samples,
        ignore_limits: args.ignore_limits,
        colormap: Colormap::from_flag(args.colormap.as_deref())?,
    };
    // The backend is chosen for a map of this arm, as `drmap map` would choose it.
    let note = &mut |m: String| args.output.note(&m);
    let mut backend = match probe_job(&model, &opts)? {
        Some(job) => args.backend.open(&job, note)?,
        // (the atlas itself reports what is wrong with the arm)
        None => args.backend.open_planar(note)?,
    };
    let info = backend.info();
    if args.steps.is_none() && info.backend == "reference" {
        opts.steps = 64;
        args.output.note(
            "the maps run on the f64 reference, which is slow on spatial arms: 64 × 64 samples \
             per link (--steps N to change)",
        );
    }
    args.output.note(&format!(
        "atlas of '{}' into {} on {} ({}, {})",
        model.name,
        out.display(),
        info.backend,
        info.adapter,
        info.precision.name()
    ));
    let summary = atlas(backend.as_mut(), &model, &opts, &out, &mut |step| {
        args.output.note(&step_line(step))
    })?;
    if let Some(line) = backend.fell_back() {
        args.output.note(&line);
    }
    notes(&summary, &args.output);
    super::print_summary(&args.output, &summary, || summary.markdown(), &out);
    Ok(())
}

/// `out/atlas-NAME`, the arm's name with every character but letters, digits and `-` as `_`.
fn default_out(name: &str) -> PathBuf {
    PathBuf::from(format!(
        "out/atlas-{}",
        name.chars()
            .map(|c| if c.is_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            })
            .collect::<String>()
    ))
}

/// The progress line of a step.
fn step_line(step: Step) -> String {
    match step {
        Step::Sensitivity { samples } => format!(
            "sensitivities of every link's DRMM to every joint from {samples} configurations …"
        ),
        Step::Map { link, pair, cells } => format!(
            "link {link}: DRMM over {} × {} ({cells} configurations) …",
            pair[0], pair[1]
        ),
        Step::Mapped {
            link,
            peak,
            seconds,
        } => format!(
            "link {link}: peak {} in {seconds:.2} s",
            peak.map_or("none (no finite cell)".to_string(), |p| format!("{p:.6e}"))
        ),
        Step::Pictures => "pictures …".to_string(),
    }
}

/// The notes on stderr: a hand singular at home, maps that are zero to rounding.
fn notes(summary: &Summary, output: &Output) {
    if summary.home_hand_singular {
        output.note(&format!(
            "note: the hand is singular at home ({}): no DRMM or DRME is defined there; --at \
             gives another home",
            summary.home.text
        ));
    }
    for l in summary.links.iter().filter(|l| l.degenerate) {
        output.note(&format!(
            "note: link {}'s map is zero to rounding at this home (a joint held at home keeps \
             its point still); --at gives another home",
            l.link
        ));
    }
}
