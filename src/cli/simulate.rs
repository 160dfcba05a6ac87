//! `drmap simulate`.

use super::RobotArgs;

/// Arguments of `drmap simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    robot: RobotArgs,
}

/// Runs `drmap simulate`.
pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let _ = args.robot.load()?;
    anyhow::bail!("simulate: not yet implemented")
}
