//! `drmap paper`: reproduces the seed paper's figures and its table of peaks
//! ([`drmap::analysis::paper::reproduce`]).

use super::Output;
use super::select::BackendArgs;
use drmap::analysis::paper::{PaperOptions, Stage, reproduce};
use std::path::PathBuf;

/// Arguments of `drmap paper`.
#[derive(clap::Args, Debug)]
pub struct PaperArgs {
    /// Output folder (created if missing; not `-`).
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// Samples per axis of the Fig. 5 maps and heatmaps (the paper's 1° grid is computed too).
    #[arg(long, default_value_t = 512)]
    pub resolution: usize,
    #[command(flatten)]
    pub output: Output,
}

/// Runs `drmap paper`.
pub fn run(args: PaperArgs) -> anyhow::Result<()> {
    drmap::export::atomic::refuse_stdout_folder(&args.out)?;
    let opts = PaperOptions {
        resolution: args.resolution,
        ..PaperOptions::default()
    };
    opts.validate()?;
    let mut backend = args.backend.open_planar(&mut |m| args.output.note(&m))?;
    let info = backend.info();
    args.output.note(&format!(
        "reproducing the paper into {} on {} ({}, {})",
        args.out.display(),
        info.backend,
        info.adapter,
        info.precision.name()
    ));
    let summary = reproduce(backend.as_mut(), &opts, &args.out, &mut |stage| {
        args.output.note(match stage {
            Stage::Maps => "maps of Figs. 5 and 7 …",
            Stage::Simulate => "pushes of Fig. 6 …",
            Stage::Plots => "figures …",
        })
    })?;
    super::print_summary(&args.output, &summary, || summary.markdown(), &args.out);
    Ok(())
}
