//! `drmap simulate`: integrate the arm's dynamics under a policy and write the trajectory.

use super::RobotArgs;
use anyhow::bail;
use drmap::csv;
use drmap::kinematics::Pose;
use drmap::robot::Robot;
use drmap::simulate::{Policy, Simulation};
use nalgebra::Vector2;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `drmap simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Initial joint angles q1,…,qn in degrees (comma-separated, q1 first).
    #[arg(long, value_name = "DEGS", allow_hyphen_values = true)]
    q0: String,
    /// Initial joint rates in degrees per second (default: at rest).
    #[arg(long, value_name = "DEG/S", allow_hyphen_values = true)]
    qd0: Option<String>,
    /// The torque: `free` τ = 0 (the arm falls, with friction); `hold` τ = g(q), gravity
    /// compensation only (friction is not compensated); `drm-push` the paper's §3.2 experiment.
    #[arg(long, value_enum)]
    policy: PolicyName,
    /// drm-push: the intermediate link (1…n−1) whose tip is pushed [default: 2, as in the paper].
    #[arg(long, value_name = "J")]
    link: Option<usize>,
    /// drm-push: the direction Y,Z of the push [default: 0,1, up].
    #[arg(long, value_name = "Y,Z", allow_hyphen_values = true)]
    dir: Option<String>,
    /// drm-push: the commanded hand acceleration Y,Z in m/s² [default: 0,0, the hand stays].
    #[arg(long, value_name = "Y,Z", allow_hyphen_values = true)]
    hand_acc: Option<String>,
    /// Simulated time, s (≥ 0).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    duration: f64,
    /// RK4 step, s (> 0); the last step is shortened if it does not divide the duration.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    dt: f64,
    /// Output CSV: t, q1…qn (deg), qd1…qdn (deg/s), tip_y_1, tip_z_1, …, tip_y_n, tip_z_n (m),
    /// at full precision. A file is replaced atomically (through a symbolic link, its target);
    /// `-` (standard output), a FIFO or a device is written directly (streamed, not replaced).
    #[arg(long, value_name = "TRAJ.csv")]
    out: PathBuf,
}

/// The policy on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
enum PolicyName {
    /// τ = 0.
    Free,
    /// τ = g(q).
    Hold,
    /// Hand acceleration held, the hardest unit null-space push of a link's tip.
    DrmPush,
}

/// Runs `drmap simulate`.
pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let robot = args.robot.load()?;
    let n = robot.n();
    let degrees = |flag: &str, text: &str| -> anyhow::Result<Vec<f64>> {
        let v = csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
        if v.len() != n {
            bail!(
                "{flag} has {} values; the robot '{}' has {n} joints (q1 first)",
                v.len(),
                robot.name
            );
        }
        Ok(v.iter().map(|d| d.to_radians()).collect())
    };
    let q0 = degrees("--q0", &args.q0)?;
    let qd0 = match &args.qd0 {
        Some(text) => degrees("--qd0", text)?,
        None => vec![0.0; n],
    };
    let policy = policy(&args)?;
    let sim = Simulation::new(&robot, &q0, &qd0, policy, args.duration, args.dt)?;
    let mut file = csv::create_output(&args.out)?;
    let io = |e: std::io::Error| drmap::Error::io(&args.out, e);
    writeln!(file, "{}", header(n).join(",")).map_err(io)?;
    for sample in sim {
        drmap::interrupt::check()?;
        let sample = sample?;
        write_sample(&mut file, &robot, &sample).map_err(io)?;
    }
    file.commit()?;
    Ok(())
}

/// The policy and its parameters; the drm-push flags are refused with the other policies.
fn policy(args: &SimulateArgs) -> anyhow::Result<Policy> {
    let vec2 = |flag: &str, text: &Option<String>, default: [f64; 2]| -> anyhow::Result<_> {
        let Some(text) = text else {
            return Ok(Vector2::from(default));
        };
        let v = csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
        match v[..] {
            [y, z] => Ok(Vector2::new(y, z)),
            _ => bail!("{flag}: expected two numbers Y,Z, got {}", v.len()),
        }
    };
    match args.policy {
        PolicyName::Free | PolicyName::Hold => {
            if args.link.is_some() || args.dir.is_some() || args.hand_acc.is_some() {
                bail!("--link, --dir and --hand-acc apply to --policy drm-push only");
            }
            Ok(if args.policy == PolicyName::Free {
                Policy::Free
            } else {
                Policy::Hold
            })
        }
        PolicyName::DrmPush => Ok(Policy::DrmPush {
            link: args.link.unwrap_or(2),
            dir: vec2("--dir", &args.dir, [0.0, 1.0])?,
            hand_acc: vec2("--hand-acc", &args.hand_acc, [0.0, 0.0])?,
        }),
    }
}

/// The trajectory's columns.
fn header(n: usize) -> Vec<String> {
    let mut h = vec!["t".to_string()];
    h.extend((1..=n).map(|i| format!("q{i}")));
    h.extend((1..=n).map(|i| format!("qd{i}")));
    for j in 1..=n {
        h.push(format!("tip_y_{j}"));
        h.push(format!("tip_z_{j}"));
    }
    h
}

/// One row: angles and rates in degrees, tips in metres, every number with `{}` (round-trips).
fn write_sample(
    w: &mut impl Write,
    robot: &Robot,
    sample: &drmap::simulate::Sample,
) -> std::io::Result<()> {
    let state = &sample.state;
    write!(w, "{}", sample.t)?;
    for x in state.q.iter().chain(&state.qd) {
        write!(w, ",{}", x.to_degrees())?;
    }
    let pose = Pose::new(robot, &state.q);
    for j in 1..=robot.n() {
        let tip = pose.tip(j);
        write!(w, ",{},{}", tip.x, tip.y)?;
    }
    w.write_all(b"\n")
}
