//! URDF arms through the real binary: the presets and a file evaluate, simulate and map; every
//! class of bad URDF input ends in one `Error:` line naming the culprit, exit code 1, no file.

mod common;

use assert_cmd::Command;
use std::path::Path;

/// A valid 3-joint arm with a gripper finger off the chain; `{EXTRA}` is replaced by the case.
const ARM: &str = r#"<?xml version="1.0"?>
<!-- a test arm; <xacro:property name="x" value="1"/> left in a comment -->
<robot name="arm">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.1"/><mass value="2"/><inertia ixx="0.02" iyy="0.02" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://arm/meshes/l1.dae"/></geometry></visual>
  </link>
  <link name="l2">
    <inertial><origin xyz="0 0 0.15"/><mass value="1.5"/><inertia ixx="0.015" iyy="0.015" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="l3">
    <inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.008" iyy="0.008" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="hand">
    <inertial><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="finger">
    <inertial><mass value="0.05"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <dynamics damping="0.5" friction="0.2"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="l2"/><child link="l3"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" velocity="2"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="l3"/><child link="hand"/><origin xyz="0 0 0.2"/>
  </joint>
  <joint name="grip" type="prismatic">
    <parent link="hand"/><child link="finger"/><origin xyz="0 0.02 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04"/>
  </joint>
  <transmission name="t1"><joint name="shoulder"/></transmission>
  <gazebo reference="l1"><material>Gazebo/Grey</material></gazebo>
  {EXTRA}
</robot>
"#;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// Runs drmap with ARGS and `--out FILE`, asserts the one-line refusal naming every needle with
/// nothing written.
fn refused(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let stderr = common::refusal(args, &out);
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "{args:?}: {needle:?} not in {stderr}"
        );
    }
    assert!(!out.exists(), "{args:?} wrote a file");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

fn configs(dir: &Path) -> String {
    write(dir, "q.csv", "shoulder,q2,wrist\n10,20,30\n-10,200,-100\n")
}

