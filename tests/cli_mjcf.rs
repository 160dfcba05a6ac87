//! MJCF arms (and xacro files) through the real binary: the Menagerie Panda preset and a file
//! evaluate and map, armature agrees between the fast paths and the reference, and every class of
//! refused MJCF input ends in one `Error:` line naming the file, the line and the element, exit
//! code 1, no file written. (MuJoCo itself is the oracle in python/tests/test_mujoco.py.)

mod common;

use assert_cmd::Command;
use std::path::Path;

/// A valid arm: three hinges (the wrist of class `wrist`, with armature) and a slide finger off
/// the chain; `{L2}` is link 2's inertia, `{L2J}` more of its joints, `{HAND}` more of the
/// hand's content, `{TOP}` more sections.
const ARM: &str = r#"<mujoco model="arm">
  <compiler angle="radian"/>
  <default>
    <joint damping="0.5" axis="0 1 0"/>
    <default class="wrist"><joint armature="0.01" range="-1.5 1.5"/></default>
  </default>
  <worldbody>
    <body name="base">
      <geom type="cylinder" size="0.05 0.05" mass="3"/>
      <body name="l1" pos="0 0 0.2">
        <joint name="shoulder" range="-2 2"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.04" density="1200"/>
        <body name="l2" pos="0 0 0.3">
          <joint name="elbow"/>{L2J}
          {L2}
          <body name="l3" pos="0 0 0.3">
            <joint name="wrist" class="wrist"/>
            <inertial pos="0 0 0.1" mass="1" diaginertia="0.008 0.008 0.002"/>
            <body name="hand" pos="0 0 0.2">
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.001 0.001 0.001"/>
              <site name="tool" pos="0 0 0.05"/>
              <body name="finger" pos="0 0.02 0.05">
                <joint name="grip" type="slide" range="0 0.04"/>
                <inertial pos="0 0 0" mass="0.05" diaginertia="1e-4 1e-4 1e-4"/>
              </body>
              {HAND}
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  {TOP}
</mujoco>
"#;

const L2: &str = r#"<inertial pos="0 0 0.15" mass="1.5" diaginertia="0.015 0.015 0.003"/>"#;

/// The arm with its placeholders filled.
fn arm(l2: &str, l2j: &str, hand: &str, top: &str) -> String {
    ARM.replace("{L2J}", l2j)
        .replace("{L2}", l2)
        .replace("{HAND}", hand)
        .replace("{TOP}", top)
}

fn valid() -> String {
    arm(L2, "", "", "")
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn configs(dir: &Path) -> String {
    write(
        dir,
        "q.csv",
        "shoulder,elbow,wrist\n10,20,30\n-10,200,-100\n",
    )
}

fn drmap() -> Command {
    Command::cargo_bin("drmap").unwrap()
}

/// `eval` of `text` (written as `arm.xml`) with `args`: asserts the one-line refusal naming the
/// file and every needle, with nothing written.
fn refused(text: &str, args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "arm.xml", text);
    let q = configs(dir.path());
    let out = dir.path().join("out.csv");
    let mut all = vec!["eval", "--mjcf", file.as_str(), "--configs", q.as_str()];
    all.extend(args);
    let stderr = common::refusal(&all, &out);
    for needle in needles {
        assert!(stderr.contains(needle), "{needle:?} not in {stderr}");
    }
    assert!(!out.exists(), "{needles:?}: wrote a file");
}

/// A refusal of the arm at `--tip hand` that names arm.xml, the line and the needles.
fn refused_at(text: &str, needles: &[&str]) {
    let mut all = vec!["arm.xml", "line "];
    all.extend_from_slice(needles);
    refused(text, &["--tip", "hand"], &all);
}

#[test]
fn an_mjcf_arm_evaluates_with_joint_names_limits_and_a_site_as_the_hand() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "arm.xml", &valid());
    let out = dir.path().join("out.csv");
    let output = drmap()
        .args(["eval", "--mjcf", &file, "--tip", "tool"])
        .args(["--configs", &configs(dir.path())])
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
    for col in ["drmm_1", "drmm_2", "manip_3", "dynmanip_3", "within_limits"] {
        assert!(header.contains(&col), "{col} not in {header:?}");
    }
    // 200° is a continuous elbow; −100° is outside the wrist's ±1.5 rad
    assert_eq!(lines[1].split(',').next_back(), Some("1"));
    assert_eq!(lines[2].split(',').next_back(), Some("0"));
}

