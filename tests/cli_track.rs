//! `drmap track`, `eval --gradient` and `simulate --policy track` through the real binary:
//! the files they write, what is in them, and the one-line refusals of bad input that leave
//! nothing written.

use assert_cmd::Command;
use drmap::algorithm::Frames;
use drmap::model::planar::Robot;
use std::path::{Path, PathBuf};

fn drmap() -> Command {
    Command::cargo_bin("drmap").unwrap()
}

/// A CSV of numbers: its header and rows.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|s| s.parse().unwrap()).collect())
            .collect();
        Table { header, rows }
    }

    fn col(&self, name: &str) -> Vec<f64> {
        let c = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[c]).collect()
    }
}

/// The paper arm's hand at q (degrees), (y, z).
fn hand(q_deg: &[f64]) -> (f64, f64) {
    let model = Robot::preset("paper").unwrap().model().unwrap();
    let q: Vec<f64> = q_deg.iter().map(|x| x.to_radians()).collect();
    let p = Frames::new(&model, &q).hand.translation.vector;
    (p.y, p.z)
}

const Q0: &str = "-15,30,-60,100";

/// A straight path of the paper arm's hand from its position at Q0, `samples` samples 0.02 s
/// apart, moving (dy, dz) in all; `edit` may change the text before it is written.
fn line(dir: &Path, samples: usize, dy: f64, dz: f64) -> PathBuf {
    let (y, z) = hand(&[-15.0, 30.0, -60.0, 100.0]);
    let mut text = String::from("t,y,z\n");
    for k in 0..samples {
        let s = k as f64 / (samples - 1) as f64;
        text += &format!("{},{},{}\n", k as f64 * 0.02, y + dy * s, z + dz * s);
    }
    let path = dir.join("path.csv");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn track_writes_each_methods_trajectory_and_the_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let path = line(dir.path(), 41, 0.1, -0.15);
    let out = dir.path().join("traj.csv");
    let output = drmap()
        .args(["track", "--preset", "paper", "--objective", "drmm:2"])
        .arg("--path")
        .arg(&path)
        .args([
            "--q0",
            Q0,
            "--method",
            "pinv,gradient,global",
            "--png",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let stderr = String::from_utf8_lossy(&output.stderr);
    // one summary line per method, global's with its grid and its refinement
    assert_eq!(stderr.lines().count(), 3, "{stderr}");
    assert!(
        stderr.contains("grid 180 values × 2 redundant joint(s)"),
        "{stderr}"
    );
    assert!(stderr.contains("refinement raised the mean"), "{stderr}");
    let mut means = Vec::new();
    for m in ["pinv", "gradient", "global"] {
        let t = Table::read(&dir.path().join(format!("traj_{m}.csv")));
        assert_eq!(
            t.header,
            ["t", "q1", "q2", "q3", "q4", "objective", "hand_error"]
        );
        assert_eq!(t.rows.len(), 41);
        // the hand by forward kinematics of the written angles is on the path
        let path_t = Table::read(&path);
        for (k, row) in t.rows.iter().enumerate() {
            let (y, z) = hand(&row[1..5]);
            let off = ((y - path_t.col("y")[k]).powi(2) + (z - path_t.col("z")[k]).powi(2)).sqrt();
            assert!(off < 1e-6, "{m} sample {k}: {off}");
            assert!(row[6] < 1e-6 && (row[6] - off).abs() < 1e-9);
            assert_eq!(row[0], path_t.col("t")[k]);
        }
        let w = t.col("objective");
        means.push(w.iter().sum::<f64>() / w.len() as f64);
    }
    assert!(means[1] > means[0] && means[2] >= means[1], "{means:?}");
    for tag in ["objective", "arm"] {
        let img = image::open(dir.path().join(format!("traj_{tag}.png"))).unwrap();
        assert!(img.width() > 600 && img.height() > 300, "{tag}");
    }
    // the summary as JSON
    let output = drmap()
        .args([
            "track",
            "--preset",
            "paper",
            "--objective",
            "drmm:2",
            "--json",
            "-q",
        ])
        .arg("--path")
        .arg(&path)
        .args(["--q0", Q0, "--method", "gradient,pinv", "--out"])
        .arg(dir.path().join("j.csv"))
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["objective"], "drmm_2");
    assert_eq!(json["methods"][0]["method"], "gradient");
    assert!((json["methods"][1]["mean"].as_f64().unwrap() - means[0]).abs() < 1e-12);
    assert!(json["methods"][0]["gain"].as_f64().unwrap() > 0.0);
    // one method to standard output
    let output = drmap()
        .args([
            "track",
            "--preset",
            "paper",
            "--objective",
            "rmm:1",
            "--quiet",
        ])
        .arg("--path")
        .arg(&path)
        .args(["--q0", Q0, "--method", "pinv"])
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let text = String::from_utf8(output.stdout).unwrap();
    assert!(text.starts_with("t,q1,q2,q3,q4,objective,hand_error\n"));
    assert_eq!(text.lines().count(), 42);
    assert!(output.stderr.is_empty());
}

/// Runs `drmap track` with `args` into an empty folder and checks that it fails with one line
/// on stderr containing every part of `expected`, and writes nothing.
fn refused(args: &[&str], path_text: &str, expected: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("path.csv");
    std::fs::write(&path, path_text).unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = drmap()
        .arg("track")
        .args(args)
        .arg("--path")
        .arg(&path)
        .arg("--png")
        .arg("--out")
        .arg(out.join("traj.csv"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1), "{args:?}: {output:?}");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("Error: "), "{stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{args:?}: expected {e:?} in {stderr}");
    }
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        0,
        "{args:?} wrote files"
    );
}

