//! `drmap eval`.

use super::RobotArgs;

/// Arguments of `drmap eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    #[command(flatten)]
    robot: RobotArgs,
}

/// Runs `drmap eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let _ = args.robot.load()?;
    anyhow::bail!("eval: not yet implemented")
}