#[test]
fn the_menagerie_panda_preset_evaluates_and_maps_on_the_fast_path_with_its_armature() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map");
    drmap()
        .args(["map", "--preset", "panda-mjcf", "--axis", "q2=-100:100:5"])
        .args([
            "--axis",
            "q4=-170:-10:4",
            "--set",
            "q6=90",
            "--index",
            "drmm",
        ])
        .args(["--link", "3"])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
    assert_ne!(meta["backend"], "reference");
    assert_eq!(meta["robot"]["tip"], "hand");
    assert_eq!(meta["robot"]["mjcf"], "preset panda-mjcf");
    // the check of the fast paths against the reference passes: armature is in both Ms
    for backend in ["cpu", "gpu"] {
        if backend == "gpu" && std::env::var_os("DRMAP_REQUIRE_GPU").is_none() {
            // without a (software) GPU the GPU half is left to CI, which requires one
            let probe = drmap()
                .args(["check", "--preset", "panda-mjcf", "--axis", "q2=0:10:2"])
                .args(["--backend", "gpu", "--index", "drmm", "--link", "3"])
                .output()
                .unwrap();
            if String::from_utf8_lossy(&probe.stderr).contains("no compatible GPU adapter") {
                continue;
            }
        }
        let output = drmap()
            .args(["check", "--preset", "panda-mjcf", "--axis", "q2=-100:100:9"])
            .args([
                "--axis",
                "q4=-170:-10:7",
                "--set",
                "q6=90",
                "--backend",
                backend,
            ])
            .args(["--index", "drmm,rmm,dynmanip,reach"])
            .output()
            .unwrap();
        assert!(
            output.status.success(),
            "{backend}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
}

#[test]
fn the_armature_enters_the_dynamic_indices_only() {
    // an arm with and without the wrist's armature: manip equal, dynmanip different
    let dir = tempfile::tempdir().unwrap();
    let eval = |text: &str, name: &str| -> Vec<Vec<String>> {
        let file = write(dir.path(), name, text);
        let out = dir.path().join(format!("{name}.csv"));
        drmap()
            .args(["eval", "--mjcf", &file, "--tip", "hand"])
            .args(["--configs", &configs(dir.path())])
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let with = eval(&valid(), "with.xml");
    let without = eval(&valid().replace(r#"armature="0.01" "#, ""), "without.xml");
    let col = |t: &[Vec<String>], name: &str| t[0].iter().position(|h| h == name).unwrap();
    let (m, d) = (col(&with, "manip_3"), col(&with, "dynmanip_3"));
    assert_eq!(with[1][m], without[1][m]);
    assert_ne!(with[1][d], without[1][d]);
}

#[test]
fn mesh_inertia_is_refused_with_the_line_and_the_way_out() {
    let text = arm(r#"<geom type="mesh" mesh="l2"/>"#, "", "", "");
    refused_at(
        &text,
        &["body 'l2'", "give the body an <inertial>", "<geom>"],
    );
    // a mesh beside an <inertial> is never read
    let ok = arm(&format!(r#"{L2}<geom type="mesh" mesh="l2"/>"#), "", "", "");
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "arm.xml", &ok);
    drmap()
        .args(["eval", "--mjcf", &file, "--tip", "hand"])
        .args(["--configs", &configs(dir.path())])
        .arg("--out")
        .arg(dir.path().join("out.csv"))
        .assert()
        .success();
}

#[test]
fn free_and_ball_joints_on_the_chain_are_refused() {
    let obj = |joint: &str| {
        format!(
            r#"<body name="obj" pos="0 0 0.1">{joint}<inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/></body>"#
        )
    };
    let free = arm(L2, "", &obj(r#"<freejoint name="float"/>"#), "");
    refused(
        &free,
        &["--tip", "obj"],
        &[
            "arm.xml",
            "line ",
            "joint 'float'",
            "a free joint on the chain",
        ],
    );
    let ball = arm(L2, "", &obj(r#"<joint name="swivel" type="ball"/>"#), "");
    refused(
        &ball,
        &["--tip", "obj"],
        &[
            "arm.xml",
            "line ",
            "joint 'swivel'",
            "a ball joint on the chain",
        ],
    );
}

#[test]
fn equality_constraints_on_the_chain_are_refused() {
    for (top, needle) in [
        (
            r#"<equality><joint joint1="elbow" joint2="wrist"/></equality>"#,
            "constrains joint 'elbow'",
        ),
        (
            r#"<equality><weld body1="l3"/></equality>"#,
            "constrains body 'l3'",
        ),
        (
            r#"<equality><connect site1="tool" anchor="0 0 0" body2="base"/></equality>"#,
            "constrains site 'tool'",
        ),
        (
            r#"<tendon><fixed name="t"><joint joint="wrist" coef="1"/></fixed></tendon>
               <equality><tendon tendon1="t"/></equality>"#,
            "through tendon 't'",
        ),
    ] {
        refused_at(&arm(L2, "", "", top), &["<equality>", needle]);
    }
}

#[test]
fn a_body_with_two_joints_on_the_chain_is_refused() {
    let text = arm(L2, r#"<joint name="twist" axis="0 0 1"/>"#, "", "");
    refused_at(
        &text,
        &[
            "body 'l2'",
            "has 2 joints ('elbow', 'twist')",
            "one joint per body",
        ],
    );
}

#[test]
fn what_the_urdf_reader_refuses_is_refused() {
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            arm(
                r#"<inertial pos="0 0 0" mass="-1" diaginertia="0.01 0.01 0.01"/>"#,
                "",
                "",
                "",
            ),
            vec!["<inertial>", "mass -1 is negative"],
        ),
        (
            arm(
                r#"<inertial pos="0 0 0" mass="1" fullinertia="0.01 0.01 0.01 0.02 0 0"/>"#,
                "",
                "",
                "",
            ),
            vec!["<inertial>", "not positive semi-definite"],
        ),
        (
            arm(
                r#"<inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.01"/>"#,
                "",
                "",
                "",
            ),
            vec!["<inertial>", "triangle inequality"],
        ),
        (
            arm(
                r#"<inertial pos="0 0 0" mass="0" diaginertia="0.001 0.001 0.001"/>"#,
                "",
                "",
                "",
            ),
            vec!["<inertial>", "mass 0 with a non-zero inertia"],
        ),
        (
            valid().replace(
                r#"<joint name="elbow"/>"#,
                r#"<joint name="elbow" axis="0 0 0"/>"#,
            ),
            vec!["joint 'elbow'", "axis is zero"],
        ),
        (
            valid().replace(
                r#"<joint name="elbow"/>"#,
                r#"<joint name="elbow" damping="-1"/>"#,
            ),
            vec!["joint 'elbow'", "damping -1 is negative"],
        ),
    ];
    for (text, needles) in cases {
        refused_at(&text, &needles);
    }
    // malformed XML
    refused(
        "<mujoco><worldbody><body></worldbody></mujoco>",
        &[],
        &["arm.xml", "XML"],
    );
    // fewer than 2 movable joints
    refused(&valid(), &["--tip", "l1"], &["arm.xml", "at least 2"]);
    // a joint that moves no mass
    let massless = arm(L2, "", "", "")
        .replace(
            r#"<inertial pos="0 0 0.1" mass="1" diaginertia="0.008 0.008 0.002"/>"#,
            "",
        )
        .replace(
            r#"<inertial pos="0 0 0" mass="0.3" diaginertia="0.001 0.001 0.001"/>"#,
            "",
        )
        .replace(
            r#"<inertial pos="0 0 0" mass="0.05" diaginertia="1e-4 1e-4 1e-4"/>"#,
            "",
        )
        .replace(r#"armature="0.01" "#, "");
    refused(&massless, &["--tip", "hand"], &["arm.xml", "wrist"]);
    // more joints than the engines handle
    let mut deep = String::from("<mujoco><worldbody>");
    for k in 0..13 {
        deep += &format!(
            r#"<body name="b{k}" pos="0 0 0.1"><joint name="q{k}" axis="{}"/><inertial pos="0 0 0.05" mass="1" diaginertia="0.01 0.01 0.01"/>"#,
            ["1 0 0", "0 1 0", "0 0 1"][k % 3]
        );
    }
    deep += &"</body>".repeat(13);
    deep += "</worldbody></mujoco>";
    refused(&deep, &[], &["arm.xml", "at most 12"]);
    // the tree branches without --tip: the leaves are listed
    let branching = arm(
        L2,
        "",
        r#"<body name="camera" pos="0 0.05 0"><inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/></body>"#,
        "",
    );
    refused(&branching, &[], &["--tip", "finger", "camera"]);
    // names that do not exist, a lock on the chain
    refused(
        &valid(),
        &["--tip", "nowhere"],
        &["--tip", "no body or site named 'nowhere'"],
    );
    refused(
        &valid(),
        &["--base", "nowhere", "--tip", "hand"],
        &["--base", "no body named"],
    );
    refused(
        &valid(),
        &["--tip", "hand", "--lock", "elbow=3"],
        &["--lock elbow", "on the chain"],
    );
    refused(
        &valid(),
        &["--tip", "hand", "--lock", "nope=3"],
        &["--lock", "no joint named 'nope'"],
    );
}

#[test]
fn what_the_mjcf_reader_does_not_read_is_refused() {
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            valid().replace(
                r#"<body name="l2" pos="0 0 0.3">"#,
                r#"<body name="l2" pos="0 0 0.3" quat="1 0 0 0" euler="0 0 1">"#,
            ),
            vec!["body 'l2'", "orientation 2 ways"],
        ),
        (
            valid().replace(
                r#"<joint name="wrist" class="wrist"/>"#,
                r#"<joint name="wrist" class="nosuch"/>"#,
            ),
            vec!["joint 'wrist'", "class 'nosuch' is not defined"],
        ),
        (
            valid().replace(
                r#"<compiler angle="radian"/>"#,
                r#"<compiler angle="radian" settotalmass="5"/>"#,
            ),
            vec!["<compiler>", "settotalmass"],
        ),
        (
            valid().replace(
                r#"<compiler angle="radian"/>"#,
                r#"<compiler angle="radian" autolimits="false"/>"#,
            ),
            vec!["joint 'shoulder'", "limited"],
        ),
        (
            valid().replace(r#"range="-2 2""#, r#"range="2 -2""#),
            vec!["joint 'shoulder'", "lower end below its upper end"],
        ),
        (
            arm(L2, "", r#"<replicate count="2"><body/></replicate>"#, ""),
            vec!["<replicate>", "expand it first"],
        ),
        (
            arm(L2, "", "", r#"<include file="missing.xml"/>"#),
            vec!["<include>", "missing.xml"],
        ),
        (
            valid().replace(
                r#"<geom type="capsule""#,
                r#"<geom type="capsule" mass="-2""#,
            ),
            vec!["<geom>", "mass -2 is negative"],
        ),
        (
            valid()
                .replace("<mujoco model=\"arm\">", "<robot>")
                .replace("</mujoco>", "</robot>"),
            vec!["expected <mujoco>"],
        ),
    ];
    for (text, needles) in cases {
        let mut all = vec!["arm.xml"];
        all.extend(needles);
        refused(&text, &["--tip", "hand"], &all);
    }
}

#[test]
fn includes_are_read_relative_to_the_main_file_and_errors_name_the_included_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("parts")).unwrap();
    let main = arm(L2, "", "", r#"<include file="parts/extra.xml"/>"#);
    let file = write(dir.path(), "arm.xml", &main);
    write(
        &dir.path().join("parts"),
        "extra.xml",
        "<mujoco>\n<default><default class=\"nosuch\"/></default>\n</mujoco>",
    );
    let q = configs(dir.path());
    drmap()
        .args(["eval", "--mjcf", &file, "--tip", "hand", "--configs", &q])
        .arg("--out")
        .arg(dir.path().join("out.csv"))
        .assert()
        .success();
    write(
        &dir.path().join("parts"),
        "extra.xml",
        "<mujoco>\n<equality>\n<weld body1=\"l3\"/>\n</equality>\n</mujoco>",
    );
    let output = drmap()
        .args(["eval", "--mjcf", &file, "--tip", "hand", "--configs", &q])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("extra.xml: line 3: <equality><weld>"),
        "{stderr}"
    );
}

#[test]
fn xacro_arguments_apply_to_xacro_files_only_and_a_missing_program_says_how_to_get_it() {
    let dir = tempfile::tempdir().unwrap();
    let q = configs(dir.path());
    let urdf = write(
        dir.path(),
        "plain.urdf",
        r#"<robot name="r"><link name="a"/></robot>"#,
    );
    let output = drmap()
        .args([
            "eval",
            "--urdf",
            &urdf,
            "--xacro-arg",
            "x:=1",
            "--configs",
            &q,
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("plain.urdf") && stderr.contains("takes no xacro arguments"),
        "{stderr}"
    );
    let output = drmap()
        .args([
            "eval",
            "--mjcf",
            &urdf,
            "--xacro-arg",
            "x:=1",
            "--configs",
            &q,
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("--xacro-arg applies to"));
    let output = drmap()
        .args([
            "eval",
            "--urdf",
            &urdf,
            "--xacro-arg",
            "x=1",
            "--configs",
            &q,
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("expected NAME:=VALUE"));
    // a xacro file where no xacro program is on the PATH
    let xacro = write(
        dir.path(),
        "arm.urdf.xacro",
        r#"<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="a"/></robot>"#,
    );
    let output = drmap()
        .env("PATH", dir.path())
        .args(["eval", "--urdf", &xacro, "--configs", &q])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("arm.urdf.xacro") && stderr.contains("pip install xacro"),
        "{stderr}"
    );
    // a URDF that only keeps the namespace's declaration is read as it is, xacro or not
    let link = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>"#
        )
    };
    let joint = |name: &str, parent: &str, child: &str| {
        format!(
            r#"<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/></joint>"#
        )
    };
    let declared = write(
        dir.path(),
        "declared.urdf",
        &format!(
            r#"<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="base"/>{}{}{}{}</robot>"#,
            link("a"),
            link("b"),
            joint("j1", "base", "a"),
            joint("j2", "a", "b")
        ),
    );
    let q2 = write(dir.path(), "q2.csv", "j1,j2\n10,20\n");
    drmap()
        .env("PATH", dir.path())
        .args(["eval", "--urdf", &declared, "--configs", &q2])
        .assert()
        .success();
}