/// The text of a path: the paper arm's line, with row `bad` replaced by `row` where given.
fn path_text(samples: usize, change: Option<(usize, String)>) -> String {
    let (y, z) = hand(&[-15.0, 30.0, -60.0, 100.0]);
    let mut text = String::from("t,y,z\n");
    for k in 0..samples {
        let s = k as f64 / (samples - 1) as f64;
        let row = match &change {
            Some((bad, row)) if *bad == k => row.clone(),
            _ => format!("{},{},{}", k as f64 * 0.02, y + 0.1 * s, z - 0.15 * s),
        };
        text += &row;
        text += "\n";
    }
    text
}

#[test]
fn bad_input_is_refused_in_one_line_and_nothing_is_written() {
    let paper = ["--preset", "paper", "--objective", "drmm:2", "--q0", Q0];
    // a sample beyond reach: which one, and how far
    for method in ["pinv", "gradient", "global"] {
        refused(
            &[&paper[..], &["--method", method]].concat(),
            &path_text(20, Some((6, "0.12,0.1,1.3".into()))),
            &[
                "sample 7 (line 8, t = 0.12 s)",
                "the arm reaches from 0.000000 to 1.200000 m",
            ],
        );
    }
    // the first point is not the hand of q0: how far off
    refused(
        &[
            "--preset",
            "paper",
            "--objective",
            "drmm:2",
            "--q0",
            "-15,30,-60,101",
        ],
        &path_text(20, None),
        &[
            "--q0 puts the hand at",
            "m from the path's first point",
            "sample 1 (line 2",
        ],
    );
    let (y, z) = hand(&[-15.0, 30.0, -60.0, 101.0]);
    let (y0, z0) = hand(&[-15.0, 30.0, -60.0, 100.0]);
    let off = ((y - y0).powi(2) + (z - z0).powi(2)).sqrt();
    refused(
        &[
            "--preset",
            "paper",
            "--objective",
            "drmm:2",
            "--q0",
            "-15,30,-60,101",
        ],
        &path_text(20, None),
        &[&format!("{off:.6e} m")],
    );
    // a time step that is not fixed
    refused(
        &paper,
        &path_text(20, Some((9, "0.185,0.0,0.9".into()))),
        &["line 11", "time step", "fixed step"],
    );
    // an objective of a link the arm does not have
    refused(
        &["--preset", "paper", "--objective", "drmm:4", "--q0", Q0],
        &path_text(20, None),
        &["drmm_4 does not exist"],
    );
    refused(
        &["--preset", "paper", "--objective", "manip:5", "--q0", Q0],
        &path_text(20, None),
        &["link 5 does not exist: the arm has links 1…4"],
    );
    refused(
        &[
            "--preset",
            "panda",
            "--objective",
            "drmm:1",
            "--q0",
            "0,-45,0,-135,0,90,45",
        ],
        "t,x,y,z\n0,0,0,0\n0.1,0,0,0\n",
        &["drmm_1 does not exist", "generic rank of link 1 is 0"],
    );
    // a spatial path that leaves the arm's reach: where
    let panda_hand = "0.30689056659294106,0,0.5902820523028391";
    refused(
        &[
            "--preset",
            "panda",
            "--objective",
            "manip:7",
            "--q0",
            "0,-45,0,-135,0,90,45",
        ],
        &format!("t,x,y,z\n0,{panda_hand}\n0.1,{panda_hand}\n0.2,3,0,0.59\n"),
        &["cannot follow the path from sample 2 (line 3, t = 0.1 s) to sample 3 (line 4"],
    );
    // global is for planar arms
    refused(
        &[
            "--preset",
            "panda",
            "--objective",
            "manip:7",
            "--method",
            "global",
        ],
        "t,x,y,z\n0,0.3,0,0.5\n0.1,0.3,0,0.5\n",
        &["global", "planar"],
    );
    // a spatial path file for a planar arm, and pinv without a start
    refused(
        &paper,
        "t,x,y,z\n0,0,0.1,0.5\n0.1,0,0.1,0.5\n",
        &["column 'x'"],
    );
    refused(
        &[
            "--preset",
            "paper",
            "--objective",
            "drmm:2",
            "--method",
            "pinv",
        ],
        &path_text(20, None),
        &["--method pinv starts at --q0"],
    );
}

