//! `drmap simulate`: integrate the arm's dynamics under a policy and write the trajectory.

use super::RobotArgs;
use anyhow::bail;
use drmap::analysis::simulate::csv::{header, write_sample};
use drmap::analysis::simulate::{Policy, Simulation, Tracking};
use drmap::export::csv;
use drmap::model::Model;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `drmap simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Initial joint positions q1,…,qn in degrees (metres for prismatic joints), comma-separated,
    /// q1 first [track: default the trajectory's first sample].
    #[arg(long, value_name = "DEGS", allow_hyphen_values = true)]
    q0: Option<String>,
    /// Initial joint rates in degrees (metres) per second [default: at rest; track: the
    /// trajectory's rate at its first sample].
    #[arg(long, value_name = "DEG/S", allow_hyphen_values = true)]
    qd0: Option<String>,
    /// The torque: `free` τ = 0 (the arm falls, with damping); `hold` τ = g(q), gravity
    /// compensation only (damping is not compensated); `drm-push` the paper's §3.2 experiment;
    /// `track` computed-torque control of a trajectory of `drmap track` (--traj).
    #[arg(long, value_enum)]
    policy: PolicyName,
    /// track: the trajectory to follow (TRAJ.csv of `drmap track`: t, q1…qn), interpolated by
    /// quintic Hermite polynomials between its samples (docs/tracking.md#simulating-a-tracked-trajectory).
    #[arg(long, value_name = "TRAJ.csv")]
    traj: Option<PathBuf>,
    /// track: the position gain K_p, s⁻² [default: 400, critically damped with --kd at 20 rad/s].
    #[arg(long, value_name = "KP")]
    kp: Option<f64>,
    /// track: the rate gain K_d, s⁻¹ [default: 40].
    #[arg(long, value_name = "KD")]
    kd: Option<f64>,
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
    /// Simulated time, s (≥ 0) [track: default the trajectory's span].
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    duration: Option<f64>,
    /// RK4 step, s (> 0); the last step is shortened if it does not divide the duration. A step
    /// beyond RK4's stable bound for the arm's damping is refused, with the bound.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    dt: f64,
    /// Output CSV: t, q1…qn (deg or m), qd1…qdn (deg/s or m/s), then for a planar arm
    /// tip_y_j, tip_z_j and for a URDF arm px_j, py_j, pz_j of every link point j = 1…n (the
    /// hand last), in m, at full precision; under track also tau1…taun, the torques applied
    /// (N m, N for prismatic joints). A file is replaced atomically (through a symbolic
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
    /// Computed-torque control of a trajectory of `drmap track`.
    Track,
}

/// Runs `drmap simulate`.
pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let model = args.robot.load()?;
    let n = model.n();
    let positions = |flag: &str, text: &str| -> anyhow::Result<Vec<f64>> {
        let v = csv::parse_numbers(text).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
        Ok(model.checked_from_user(flag, &v)?)
    };
    let policy = policy(&args, &model)?;
    let tracking = match &policy {
        Policy::Track(t) => Some(t.motion.clone()),
        _ => None,
    };
    let q0 = match (&args.q0, &tracking) {
        (Some(text), _) => positions("--q0", text)?,
        (None, Some(motion)) => motion.at(motion.t0).q,
        (None, None) => bail!("--q0 is required (the initial joint positions)"),
    };
    let qd0 = match (&args.qd0, &tracking) {
        (Some(text), _) => positions("--qd0", text)?,
        (None, Some(motion)) => motion.at(motion.t0).qd,
        (None, None) => vec![0.0; n],
    };
    let duration = match (args.duration, &tracking) {
        (Some(d), _) => d,
        (None, Some(motion)) => motion.end() - motion.t0,
        (None, None) => bail!("--duration is required (the simulated time, s)"),
    };
    let torques = tracking.is_some();
    let sim = Simulation::new(&model, &q0, &qd0, policy, duration, args.dt)?;
    let mut file = csv::create_output(&args.out)?;
    let io = |e: std::io::Error| drmap::Error::io(&args.out, e);
    writeln!(file, "{}", header(&model, torques).join(",")).map_err(io)?;
    let mut sim = sim;
    while let Some(sample) = sim.next() {
        drmap::interrupt::check()?;
        let sample = sample?;
        let tau = if torques {
            Some(sim.torque(&sample)?)
        } else {
            None
        };
        write_sample(&mut file, &model, &sample, tau.as_ref()).map_err(io)?;
    }
    file.commit()?;
    Ok(())
}

/// The policy and its parameters; the drm-push and track flags are refused with the other
/// policies.
fn policy(args: &SimulateArgs, model: &Model) -> anyhow::Result<Policy> {
    let push_flags = args.link.is_some() || args.dir.is_some() || args.hand_acc.is_some();
    let track_flags = args.traj.is_some() || args.kp.is_some() || args.kd.is_some();
    if track_flags && args.policy != PolicyName::Track {
        bail!("--traj, --kp and --kd apply to --policy track only");
    }
    match args.policy {
        PolicyName::Track => {
            if push_flags {
                bail!("--link, --dir and --hand-acc apply to --policy drm-push only");
            }
            let Some(file) = &args.traj else {
                bail!(
                    "--policy track follows a trajectory: give --traj TRAJ.csv (from drmap track)"
                );
            };
            let mut tracking = Tracking::read(file, model)?;
            if let Some(kp) = args.kp {
                tracking.kp = kp;
            }
            if let Some(kd) = args.kd {
                tracking.kd = kd;
            }
            Ok(Policy::Track(Box::new(tracking)))
        }
        PolicyName::Free | PolicyName::Hold | PolicyName::DrmPush => {
            // Policy::named checks the drm-push flags against the policy and the arm.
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
                _ => "drm-push",
            };
            Ok(Policy::named(
                name,
                args.link,
                dir.as_deref(),
                hand_acc.as_deref(),
                model,
            )?)
        }
    }
}
