//! Command-line parsing and the commands of the README's tour (README.md#a-tour-of-the-commands).

use clap::{Args, Parser, Subcommand};
use drmap::model::Model;
use drmap::run::select::{ArmSource, ArmSpec, parse_lock};
use std::path::PathBuf;
use std::process::ExitCode;

mod atlas;
mod bench;
mod check;
mod eval;
mod explore;
mod map;
mod merge;
mod paper;
mod select;
mod simulate;
mod track;

/// Dynamic Reconfiguration Manipulability maps of redundant planar arms.
#[derive(Parser)]
#[command(name = "drmap", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate every index at the configurations of a CSV file.
    Eval(eval::EvalArgs),
    /// Integrate the arm's dynamics under a policy and write the trajectory.
    Simulate(simulate::SimulateArgs),
    /// Map indices over a slice of configuration space into NPY files and map.json.
    Map(map::MapArgs),
    /// Compare a backend with the reference on a slice; fails beyond the accuracy contract.
    Check(check::CheckArgs),
    /// Join map shards (`map --shard K/N`) into the files one run writes.
    Merge(merge::MergeArgs),
    /// Measure the throughput of every backend against the machine's limits.
    Bench(bench::BenchArgs),
    /// Reproduce the seed paper's figures (Figs. 2, 5–8) and its table of peaks.
    Paper(paper::PaperArgs),
    /// An atlas of any arm: each link's DRMM over the two joints it depends on most, the peaks,
    /// the arm in three views with its DRMEs, and a summary.
    Atlas(atlas::AtlasArgs),
    /// Follow a hand path keeping an index high: pinv, null-space gradient, or the global
    /// optimum over the path (docs/tracking.md).
    Track(track::TrackArgs),
    /// Explore the maps in a browser: move a joint, watch the map change, click a cell to see
    /// the arm, its DRMEs and every index there (docs/explore.md).
    Explore(explore::ExploreArgs),
}

/// How much to print.
#[derive(Args, Debug, Clone)]
pub struct Output {
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Print the result as JSON on stdout (for scripts).
    #[arg(long)]
    pub json: bool,
}

impl Output {
    /// A message on stderr, unless quiet.
    pub fn note(&self, message: &str) {
        if !self.quiet {
            eprintln!("{message}");
        }
    }

    /// A progress bar on stderr, drawn only on a terminal and when not quiet.
    pub fn progress(&self, total: u64) -> indicatif::ProgressBar {
        use std::io::IsTerminal;
        if self.quiet || !std::io::stderr().is_terminal() {
            return indicatif::ProgressBar::hidden();
        }
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} configurations ({per_sec}, eta {eta})",
            )
            .expect("valid template"),
        );
        bar
    }
}

/// Prints an analysis's summary: as JSON with `--json`, else (unless quiet) as its Markdown and
/// the folder it was written to.
pub fn print_summary(
    output: &Output,
    summary: &impl serde::Serialize,
    markdown: impl FnOnce() -> String,
    out: &std::path::Path,
) {
    if output.json {
        println!(
            "{}",
            serde_json::to_string_pretty(summary).expect("the summary serialises")
        );
    } else if !output.quiet {
        print!("{}", markdown());
        println!("\nwritten to {}", out.display());
    }
}

/// Refuses a map whose files would not fit on the output's disk, with the estimate.
pub fn check_size(
    job: &drmap::run::Job,
    cells: u64,
    precision: drmap::run::Precision,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let bytes = cells as u128 * job.quantities.len() as u128 * precision.bytes() as u128;
    let mut probe = out;
    while !probe.exists() {
        match probe.parent() {
            Some(p) if !p.as_os_str().is_empty() => probe = p,
            _ => {
                probe = std::path::Path::new(".");
                break;
            }
        }
    }
    if let Ok(free) = fs2::available_space(probe)
        && bytes > free as u128
    {
        anyhow::bail!(
            "the map needs {:.2} GiB for its files, {} has {:.2} GiB free",
            bytes as f64 / (1u64 << 30) as f64,
            probe.display(),
            free as f64 / (1u64 << 30) as f64
        );
    }
    Ok(())
}

