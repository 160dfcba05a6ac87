//! Output paths as a Unix user passes them to the real binary: a symbolic link (its target is
//! written, the link kept), a FIFO (streamed to its reader), `-` (standard output), a device node
//! that is full (ENOSPC: a one-line error naming the path), a reader that goes away (EPIPE), and
//! `-` where a folder is needed (refused).

use assert_cmd::Command;
use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

fn drmap() -> Command {
    let mut cmd = Command::cargo_bin("drmap").unwrap();
    cmd.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    cmd
}

/// The two commands that write one file, each with the first bytes its output starts with.
fn commands(dir: &Path) -> Vec<(Vec<String>, &'static str)> {
    let configs = dir.join("in.csv");
    std::fs::write(&configs, "q1,q2,q3,q4\n-45,90,-110,130\n10,20,30,40\n").unwrap();
    let strings = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut eval = strings(&["eval", "--preset", "paper", "--configs"]);
    eval.push(configs.display().to_string());
    let simulate = strings(&[
        "simulate",
        "--preset",
        "paper",
        "--q0=-45,90,-110,130",
        "--policy",
        "free",
        "--duration",
        "0.01",
        "--dt",
        "1e-3",
    ]);
    vec![
        (eval, "q1,q2,q3,q4,drmm_1,drmm_2,drmm_3,rmm_1"),
        (simulate, "t,q1,q2,q3,q4,qd1"),
    ]
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn run_out(args: &[String], out: &Path, dir: &Path) -> std::process::Output {
    drmap()
        .current_dir(dir)
        .args(args)
        .arg("--out")
        .arg(out)
        .timeout(std::time::Duration::from_secs(60))
        .output()
        .unwrap()
}

#[test]
fn a_symlink_has_its_target_written_and_stays_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("data")).unwrap();
    for (args, head) in commands(d) {
        let target = d.join("data/real.csv");
        std::fs::write(&target, "old contents\n").unwrap();
        // relative, as `ln -s data/real.csv link.csv` makes it
        let _ = std::fs::remove_file(d.join("link.csv"));
        std::os::unix::fs::symlink("data/real.csv", d.join("link.csv")).unwrap();
        let output = run_out(&args, Path::new("link.csv"), d);
        assert!(output.status.success(), "{args:?}: {output:?}");
        let link = d.join("link.csv").symlink_metadata().unwrap();
        assert!(
            link.file_type().is_symlink(),
            "{args:?}: the link was replaced"
        );
        assert_eq!(
            std::fs::read_link(d.join("link.csv")).unwrap(),
            PathBuf::from("data/real.csv")
        );
        let written = std::fs::read_to_string(&target).unwrap();
        assert!(written.starts_with(head), "{args:?}: {written}");
        assert!(written.lines().count() >= 3, "{written}");
        // no temporary file beside the link or beside its target
        assert_eq!(names(&d.join("data")), ["real.csv"]);
        assert_eq!(names(d), ["data", "in.csv", "link.csv"]);
    }
}

#[test]
fn a_fifo_streams_to_its_reader_and_stays_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (args, head) in commands(d) {
        let fifo = d.join("pipe");
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || {
                let mut bytes = Vec::new();
                std::fs::File::open(&fifo)
                    .unwrap()
                    .read_to_end(&mut bytes)
                    .unwrap();
                bytes
            })
        };
        let output = run_out(&args, &fifo, d);
        assert!(output.status.success(), "{args:?}: {output:?}");
        let got = String::from_utf8(reader.join().unwrap()).unwrap();
        assert!(got.starts_with(head), "{args:?}: {got}");
        assert!(got.ends_with('\n') && got.lines().count() >= 3, "{got}");
        assert!(fifo.metadata().unwrap().file_type().is_fifo());
        assert_eq!(names(d), ["in.csv", "pipe"]);
    }
}

#[test]
fn a_dash_is_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (args, head) in commands(d) {
        let output = run_out(&args, Path::new("-"), d);
        assert!(output.status.success(), "{args:?}: {output:?}");
        let stdout = String::from_utf8(output.stdout).unwrap();
        assert!(stdout.starts_with(head), "{args:?}: {stdout}");
        assert!(stdout.lines().count() >= 3);
        assert_eq!(names(d), ["in.csv"], "{args:?}: a file named '-'?");
    }
}

#[test]
fn a_full_device_is_a_one_line_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let full = d.join("full");
    // /dev/full's numbers: every write fails with ENOSPC
    let made = std::process::Command::new("mknod")
        .arg(&full)
        .args(["c", "1", "7"])
        .status()
        .unwrap();
    assert!(made.success(), "mknod needs root");
    for (args, _) in commands(d) {
        let output = run_out(&args, &full, d);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.starts_with("Error: "), "{stderr}");
        assert!(stderr.contains(&full.display().to_string()), "{stderr}");
        assert!(stderr.contains("No space left"), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        // still the device, nothing else created
        assert!(full.metadata().unwrap().file_type().is_char_device());
        assert_eq!(names(d), ["full", "in.csv"]);
    }
}

#[test]
fn a_reader_that_leaves_is_a_broken_pipe_naming_the_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fifo = d.join("pipe");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    // the reader opens the FIFO and closes it at once; the trajectory (about 3 MB) is larger
    // than a pipe's buffer, so some write must find no reader
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || drop(std::fs::File::open(&fifo).unwrap()))
    };
    let args: Vec<String> = [
        "simulate",
        "--preset",
        "paper",
        "--q0=-45,90,-110,130",
        "--policy",
        "free",
        "--duration",
        "1",
        "--dt",
        "1e-4",
    ]
    .map(String::from)
    .into();
    let output = run_out(&args, &fifo, d);
    reader.join().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains(&fifo.display().to_string()), "{stderr}");
    assert!(stderr.contains("Broken pipe"), "{stderr}");
}

#[test]
fn a_dash_is_refused_where_a_folder_is_needed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = [
        "map",
        "--preset",
        "paper",
        "--slice",
        "paper",
        "--axis",
        "q2=1:179:8",
        "--axis",
        "q4=1:179:8",
        "--backend",
        "cpu",
        "--out",
        "-",
    ];
    let paper = ["paper", "--out", "-"];
    for args in [&map[..], &paper[..]] {
        let output = drmap().current_dir(d).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(
            stderr.trim_end(),
            "Error: --out -: this output is a folder of files, which standard output cannot \
             hold; name a folder"
        );
        assert!(output.stdout.is_empty());
        assert!(names(d).is_empty(), "{args:?}: wrote {:?}", names(d));
    }
}
