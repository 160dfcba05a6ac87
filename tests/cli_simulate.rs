//! `drmap simulate` driven through the real binary: the paper's §3.2 push keeps the hand and
//! lifts link 2, the free frictionless arm conserves energy, `hold` holds, bad arguments fail.

use assert_cmd::Command;
use drmap::algorithm::{Frames, energy};
use drmap::model::planar::Robot;
use std::path::Path;

fn drmap() -> Command {
    Command::cargo_bin("drmap").unwrap()
}

/// A trajectory CSV: its header and its rows of numbers.
struct Traj {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Traj {
    fn read(path: &Path) -> Traj {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|s| s.parse().unwrap()).collect())
            .collect();
        Traj { header, rows }
    }

    fn col(&self, name: &str) -> Vec<f64> {
        let c = self.header.iter().position(|h| h == name).unwrap();
        self.rows.iter().map(|r| r[c]).collect()
    }

    /// (q, q̇) of row k in rad and rad/s, for an arm of n links.
    fn state(&self, k: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
        let r = &self.rows[k];
        let q = r[1..=n].iter().map(|d| d.to_radians()).collect();
        let qd = r[n + 1..=2 * n].iter().map(|d| d.to_radians()).collect();
        (q, qd)
    }
}

/// The paper's slice at q2 = 90°, q4 = 130°: q1 = −q2/2, q3 = −(q2 + q4)/2.
const PAPER_Q0: &str = "-45,90,-110,130";

fn simulate(dir: &Path, args: &[&str]) -> Traj {
    let out = dir.join("traj.csv");
    let output = drmap()
        .arg("simulate")
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{args:?}: {output:?}");
    Traj::read(&out)
}

#[test]
fn drm_push_keeps_the_hand_and_lifts_the_tip_of_link_2() {
    let dir = tempfile::tempdir().unwrap();
    let t = simulate(
        dir.path(),
        &[
            "--preset",
            "paper",
            "--q0",
            PAPER_Q0,
            "--policy",
            "drm-push",
            "--link",
            "2",
            "--dir",
            "0,1",
            "--duration",
            "0.2",
            "--dt",
            "1e-3",
        ],
    );
    let mut header = vec!["t".to_string()];
    header.extend((1..=4).map(|i| format!("q{i}")));
    header.extend((1..=4).map(|i| format!("qd{i}")));
    for j in 1..=4 {
        header.extend([format!("tip_y_{j}"), format!("tip_z_{j}")]);
    }
    assert_eq!(t.header, header);
    assert_eq!(t.rows.len(), 201);
    let time = t.col("t");
    assert_eq!(time[0], 0.0);
    assert!((time[200] - 0.2).abs() < 1e-15);
    // the start is the paper's configuration: the tips of links 2 and 4 on the z axis
    assert!(t.col("tip_y_2")[0].abs() < 1e-15 && t.col("tip_y_4")[0].abs() < 1e-15);
    let (hy, hz) = (t.col("tip_y_4"), t.col("tip_z_4"));
    for k in 0..t.rows.len() {
        let d = (hy[k] - hy[0]).hypot(hz[k] - hz[0]);
        assert!(d < 1e-6, "the hand moved {d} m at t = {}", time[k]);
    }
    let z2 = t.col("tip_z_2");
    let lift = z2[200] - z2[0];
    // reach_2(z) ≈ 2.7 m/s² here: about ½·2.7·0.2² ≈ 0.05 m
    assert!(lift > 0.02, "link 2 rose only {lift} m");
    assert!(z2.windows(2).all(|w| w[1] >= w[0]), "link 2 went down");
    // the tip columns are the kinematics of the angle columns
    let robot = Robot::preset("paper").unwrap().model().unwrap();
    let (q, _) = t.state(200, 4);
    let frames = Frames::new(&robot, &q);
    assert!((frames.point(&robot, 2).z - z2[200]).abs() < 1e-12);
    // under gravity compensation alone link 2 stays: the lift is the push's
    let held = simulate(
        dir.path(),
        &[
            "--preset",
            "paper",
            "--q0",
            PAPER_Q0,
            "--policy",
            "hold",
            "--duration",
            "0.2",
            "--dt",
            "1e-3",
        ],
    );
    assert!((held.col("tip_z_2")[200] - z2[0]).abs() < 1e-12);
}