#[test]
fn eval_gradient_columns_are_the_slopes_of_the_index_columns() {
    let dir = tempfile::tempdir().unwrap();
    let h = 1e-4; // degrees
    let q = [-15.0, 30.0, -60.0, 100.0];
    let mut text = String::from("q1,q2,q3,q4\n");
    for k in 0..4 {
        for s in [h, -h] {
            let mut x = q;
            x[k] += s;
            text += &format!("{},{},{},{}\n", x[0], x[1], x[2], x[3]);
        }
    }
    text += &format!("{},{},{},{}\n", q[0], q[1], q[2], q[3]);
    let configs = dir.path().join("q.csv");
    std::fs::write(&configs, text).unwrap();
    let out = dir.path().join("out.csv");
    let output = drmap()
        .args(["eval", "--preset", "paper", "--gradient", "--configs"])
        .arg(&configs)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let t = Table::read(&out);
    let names: Vec<String> = t
        .header
        .iter()
        .filter(|h| !h.starts_with('q') && !h.starts_with("d_"))
        .cloned()
        .collect();
    assert!(names.contains(&"drmm_2".to_string()) && names.contains(&"reach_3".to_string()));
    for name in &names {
        let v = t.col(name);
        for k in 0..4 {
            let slope = t.col(&format!("d_{name}_d_q{}", k + 1))[8];
            let fd = (v[2 * k] - v[2 * k + 1]) / (2.0 * h);
            let scale = v[8].abs().max(slope.abs()) * 0.01745;
            assert!(
                (slope - fd).abs() <= 1e-5 * scale.max(1e-9),
                "{name} q{}: {slope} vs {fd}",
                k + 1
            );
        }
    }
}

#[test]
fn simulate_track_follows_the_tracked_path_and_writes_the_torques() {
    let dir = tempfile::tempdir().unwrap();
    let path = line(dir.path(), 101, 0.25, -0.35);
    let traj = dir.path().join("traj.csv");
    let output = drmap()
        .args([
            "track",
            "--preset",
            "paper",
            "--objective",
            "drmm:2",
            "--q0",
            Q0,
        ])
        .arg("--path")
        .arg(&path)
        .arg("--out")
        .arg(&traj)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let sim = dir.path().join("sim.csv");
    let output = drmap()
        .args([
            "simulate", "--preset", "paper", "--policy", "track", "--dt", "0.001",
        ])
        .arg("--traj")
        .arg(&traj)
        .arg("--out")
        .arg(&sim)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let s = Table::read(&sim);
    let p = Table::read(&path);
    assert_eq!(s.header.last().unwrap(), "tau4");
    // 2 s at 1 ms: the trajectory's span
    assert_eq!(s.rows.len(), 2001);
    let (py, pz) = (p.col("y"), p.col("z"));
    let (hy, hz) = (s.col("tip_y_4"), s.col("tip_z_4"));
    let mut worst: f64 = 0.0;
    for (y, z) in hy.iter().zip(&hz) {
        let d = (0..py.len() - 1)
            .map(|k| {
                let (ay, az, by, bz) = (py[k], pz[k], py[k + 1], pz[k + 1]);
                let (dy, dz) = (by - ay, bz - az);
                let u = (((y - ay) * dy + (z - az) * dz) / (dy * dy + dz * dz)).clamp(0.0, 1.0);
                ((ay + u * dy - y).powi(2) + (az + u * dz - z).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d);
    }
    assert!(worst < 1e-4, "the hand leaves the path by {worst} m");
    // the torques hold the arm up: near g(q) plus what the motion needs, never zero
    let tau2 = s.col("tau2");
    assert!(
        tau2.iter().all(|x| x.is_finite() && x.abs() > 0.1),
        "{:?}",
        &tau2[..3]
    );
    // track flags need the track policy, and the policy needs a trajectory
    let output = drmap()
        .args([
            "simulate", "--preset", "paper", "--policy", "track", "--dt", "0.001",
        ])
        .arg("--out")
        .arg(dir.path().join("x.csv"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("--traj"));
    assert!(!dir.path().join("x.csv").exists());
}
