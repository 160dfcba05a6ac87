//! Command-line parsing and the commands of SPEC §7.

use clap::{Args, Parser, Subcommand};
use drmap::robot::Robot;
use std::path::PathBuf;
use std::process::ExitCode;

mod eval;
mod simulate;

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
}

/// Which robot: a preset or a TOML file.
#[derive(Args, Debug, Clone)]
#[group(required = true, multiple = false)]
pub struct RobotArgs {
    /// A built-in robot: paper, paper-rod.
    #[arg(long)]
    pub preset: Option<String>,
    /// A robot description (TOML, SPEC §2).
    #[arg(long)]
    pub robot: Option<PathBuf>,
}

impl RobotArgs {
    /// Loads the robot.
    pub fn load(&self) -> drmap::Result<Robot> {
        match (&self.preset, &self.robot) {
            (Some(name), _) => Robot::preset(name),
            (None, Some(path)) => Robot::load(path),
            (None, None) => unreachable!("clap requires one of --preset, --robot"),
        }
    }
}

/// Parses the arguments, runs the command, prints `Error: …` and exits 1 on failure
/// (2 for usage errors, from clap).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(args) => eval::run(args),
        Command::Simulate(args) => simulate::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("Error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