#[test]
fn free_arm_without_friction_conserves_energy() {
    let dir = tempfile::tempdir().unwrap();
    let robot_file = dir.path().join("frictionless.toml");
    let mut robot = Robot::preset("paper").unwrap();
    for l in &mut robot.links {
        l.friction = 0.0;
    }
    std::fs::write(&robot_file, robot.to_toml()).unwrap();
    let t = simulate(
        dir.path(),
        &[
            "--robot",
            robot_file.to_str().unwrap(),
            "--q0",
            "20,-30,45,10",
            "--qd0",
            "30,-60,40,90",
            "--policy",
            "free",
            "--duration",
            "0.5",
            "--dt",
            "1e-4",
        ],
    );
    assert_eq!(t.rows.len(), 5001);
    let (q0, qd0) = t.state(0, 4);
    let model = robot.model().unwrap();
    let e0 = energy(&model, &q0, &qd0);
    assert!(e0 > 1.0, "{e0}");
    let mut worst: f64 = 0.0;
    for k in 0..t.rows.len() {
        let (q, qd) = t.state(k, 4);
        worst = worst.max(((energy(&model, &q, &qd) - e0) / e0).abs());
    }
    // RK4 at 1e-4 s keeps it to ~1e-13; 1e-9 (tighter than the 1e-6 asked) also catches a CSV
    // that rounds its angles (six decimals of a degree already give ~1e-8).
    assert!(worst < 1e-9, "relative energy error {worst}");
    // and it really moved: the energy went between kinetic and potential
    let (q, qd) = t.state(5000, 4);
    assert!((q[0] - q0[0]).abs() > 0.1);
    let kinetic = |q: &[f64], qd: &[f64]| energy(&model, q, qd) - energy(&model, q, &[0.0; 4]);
    assert!((kinetic(&q, &qd) - kinetic(&q0, &qd0)).abs() > 1e-2 * e0);
    // with the preset's friction the same start loses energy
    let lossy = simulate(
        dir.path(),
        &[
            "--preset",
            "paper",
            "--q0",
            "20,-30,45,10",
            "--qd0",
            "30,-60,40,90",
            "--policy",
            "free",
            "--duration",
            "0.5",
            "--dt",
            "1e-4",
        ],
    );
    let (q, qd) = lossy.state(5000, 4);
    assert!(energy(&model, &q, &qd) < e0 - 1e-3);
}

#[test]
fn hold_from_rest_stays_at_rest_and_free_falls() {
    let dir = tempfile::tempdir().unwrap();
    let args = |policy| {
        vec![
            "--preset",
            "paper",
            "--q0",
            PAPER_Q0,
            "--policy",
            policy,
            "--duration",
            "0.3",
            "--dt",
            "1e-3",
        ]
    };
    let held = simulate(dir.path(), &args("hold"));
    let first = held.rows[0].clone();
    for row in &held.rows {
        for c in 1..row.len() {
            assert!((row[c] - first[c]).abs() < 1e-9, "{row:?}");
        }
    }
    assert_eq!(&first[1..5], &[-45.0, 90.0, -110.0, 130.0]);
    let fell = simulate(dir.path(), &args("free"));
    let z4 = fell.col("tip_z_4");
    assert!(z4[0] - z4[z4.len() - 1] > 0.01, "the free arm did not fall");
}

#[test]
fn bad_arguments_fail_clearly_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let base = ["simulate", "--preset", "paper", "--out", "traj.csv"];
    let ok = ["--q0", PAPER_Q0, "--duration", "0.1", "--dt", "1e-3"];
    let cases: [(&[&str], &[&str]); 14] = [
        (
            &[
                "--q0",
                "10,20,30",
                "--policy",
                "free",
                "--duration",
                "1",
                "--dt",
                "1e-3",
            ],
            &["--q0", "3 values", "4 joints"],
        ),
        (
            &[
                "--q0",
                "10,20,x,40",
                "--policy",
                "free",
                "--duration",
                "1",
                "--dt",
                "1e-3",
            ],
            &["--q0", "'x'"],
        ),
        (
            &[
                "--q0",
                "1,2,3,4",
                "--qd0",
                "1,2",
                "--policy",
                "free",
                "--duration",
                "1",
                "--dt",
                "1",
            ],
            &["--qd0", "2 values"],
        ),
        (
            &[
                "--q0",
                PAPER_Q0,
                "--policy",
                "free",
                "--duration",
                "1",
                "--dt",
                "0",
            ],
            &["dt", "> 0"],
        ),
        (
            &[
                "--q0",
                PAPER_Q0,
                "--policy",
                "free",
                "--duration",
                "1",
                "--dt",
                "-1e-3",
            ],
            &["dt", "> 0"],
        ),
        (
            &[
                "--q0",
                PAPER_Q0,
                "--policy",
                "free",
                "--duration",
                "-1",
                "--dt",
                "1e-3",
            ],
            &["duration"],
        ),
        (
            &[
                "--q0",
                PAPER_Q0,
                "--policy",
                "free",
                "--duration",
                "1e6",
                "--dt",
                "1e-3",
            ],
            &["steps", "10000000"],
        ),
        (
            &[
                "--q0",
                PAPER_Q0,
                "--policy",
                "free",
                "--duration",
                "nan",
                "--dt",
                "1e-3",
            ],
            &["duration"],
        ),
        (&["--policy", "drm-push", "--link", "0"], &["link 0", "1…3"]),
        (&["--policy", "drm-push", "--link", "4"], &["link 4", "1…3"]),
        (&["--policy", "drm-push", "--dir", "0,0"], &["dir"]),
        (
            &["--policy", "drm-push", "--dir", "1"],
            &["--dir", "two numbers"],
        ),
        (
            &["--policy", "drm-push", "--hand-acc", "1,inf"],
            &["--hand-acc"],
        ),
        (&["--policy", "hold", "--link", "2"], &["drm-push only"]),
    ];
    for (k, (extra, needles)) in cases.iter().enumerate() {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra.iter());
        if k >= 8 {
            args.extend(ok);
        }
        let output = drmap()
            .current_dir(dir.path())
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(stderr.starts_with("Error:"), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        for needle in *needles {
            assert!(
                stderr.contains(needle),
                "{args:?}: {needle:?} not in {stderr}"
            );
        }
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?}: left a file"
        );
    }
    // an unwritable output path
    let output = drmap()
        .args(["simulate", "--preset", "paper", "--policy", "free"])
        .args(ok)
        .args(["--out", "/nonexistent/dir/traj.csv"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("Error:") && stderr.contains("/nonexistent/dir/traj.csv"));
}
