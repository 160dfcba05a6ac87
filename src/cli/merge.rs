//! `drmap merge`: join the shards of a map.

use super::Output;
use std::path::PathBuf;

/// Arguments of `drmap merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Folder for the whole map (not `-`).
    #[arg(long)]
    pub out: PathBuf,
    /// The shard folders (`drmap map --shard K/N --out PART`), in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    #[command(flatten)]
    pub output: Output,
}

/// Runs `drmap merge`.
pub fn run(args: MergeArgs) -> anyhow::Result<()> {
    drmap::export::atomic::refuse_stdout_folder(&args.out)?;
    let meta = drmap::export::merge::merge(&args.parts, &args.out)?;
    super::map::report(&meta, &args.output, &args.out);
    Ok(())
}
