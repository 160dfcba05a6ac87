//! `drmap map`: a map over a slice into NPY files and map.json.

use super::Output;
use super::select::{BackendArgs, JobArgs};
use drmap::analysis::paper::{MapPictureOptions, map_pictures};
use drmap::export::map::{MapMeta, Shard};
use drmap::export::plot::Colormap;
use drmap::run::map::run_map;
use std::path::PathBuf;

/// Arguments of `drmap map`.
#[derive(clap::Args, Debug)]
pub struct MapArgs {
    #[command(flatten)]
    pub job: JobArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// Output folder (created if missing; not `-`: a map is several files).
    #[arg(long)]
    pub out: PathBuf,
    /// Compute only part K of N of the grid (`--shard 2/4`); join the parts with `drmap merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub png: PngArgs,
    #[command(flatten)]
    pub output: Output,
}

/// Pictures of the maps, drawn after they are computed.
#[derive(clap::Args, Debug)]
pub struct PngArgs {
    /// Also draw each map as NAME.png beside NAME.npy: a heatmap with its peak marked for a
    /// 2-axis map, a line plot for a 1-axis map (3-axis maps cannot be drawn).
    #[arg(long)]
    pub png: bool,
    /// Colour map of the heatmaps: viridis (default), magma, inferno, plasma, cividis, turbo.
    #[arg(long, value_name = "NAME", requires = "png")]
    pub colormap: Option<String>,
    /// Colour the heatmaps by log10 of the values.
    #[arg(long, requires = "png")]
    pub log: bool,
    /// Clip the heatmaps' colour range to these percentiles of the finite values, e.g. 1,99.
    #[arg(long, value_name = "LO,HI", value_delimiter = ',', requires = "png")]
    pub clip: Option<Vec<f64>>,
    /// Size of the plot area in pixels, e.g. 800,600 (default: about 540 px a side for
    /// heatmaps, 640 × 400 for line plots).
    #[arg(long, value_name = "W,H", value_delimiter = ',', requires = "png")]
    pub png_size: Option<Vec<u32>>,
}

impl PngArgs {
    /// The picture options, checked against the map's number of axes and sharding before
    /// anything is computed; `None` without --png.
    pub fn options(&self, axes: usize, sharded: bool) -> anyhow::Result<Option<MapPictureOptions>> {
        if !self.png {
            return Ok(None);
        }
        if sharded {
            anyhow::bail!(
                "--png cannot draw a shard (a part of a map): compute the whole map with --png, \
                 or join the shards with drmap merge"
            );
        }
        match axes {
            1 if self.colormap.is_some() || self.log || self.clip.is_some() => anyhow::bail!(
                "--colormap, --log and --clip shape heatmaps of 2-axis maps; this map has 1 axis \
                 and is drawn as a line plot (only --png-size applies)"
            ),
            1 | 2 => {}
            n => anyhow::bail!(
                "--png: a map of {n} axes cannot be drawn as one picture; --png draws 1-axis maps \
                 (line plots) and 2-axis maps (heatmaps)"
            ),
        }
        let colormap = Colormap::from_flag(self.colormap.as_deref())?;
        let clip_percentiles = match self.clip.as_deref() {
            None => None,
            Some(&[lo, hi])
                if (0.0..=100.0).contains(&lo) && (0.0..=100.0).contains(&hi) && lo < hi =>
            {
                Some((lo, hi))
            }
            Some(v) => anyhow::bail!(
                "--clip {v:?}: expected two percentiles LO,HI with 0 ≤ LO < HI ≤ 100, e.g. 1,99"
            ),
        };
        let plot_size = match self.png_size.as_deref() {
            None => None,
            Some(&[w, h]) if (16..=8192).contains(&w) && (16..=8192).contains(&h) => Some([w, h]),
            Some(v) => anyhow::bail!(
                "--png-size {v:?}: expected W,H in pixels, each 16…8192, e.g. 800,600"
            ),
        };
        Ok(Some(MapPictureOptions {
            colormap,
            log: self.log,
            clip_percentiles,
            plot_size,
        }))
    }
}

/// Runs `drmap map`.
pub fn run(args: MapArgs) -> anyhow::Result<()> {
    drmap::export::atomic::refuse_stdout_folder(&args.out)?;
    let job = args.job.job()?;
    let shard = args
        .shard
        .as_deref()
        .map(|s| Shard::parse(s, job.len()))
        .transpose()?;
    let pictures = args.png.options(job.slice.axes.len(), shard.is_some())?;
    let mut backend = args.backend.open(&job, &mut |m| args.output.note(&m))?;
    let info = backend.info();
    let cells = shard.map_or(job.len(), |s| s.len);
    super::check_size(&job, cells, info.precision, &args.out)?;
    args.output.note(&format!(
        "{} configurations × {} maps on {} ({}, {})",
        cells,
        job.quantities.len(),
        info.backend,
        info.adapter,
        info.precision.name()
    ));
    let bar = args.output.progress(cells);
    let meta = run_map(backend.as_mut(), &job, &args.out, shard, &mut |done, _| {
        bar.set_position(done)
    });
    bar.finish_and_clear();
    let meta = meta?;
    if let Some(line) = backend.fell_back() {
        args.output.note(&line);
    }
    if let Some(opts) = &pictures {
        for f in map_pictures(&args.out, &meta, opts)? {
            args.output.note(&format!(
                "{} ({} × {} px)",
                args.out.join(&f.file).display(),
                f.width,
                f.height
            ));
        }
    }
    report(&meta, &args.output, &args.out);
    Ok(())
}

/// Prints the summary table (or JSON).
pub fn report(meta: &MapMeta, output: &Output, dir: &std::path::Path) {
    if output.json {
        println!(
            "{}",
            serde_json::to_string_pretty(meta).expect("metadata serialises")
        );
        return;
    }
    if output.quiet {
        return;
    }
    let axes: Vec<&str> = meta.axes.iter().map(|a| a.name.as_str()).collect();
    println!(
        "{:<12} {:>14} {:>14} {:>8}  peak at ({})",
        "map",
        "min",
        "max",
        "NaN",
        axes.join(", ")
    );
    for m in &meta.maps {
        let at = m.peak.as_ref().map_or("-".into(), |p| {
            p.at.iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        });
        let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.6e}"));
        println!(
            "{:<12} {:>14} {:>14} {:>8}  ({at})",
            m.name,
            f(m.stats.min),
            f(m.stats.max),
            m.stats.nan_count
        );
    }
    let t = &meta.timings;
    let cells: u64 = meta.shard.map_or(meta.shape.iter().product(), |s| s.len);
    println!(
        "{} cells in {:.3} s ({:.3} s compute, {:.3} s writing): {:.3e} configurations/s → {}",
        cells,
        t.total_s,
        t.compute_s,
        t.write_s,
        cells as f64 / t.total_s.max(1e-9),
        dir.display()
    );
}