/// Which arm: a preset, a planar TOML file, a URDF (or xacro) or an MJCF file, and how to cut a
/// spatial arm's chain.
#[derive(Args, Debug, Clone)]
#[command(group(clap::ArgGroup::new("arm").required(true).args(["preset", "robot", "urdf", "mjcf"])))]
pub struct RobotArgs {
    /// A built-in arm: paper, paper-rod (planar); pa10, panda (spatial, URDF shipped with drmap);
    /// panda-mjcf (MuJoCo Menagerie's Panda, MJCF).
    #[arg(long)]
    pub preset: Option<String>,
    /// A planar arm's description (TOML, docs/conventions.md#planar-toml-format).
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// A spatial serial arm described in URDF (a .xacro file is expanded by the xacro program).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// A spatial serial arm described in MJCF (MuJoCo's XML).
    #[arg(long)]
    pub mjcf: Option<PathBuf>,
    /// xacro: an argument of the xacro file given to --urdf. Repeat for several.
    #[arg(long, value_name = "NAME:=VALUE", allow_hyphen_values = true)]
    pub xacro_arg: Vec<String>,
    /// URDF/MJCF: the hand's link (MJCF: a body or a site; required where the tree below the
    /// base branches).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// URDF/MJCF: the chain's base link (body), whose frame is the world [default: the URDF's
    /// root, MJCF's world body].
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
    /// URDF/MJCF: what the hand holds while the arm reconfigures: position (3 rows) or pose (6).
    #[arg(long, value_name = "TASK")]
    pub task: Option<String>,
    /// URDF/MJCF: the position of a joint off the chain (fingers, tools), degrees or metres
    /// [default: 0]. Repeat for several.
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub lock: Vec<String>,
    /// Gravity's magnitude along the base's −z, m/s² [default: the arm's, 9.81].
    #[arg(long, value_name = "G", allow_hyphen_values = true)]
    pub gravity: Option<f64>,
}

impl RobotArgs {
    /// The arm as the library describes it.
    pub fn spec(&self) -> anyhow::Result<ArmSpec> {
        let source = match (&self.preset, &self.robot, &self.urdf, &self.mjcf) {
            (Some(name), _, _, _) => ArmSource::Preset(name.clone()),
            (_, Some(path), _, _) => ArmSource::Toml(path.clone()),
            (_, _, Some(path), _) => ArmSource::Urdf(path.clone()),
            (_, _, _, Some(path)) => ArmSource::Mjcf(path.clone()),
            _ => anyhow::bail!("give one of --preset, --robot, --urdf, --mjcf"),
        };
        Ok(ArmSpec {
            source,
            tip: self.tip.clone(),
            base: self.base.clone(),
            task: self.task.clone(),
            lock: self
                .lock
                .iter()
                .map(|text| parse_lock(text))
                .collect::<drmap::Result<_>>()?,
            xacro_args: self
                .xacro_arg
                .iter()
                .map(|text| drmap::load::xacro::parse_arg(text))
                .collect::<drmap::Result<_>>()?,
            gravity: self.gravity,
        })
    }

    /// Loads the arm as the one chain model.
    pub fn load(&self) -> anyhow::Result<Model> {
        Ok(self.spec()?.load()?)
    }
}

/// Whether `e` is, or was caused by, [`drmap::Error::Interrupted`].
fn is_interrupted(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        matches!(
            c.downcast_ref::<drmap::Error>(),
            Some(drmap::Error::Interrupted)
        )
    })
}

/// Parses the arguments, runs the command, prints `Error: …` and exits 1 on failure
/// (2 for usage errors, from clap; 130 with `Error: interrupted` after Ctrl-C or SIGTERM).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // The commands that poll the flag (drmap::interrupt); the others keep the default (a
    // signal ends them at once).
    if let Command::Map(_)
    | Command::Merge(_)
    | Command::Paper(_)
    | Command::Bench(_)
    | Command::Atlas(_)
    | Command::Simulate(_)
    | Command::Explore(_) = cli.command
        && let Err(e) = drmap::interrupt::install()
    {
        eprintln!("Error: {e}");
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::Eval(args) => eval::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Map(args) => map::run(args),
        Command::Check(args) => check::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Paper(args) => paper::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Atlas(args) => atlas::run(args),
        Command::Track(args) => track::run(args),
        Command::Explore(args) => explore::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // Whatever else failed on the way out, the run was stopped by the signal.
        Err(e) if drmap::interrupt::requested() || is_interrupted(&e) => {
            eprintln!("Error: interrupted");
            ExitCode::from(130)
        }
        Err(e) => {
            eprintln!("Error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