#[test]
fn a_urdf_arm_evaluates_with_joint_names_and_limits() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = write(dir.path(), "arm.urdf", &ARM.replace("{EXTRA}", ""));
    let out = dir.path().join("out.csv");
    let output = Command::cargo_bin("drmap")
        .unwrap()
        .args([
            "eval",
            "--urdf",
            &urdf,
            "--tip",
            "hand",
            "--configs",
            &configs(dir.path()),
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    // a planar 3-joint arm in space: link 1's point moves on a circle (rank 1), link 2's keeps
    // its distance to the hand (rank 1)
    assert_eq!(&header[..3], ["shoulder", "q2", "wrist"]);
    for col in [
        "drmm_1",
        "drmm_2",
        "rmm_1",
        "drmsi",
        "manip_3",
        "reach_2",
        "within_limits",
    ] {
        assert!(header.contains(&col), "{col} not in {header:?}");
    }
    let row = |k: usize| -> Vec<&str> { lines[k].split(',').collect() };
    assert_eq!(row(1).last(), Some(&"1"));
    // 200° is within the continuous elbow, −100° outside the wrist's ±1.5 rad
    assert_eq!(row(2).last(), Some(&"0"));
    assert_eq!(lines.len(), 3);
}

#[test]
fn presets_simulate_and_map() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("traj.csv");
    Command::cargo_bin("drmap")
        .unwrap()
        .args([
            "simulate",
            "--preset",
            "panda",
            "--q0=0,-30,0,-120,0,100,45",
            "--policy",
            "drm-push",
            "--link",
            "3",
            "--dir",
            "0,0,1",
            "--duration",
            "0.02",
            "--dt",
            "1e-3",
        ])
        .arg("--out")
        .arg(&traj)
        .assert()
        .success();
    let text = std::fs::read_to_string(&traj).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("t,q1,") && header.ends_with("px_7,py_7,pz_7"),
        "{header}"
    );
    assert_eq!(text.lines().count(), 22);
    let out = dir.path().join("map");
    Command::cargo_bin("drmap")
        .unwrap()
        .args([
            "map",
            "--preset",
            "panda",
            "--axis",
            "q2=-100:100:5",
            "--axis",
            "q4=-180:0:4",
            "--set",
            "q6=90",
            "--index",
            "drmm",
            "--link",
            "3",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
    // auto: no hardware GPU here, so the CPU twin of the spatial closed form.
    assert_ne!(meta["backend"], "reference");
    assert_eq!(meta["robot"]["tip"], "panda_hand");
    assert_eq!(meta["maps"][0]["name"], "drmm_3");
    // q2 = −100…100° is inside the Panda's ±101°; q4 = −180° and 0° are outside its
    // −176…−4°: two of the four q4 columns, 10 cells, NaN and counted
    assert_eq!(meta["outside_limits"], 10);
    assert_eq!(meta["maps"][0]["stats"]["nan_count"], 10);
    assert_eq!(meta["axes"][1]["unit"], "deg");
}

#[test]
fn every_bad_urdf_is_refused_naming_the_culprit() {
    let dir = tempfile::tempdir().unwrap();
    let q = configs(dir.path());
    let good = ARM.replace("{EXTRA}", "");
    // (the file's text, the flags after it, what the message names)
    let cases: Vec<(String, Vec<&str>, Vec<&str>)> = vec![
        ("<robot><link name=\"a\"></robot>".into(), vec![], vec!["XML"]),
        (
            "<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\"><xacro:macro name=\"m\"/><bad></robot>".into(),
            vec![],
            vec!["xacro"],
        ),
        ("<model/>".into(), vec![], vec!["expected <robot>"]),
        (
            good.replace("<child link=\"l2\"/>", "<child link=\"l9\"/>"),
            vec!["--tip", "hand"],
            vec!["joint 'elbow'", "child link 'l9' is not defined", "line "],
        ),
        (
            good.replace("<parent link=\"l2\"/><child link=\"l3\"/>", "<parent link=\"base\"/><child link=\"l2\"/>"),
            vec!["--tip", "hand"],
            vec!["link 'l2' has two parents", "'elbow'", "'wrist'"],
        ),
        (
            good.replace("<parent link=\"base\"/><child link=\"l1\"/>", "<parent link=\"l3\"/><child link=\"l1\"/>"),
            vec!["--tip", "hand"],
            vec!["cycle"],
        ),
        (
            good.replace("name=\"elbow\" type=\"continuous\"", "name=\"elbow\" type=\"floating\""),
            vec!["--tip", "hand"],
            vec!["joint 'elbow'", "floating"],
        ),
        (
            good.replace("<limit lower=\"-1.5\"", "<mimic joint=\"elbow\"/><limit lower=\"-1.5\""),
            vec!["--tip", "hand"],
            vec!["joint 'wrist'", "mimic"],
        ),
        (
            good.replace("<mass value=\"1.5\"/>", "<mass value=\"-1.5\"/>"),
            vec!["--tip", "hand"],
            vec!["link 'l2'", "negative"],
        ),
        (
            good.replace("<mass value=\"1.5\"/>", "<mass value=\"0\"/>"),
            vec!["--tip", "hand"],
            vec!["link 'l2'", "mass 0 with a non-zero inertia"],
        ),
        (
            good.replace("ixx=\"0.015\" iyy=\"0.015\" izz=\"0.003\"", "ixx=\"0.015\" iyy=\"-0.015\" izz=\"0.003\""),
            vec!["--tip", "hand"],
            vec!["link 'l2'", "not positive semi-definite"],
        ),
        (
            good.replace("ixx=\"0.015\" iyy=\"0.015\" izz=\"0.003\"", "ixx=\"0.001\" iyy=\"0.001\" izz=\"0.01\""),
            vec!["--tip", "hand"],
            vec!["link 'l2'", "triangle inequality"],
        ),
        (
            good.replace("<mass value=\"2\"/>", "<mass value=\"nan\"/>"),
            vec!["--tip", "hand"],
            vec!["link 'l1'", "finite"],
        ),
        (
            good.replace("<axis xyz=\"0 1 0\"/>\n    <dynamics", "<axis xyz=\"0 0 0\"/>\n    <dynamics"),
            vec!["--tip", "hand"],
            vec!["joint 'elbow'", "axis (0, 0, 0) is zero"],
        ),
        (good.clone(), vec!["--tip", "l1"], vec!["1 movable joint", "at least 2"]),
        (
            good.replace(
                "{EXTRA}",
                "",
            )
            .replace(
                "<transmission",
                "<link name=\"camera\"/><joint name=\"cam\" type=\"fixed\"><parent link=\"l1\"/><child link=\"camera\"/></joint><transmission",
            ),
            vec![],
            vec!["--tip", "branches", "finger", "camera"],
        ),
        (good.clone(), vec!["--tip", "nowhere"], vec!["--tip", "no link named 'nowhere'"]),
        (good.clone(), vec!["--tip", "hand", "--base", "l2", "--lock", "grip"], vec!["--lock 'grip'", "NAME=VALUE"]),
        (good.clone(), vec!["--tip", "hand", "--lock", "elbow=3"], vec!["--lock elbow", "on the chain"]),
        (good.clone(), vec!["--tip", "hand", "--lock", "thumb=3"], vec!["--lock", "no joint named 'thumb'"]),
        (good.clone(), vec!["--tip", "hand", "--task", "orientation"], vec!["--task 'orientation'"]),
        (
            // a joint that moves no mass: the elbow's bodies all massless
            good.replace("<mass value=\"1.5\"/><inertia ixx=\"0.015\" iyy=\"0.015\" izz=\"0.003\"", "<mass value=\"0\"/><inertia ixx=\"0\" iyy=\"0\" izz=\"0\"")
                .replace("<mass value=\"1\"/><inertia ixx=\"0.008\" iyy=\"0.008\" izz=\"0.002\"", "<mass value=\"0\"/><inertia ixx=\"0\" iyy=\"0\" izz=\"0\"")
                .replace("<mass value=\"0.3\"/><inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\"", "<mass value=\"0\"/><inertia ixx=\"0\" iyy=\"0\" izz=\"0\"")
                .replace("<mass value=\"0.05\"/><inertia ixx=\"0.0001\" iyy=\"0.0001\" izz=\"0.0001\"", "<mass value=\"0\"/><inertia ixx=\"0\" iyy=\"0\" izz=\"0\""),
            vec!["--tip", "hand"],
            vec!["joint 'elbow' moves no mass", "M is singular"],
        ),
    ];
    for (k, (text, flags, needles)) in cases.iter().enumerate() {
        let urdf = write(dir.path(), &format!("case{k}.urdf"), text);
        let mut args = vec!["eval", "--urdf", urdf.as_str(), "--configs", q.as_str()];
        args.extend(flags.iter().copied());
        let mut needles = needles.clone();
        if !needles.iter().any(|n| n.starts_with("--")) {
            needles.push(urdf.as_str());
        }
        refused(&args, &needles);
        std::fs::remove_file(&urdf).unwrap();
    }
    // 13 joints: more than drmap handles
    let mut long = String::from("<robot name=\"long\"><link name=\"l0\"/>");
    for k in 1..=13 {
        long += &format!(
            "<link name=\"l{k}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\"/></inertial></link>\
             <joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{k}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"{}\"/><limit lower=\"-1\" upper=\"1\"/></joint>",
            k - 1,
            if k % 2 == 0 { "0 1 0" } else { "1 0 0" }
        );
    }
    long += "</robot>";
    let urdf = write(dir.path(), "long.urdf", &long);
    refused(
        &["eval", "--urdf", &urdf, "--configs", &q],
        &["13 movable joints", "at most 12"],
    );
    std::fs::remove_file(&urdf).unwrap();
    std::fs::remove_file(&q).unwrap();
    // planar arms refuse the URDF flags
    let q = configs(dir.path());
    refused(
        &["eval", "--preset", "paper", "--tip", "x", "--configs", &q],
        &["apply to URDF arms"],
    );
    std::fs::remove_file(&q).unwrap();
}

#[test]
fn a_stiff_wrist_is_refused_with_its_stable_step() {
    // A wrist of 1e−4 kg m² with 3 N m s/rad of damping: RK4 at 1 ms would diverge.
    let dir = tempfile::tempdir().unwrap();
    let stiff = ARM
        .replace("{EXTRA}", "")
        .replace(
            "<limit lower=\"-1.5\" upper=\"1.5\" velocity=\"2\"/>",
            "<limit lower=\"-1.5\" upper=\"1.5\" velocity=\"2\"/><dynamics damping=\"3\"/>",
        )
        .replace(
            "<mass value=\"1\"/><inertia ixx=\"0.008\" iyy=\"0.008\" izz=\"0.002\"",
            "<mass value=\"0.01\"/><inertia ixx=\"0.0001\" iyy=\"0.0001\" izz=\"0.0001\"",
        )
        .replace(
            "<origin xyz=\"0 0 0.1\"/><mass value=\"0.01\"",
            "<origin xyz=\"0 0 0\"/><mass value=\"0.01\"",
        )
        .replace("<mass value=\"0.3\"/>", "<mass value=\"0.001\"/>")
        .replace("<mass value=\"0.05\"/>", "<mass value=\"0.0001\"/>")
        .replace(
            "ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\"",
            "ixx=\"0.00001\" iyy=\"0.00001\" izz=\"0.00001\"",
        );
    let urdf = write(dir.path(), "stiff.urdf", &stiff);
    std::fs::remove_file(dir.path().join("q.csv")).ok();
    refused(
        &[
            "simulate",
            "--urdf",
            &urdf,
            "--tip",
            "hand",
            "--q0=10,20,30",
            "--policy",
            "free",
            "--duration",
            "0.1",
            "--dt",
            "1e-3",
        ],
        &["beyond RK4's stable step", "use --dt"],
    );
    // a step below the bound runs and stays finite
    let traj = dir.path().join("t.csv");
    Command::cargo_bin("drmap")
        .unwrap()
        .args([
            "simulate",
            "--urdf",
            &urdf,
            "--tip",
            "hand",
            "--q0=10,20,30",
            "--policy",
            "free",
            "--duration",
            "0.01",
            "--dt",
            "1e-5",
        ])
        .arg("--out")
        .arg(&traj)
        .assert()
        .success();
    let text = std::fs::read_to_string(&traj).unwrap();
    assert!(!text.contains("NaN") && text.lines().count() == 1002);
}
