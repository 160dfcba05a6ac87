//! Ctrl-C and SIGTERM stop long runs cleanly: exit code 130, `Error: interrupted` as the one
//! error line, and no file left behind, not even a hidden partial one.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str], dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_drmap"))
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until `ready()` or `limit` passes, then sends `signal` (`INT`, `TERM`), and returns
/// the exit code and stderr. The run must still be going when the signal is sent.
fn interrupt(
    mut child: Child,
    signal: &str,
    limit: Duration,
    ready: impl Fn() -> bool,
) -> (Option<i32>, String) {
    let start = Instant::now();
    while !ready() && start.elapsed() < limit {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before the signal: make it longer"
    );
    let sent = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(sent.success());
    let stopped = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            stopped.elapsed() < Duration::from_secs(30),
            "still running 30 s after SIG{signal}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let output = child.wait_with_output().unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// Every file under `dir`, hidden ones included.
fn files(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries {
            let path = e.unwrap().path();
            if path.is_dir() {
                found.extend(files(&path));
            } else {
                found.push(path.display().to_string());
            }
        }
    }
    found
}

const MAP: [&str; 14] = [
    "map",
    "--preset",
    "paper",
    "--slice",
    "paper",
    "--axis",
    "q2=1:179:4096",
    "--axis",
    "q4=1:179:4096",
    "--index",
    "drmm,rmm",
    "--backend",
    "cpu",
    "--out",
];

#[test]
fn ctrl_c_stops_a_map_and_removes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("D");
    let mut args = MAP.to_vec();
    args.extend(["D", "--quiet"]);
    let child = spawn(&args, dir.path());
    let (code, stderr) = interrupt(child, "INT", Duration::from_secs(1), || out.exists());
    assert_eq!(code, Some(130), "{stderr}");
    assert_eq!(stderr, "Error: interrupted\n");
    // the folder the run created is removed again, with every partial NPY in it
    assert!(!out.exists(), "left {:?}", files(&out));
    assert!(files(dir.path()).is_empty(), "{:?}", files(dir.path()));
}

#[test]
fn sigterm_stops_a_map_in_an_existing_folder_and_leaves_it_empty() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("D");
    std::fs::create_dir(&out).unwrap();
    let mut args = MAP.to_vec();
    args.push("D");
    let child = spawn(&args, dir.path());
    // the partial NPY files appear once the map starts
    let (code, stderr) = interrupt(child, "TERM", Duration::from_secs(1), || {
        !files(&out).is_empty()
    });
    assert_eq!(code, Some(130), "{stderr}");
    // without --quiet the run's one note line comes first
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.last(), Some(&"Error: interrupted"), "{stderr}");
    assert_eq!(stderr.matches("Error").count(), 1, "{stderr}");
    assert!(lines.len() <= 2, "{stderr}");
    assert!(out.is_dir(), "a folder the user made stays");
    assert!(files(&out).is_empty(), "{:?}", files(&out));
}

#[test]
fn ctrl_c_stops_a_simulation_and_removes_its_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "simulate",
        "--preset",
        "paper",
        "--q0=-45,90,-110,130",
        "--policy",
        "free",
        "--duration",
        "300",
        "--dt",
        "1e-4",
        "--out",
        "traj.csv",
    ];
    let child = spawn(&args, dir.path());
    let (code, stderr) = interrupt(child, "INT", Duration::from_secs(1), || {
        !files(dir.path()).is_empty()
    });
    assert_eq!(code, Some(130), "{stderr}");
    assert_eq!(stderr, "Error: interrupted\n");
    assert!(files(dir.path()).is_empty(), "{:?}", files(dir.path()));
}

#[test]
fn ctrl_c_stops_the_paper_run_with_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["paper", "--resolution", "4096", "--out", "P", "--quiet"];
    let child = spawn(&args, dir.path());
    let maps = dir.path().join("P/maps");
    let (code, stderr) = interrupt(child, "INT", Duration::from_secs(2), || {
        files(&maps).iter().any(|f| f.contains(".partial-"))
    });
    assert_eq!(code, Some(130), "{stderr}");
    assert_eq!(stderr, "Error: interrupted\n");
    // maps finished before the signal stay; nothing partial, no summary
    let left = files(dir.path());
    assert!(!left.iter().any(|f| f.contains(".partial-")), "{left:?}");
    assert!(!dir.path().join("P/summary.md").exists());
}
