//! `drmap map`: a map over a slice into NPY files and map.json.

use super::Output;
use super::select::{BackendArgs, JobArgs};
use drmap::export::map::{MapMeta, Shard};
use drmap::mapper::run_map;
use std::path::PathBuf;

/// Arguments of `drmap map`.
#[derive(clap::Args, Debug)]
pub struct MapArgs {
    #[command(flatten)]
    pub job: JobArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Compute only part K of N of the grid (`--shard 2/4`); join the parts with `drmap merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub output: Output,
}

/// Parses `K/N`.
pub fn parse_shard(text: &str, total: u64) -> anyhow::Result<Shard> {
    let (k, n) = text
        .split_once('/')
        .ok_or_else(|| anyhow::anyhow!("--shard {text}: expected K/N, e.g. 2/4"))?;
    let k: u64 = k
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--shard {text}: K is not a whole number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--shard {text}: N is not a whole number"))?;
    Ok(Shard::new(k, n, total)?)
}

/// Runs `drmap map`.
pub fn run(args: MapArgs) -> anyhow::Result<()> {
    let job = args.job.job()?;
    let shard = args
        .shard
        .as_deref()
        .map(|s| parse_shard(s, job.len()))
        .transpose()?;
    let mut backend = args.backend.open(&mut |m| args.output.note(&m))?;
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
    })?;
    bar.finish_and_clear();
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
