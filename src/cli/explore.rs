//! `drmap explore`: the maps in a browser (docs/explore.md). Serves the page on a local HTTP
//! server until Ctrl-C, or writes a self-contained snapshot with `--html`.

use super::Output;
use super::select::{BackendArgs, JobArgs};
use drmap::explore::{ArmOrigin, ExploreOptions, Explorer, MAX_CELLS, PORT};
use std::io::Write;
use std::net::IpAddr;
use std::path::PathBuf;

/// Arguments of `drmap explore`.
#[derive(clap::Args, Debug)]
pub struct ExploreArgs {
    /// The arm, and the starting view: two --axis (or a 2-axis --slice) and --set, one --index
    /// and one --link [default: the paper's slice for a 4-link planar arm, else the two joints
    /// the middle link's DRMM depends on most, 256² cells].
    #[command(flatten)]
    pub job: JobArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// The address to listen on: loopback unless told (0.0.0.0 serves every interface).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// The port; 0 takes a free one. The first line printed is the URL.
    #[arg(long, default_value_t = PORT)]
    pub port: u16,
    /// Open the page in the default browser.
    #[arg(long)]
    pub open: bool,
    /// The most cells of one map the server computes (larger requests get 413).
    #[arg(long, value_name = "CELLS", default_value_t = MAX_CELLS)]
    pub max_cells: u64,
    /// Write a self-contained page of the starting view (the map, and the arm with its DRMEs
    /// at every cell of a grid of at most 128²) to FILE and exit, serving nothing.
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
    #[command(flatten)]
    pub output: Output,
}

/// Runs `drmap explore`.
pub fn run(args: ExploreArgs) -> anyhow::Result<()> {
    if args.max_cells == 0 {
        anyhow::bail!("--max-cells 0: expected at least one cell");
    }
    let origin = ArmOrigin::Spec(args.job.robot.spec()?);
    let options = ExploreOptions {
        job: args.job.spec(),
        backend: args.backend.spec(),
        max_cells: args.max_cells,
    };
    let mut explorer = Explorer::new(origin, options)?;
    if let Some(file) = &args.html {
        let page = drmap::explore::snapshot::snapshot(&mut explorer)?;
        drmap::export::atomic::write_bytes(file, page.as_bytes())?;
        args.output.note(&format!(
            "{} ({:.1} MB): open it in a browser, no server needed",
            file.display(),
            page.len() as f64 / 1e6
        ));
        return Ok(());
    }
    let (listener, url) = Explorer::bind(args.bind, args.port)?;
    {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{url}")?;
        out.flush()?;
    }
    let model = explorer.model();
    args.output.note(&format!(
        "exploring {} ({} joints) at {url}{}; Ctrl-C stops",
        model.name,
        model.n(),
        if args.bind.is_unspecified() {
            " and on every interface of this machine"
        } else {
            ""
        }
    ));
    if args.open {
        open_browser(&url, &args.output);
    }
    explorer.serve(listener, &drmap::interrupt::requested)?;
    // The server stops only when asked to.
    Err(drmap::Error::Interrupted.into())
}

/// Opens `url` in the default browser; says so where none could be started.
fn open_browser(url: &str, output: &Output) {
    let (program, args): (&str, Vec<&str>) = if cfg!(target_os = "macos") {
        ("open", vec![url])
    } else if cfg!(target_os = "windows") {
        ("cmd", vec!["/C", "start", "", url])
    } else {
        ("xdg-open", vec![url])
    };
    let started = std::process::Command::new(program)
        .args(&args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if let Err(e) = started {
        output.note(&format!(
            "cannot open a browser ({program}: {e}); open {url} yourself"
        ));
    }
}
