//! `drmap simulate`: integrate the arm's dynamics under a policy and write the trajectory.

use super::RobotArgs;
use drmap::algorithm::Frames;
use drmap::csv;
use drmap::model::Model;
use drmap::simulate::{Policy, Simulation, from_user};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `drmap simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Initial joint positions q1,…,qn in degrees (metres for prismatic joints), comma-separated,
    /// q1 first.
    #[arg(long, value_name = "DEGS", allow_hyphen_values = true)]
    q0: String,
    /// Initial joint rates in degrees (metres) per second [default: at rest].
    #[arg(long, value_name = "DEG/S", allow_hyphen_values = true)]
    qd0: Option<String>,
    /// The torque: `free` τ = 0 (the arm falls, with damping); `hold` τ = g(q), gravity
    /// compensation only (damping is not compensated); `drm-push` the paper's §3.2 experiment.
    #[arg(long, value_enum)]
    policy: PolicyName,
    /// drm-push: the intermediate link (1…n−1) whose point is pushed [default: 2, as in the paper].
    #[arg(long, value_name = "J")]
    link: Option<usize>,
    /// drm-push: the direction X,Y,Z of the push (Y,Z for a planar arm) [default: up, +z].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    dir: Option<String>,
    /// drm-push: the commanded acceleration of the hand's task [default: 0, the hand stays]:
    /// Y,Z (planar arm), X,Y,Z in m/s² (`position`), or those and three angular rad/s² (`pose`).
    #[arg(long, value_name = "ACC", allow_hyphen_values = true)]
    hand_acc: Option<String>,
    /// Simulated time, s (≥ 0).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    duration: f64,
    /// RK4 step, s (> 0); the last step is shortened if it does not divide the duration. A step
    /// beyond RK4's stable bound for the arm's damping is refused, with the bound.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    dt: f64,
    /// Output CSV: t, q1…qn (deg or m), qd1…qdn (deg/s or m/s), then for a planar arm
    /// tip_y_j, tip_z_j and for a URDF arm px_j, py_j, pz_j of every link point j = 1…n (the
    /// hand last), in m, at full precision. A file is replaced atomically (through a symbolic
    /// link, its target); `-` (standard output), a FIFO or a device is written directly.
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
    let model = args.robot.load()?;
    let n = model.n();
    let positions = |flag: &str, text: &str| -> anyhow::Result<Vec<f64>> {
        let v = csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
        Ok(from_user(&model, flag, &v)?)
    };
    let q0 = positions("--q0", &args.q0)?;
    let qd0 = match &args.qd0 {
        Some(text) => positions("--qd0", text)?,
        None => vec![0.0; n],
    };
    let policy = policy(&args, &model)?;
    let sim = Simulation::new(&model, &q0, &qd0, policy, args.duration, args.dt)?;
    let mut file = csv::create_output(&args.out)?;
    let io = |e: std::io::Error| drmap::Error::io(&args.out, e);
    writeln!(file, "{}", header(&model).join(",")).map_err(io)?;
    for sample in sim {
        drmap::interrupt::check()?;
        let sample = sample?;
        write_sample(&mut file, &model, &sample).map_err(io)?;
    }
    file.commit()?;
    Ok(())
}

/// The policy and its parameters ([`Policy::named`]).
fn policy(args: &SimulateArgs, model: &Model) -> anyhow::Result<Policy> {
    let numbers = |flag: &str, text: &Option<String>| -> anyhow::Result<Option<Vec<f64>>> {
        text.as_deref()
            .map(|t| csv::parse_numbers(t).map_err(|e| anyhow::anyhow!("{flag}: {e}")))
            .transpose()
    };
    let dir = numbers("--dir", &args.dir)?;
    let hand_acc = numbers("--hand-acc", &args.hand_acc)?;
    let name = match args.policy {
        PolicyName::Free => "free",
        PolicyName::Hold => "hold",
        PolicyName::DrmPush => "drm-push",
    };
    Ok(Policy::named(
        name,
        args.link,
        dir.as_deref(),
        hand_acc.as_deref(),
        model,
    )?)
}

/// The trajectory's columns.
fn header(model: &Model) -> Vec<String> {
    let n = model.n();
    let mut h = vec!["t".to_string()];
    h.extend((1..=n).map(|i| format!("q{i}")));
    h.extend((1..=n).map(|i| format!("qd{i}")));
    for j in 1..=n {
        if model.is_planar() {
            h.extend([format!("tip_y_{j}"), format!("tip_z_{j}")]);
        } else {
            h.extend([format!("px_{j}"), format!("py_{j}"), format!("pz_{j}")]);
        }
    }
    h
}

/// One row: positions and rates in degrees (metres), points in metres, every number with `{}`
/// (round-trips).
fn write_sample(
    w: &mut impl Write,
    model: &Model,
    sample: &drmap::simulate::Sample,
) -> std::io::Result<()> {
    let state = &sample.state;
    write!(w, "{}", sample.t)?;
    for (joint, x) in model
        .joints
        .iter()
        .cycle()
        .zip(state.q.iter().chain(&state.qd))
    {
        write!(w, ",{}", joint.to_user(*x))?;
    }
    let frames = Frames::new(model, &state.q);
    for p in frames.points(model) {
        if model.is_planar() {
            write!(w, ",{},{}", p.y, p.z)?;
        } else {
            write!(w, ",{},{},{}", p.x, p.y, p.z)?;
        }
    }
    w.write_all(b"\n")
}
