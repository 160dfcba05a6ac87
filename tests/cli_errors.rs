//! Bad input to `drmap map` ends in a one-line error naming what is wrong, exit code 1, no panic
//! and no output; an interrupted map leaves nothing that looks complete.

mod common;

use assert_cmd::Command;
use std::path::Path;

/// Files in `dir` that look like results (hidden `.NAME.partial-PID` temporaries do not).
fn results_in(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|name| !name.starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

/// Runs `drmap ARGS --out DIR`, asserts the one-line refusal naming `needle` with nothing
/// written, and returns stderr.
fn refused(args: &[&str], needle: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let stderr = common::refusal(args, &out);
    assert!(
        stderr.contains(needle),
        "{args:?}: {needle:?} not in {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        results_in(&out).is_empty(),
        "{args:?} wrote {:?}",
        results_in(&out)
    );
    stderr
}

#[test]
fn bad_slices_are_refused() {
    let base = ["map", "--preset", "paper", "--backend", "cpu"];
    let cases: [(&[&str], &str); 8] = [
        (&["--axis", "q5=0:10:3"], "unknown joint 'q5'"),
        (&["--axis", "q2=0:10:0"], "steps must be ≥ 1"),
        (&["--axis", "q2=10:10:5"], "from = to"),
        (
            &["--axis", "q2=0:10:3", "--set", "q2=5"],
            "is an axis and cannot also be set",
        ),
        (&["--axis", "q2=0:10:3", "--set", "q1=q2*q2"], "not linear"),
        (
            &["--axis", "q2=0:10:3", "--set", "q1=sin(q2)"],
            "not linear",
        ),
        (
            &["--axis", "q2=0:10:3", "--index", "drmx"],
            "unknown index 'drmx'",
        ),
        (&["--slice", "nope"], "unknown slice 'nope'"),
    ];
    for (extra, needle) in cases {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        refused(&args, needle);
    }
}

#[test]
fn a_missing_robot_file_is_named_with_its_error_once() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-arm.toml");
    let missing = missing.to_str().unwrap();
    let args = ["map", "--robot", missing, "--axis", "q2=0:10:3"];
    let stderr = refused(&args, &format!("{missing}: No such file or directory"));
    assert_eq!(
        stderr.matches("No such file or directory").count(),
        1,
        "{stderr}"
    );
}

#[test]
fn maps_that_cannot_fit_are_refused_up_front_with_the_estimate() {
    refused(
        &[
            "map",
            "--backend",
            "cpu",
            "--preset",
            "paper",
            "--slice",
            "paper",
            "--axis",
            "q2=1:179:3000000",
            "--axis",
            "q4=1:179:3000000",
        ],
        "GiB",
    );
    refused(
        &[
            "map",
            "--preset",
            "paper",
            "--axis",
            "q2=1:179:10000000",
            "--axis",
            "q3=1:179:10000000",
            "--axis",
            "q4=1:9:10000000",
        ],
        "more than any map can hold",
    );
}

#[test]
fn an_unwritable_output_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let output = Command::cargo_bin("drmap")
        .unwrap()
        .args([
            "map",
            "--preset",
            "paper",
            "--slice",
            "paper",
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(file.join("sub"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("a-file/sub") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn a_map_killed_part_way_leaves_nothing_that_looks_complete() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("drmap"))
        .args([
            "map",
            "--preset",
            "paper",
            "--slice",
            "paper",
            "--axis",
            "q2=1:179:8192",
            "--axis",
            "q4=1:179:8192",
        ])
        .args([
            "--index",
            "drmm,rmm,drmsi",
            "--backend",
            "cpu",
            "--precision",
            "f64",
            "-q",
            "--out",
        ])
        .arg(&out)
        .spawn()
        .unwrap();
    // wait until it has started writing, then kill it without warning
    let start = std::time::Instant::now();
    while !out.exists() && start.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(
        !status.success(),
        "the map finished before it was killed: make it larger"
    );
    assert!(results_in(&out).is_empty(), "left {:?}", results_in(&out));
}

#[test]
fn the_index_menu_is_refused_where_it_has_no_meaning_or_no_closed_form() {
    // --axes takes rows of a pose task: the paper arm's task is a planar position
    refused(
        &[
            "map", "--preset", "paper", "--slice", "paper", "--index", "manip", "--axes", "rot",
        ],
        "pose task",
    );
    // the smallest singular value of six rows: the reference's only, and the way out named
    let pose = [
        "map",
        "--preset",
        "panda",
        "--task",
        "pose",
        "--axis",
        "q2=0:10:3",
    ];
    let stderr = refused(
        &[
            &pose[..],
            &["--index", "manip_minsv", "--link", "7", "--backend", "cpu"],
        ]
        .concat(),
        "six rows",
    );
    assert!(stderr.contains("--axes trans or rot"), "{stderr}");
}
