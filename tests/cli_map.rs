//! `drmap map`, `check` and `merge` driven through the real binary.

use assert_cmd::Command;
use std::path::Path;

fn drmap() -> Command {
    Command::cargo_bin("drmap").unwrap()
}

const SLICE: [&str; 8] = [
    "--preset",
    "paper",
    "--slice",
    "paper",
    "--axis",
    "q2=1:179:37",
    "--axis",
    "q4=1:179:23",
];

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap()
}

fn meta(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&read(dir, "map.json")).unwrap()
}

#[test]
fn map_writes_npy_and_json_that_describe_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    drmap()
        .arg("map")
        .args(SLICE)
        .args([
            "--index",
            "drmm,rmm",
            "--link",
            "2",
            "--backend",
            "cpu",
            "--precision",
            "f64",
            "-q",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let m = meta(&out);
    assert_eq!(m["shape"], serde_json::json!([37, 23]));
    assert_eq!(m["precision"], "f64");
    let names: Vec<&str> = m["maps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["drmm_2", "rmm_2"]);
    for e in m["maps"].as_array().unwrap() {
        let bytes = read(&out, e["file"].as_str().unwrap());
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.shape(), [37, 23]);
        let v: Vec<f64> = npy.into_vec().unwrap();
        let (i, max) = v
            .iter()
            .enumerate()
            .fold((0, f64::MIN), |b, (i, &x)| if x > b.1 { (i, x) } else { b });
        assert_eq!(e["stats"]["max"].as_f64().unwrap(), max);
        assert_eq!(e["peak"]["index"].as_u64().unwrap(), i as u64);
        // the peak's coordinates are the grid's: q2 = 1 + 178/36·(i / 23), q4 = 1 + 178/22·(i % 23)
        let at = e["peak"]["at"].as_array().unwrap();
        assert!((at[0].as_f64().unwrap() - (1.0 + 178.0 / 36.0 * (i / 23) as f64)).abs() < 1e-12);
        assert!((at[1].as_f64().unwrap() - (1.0 + 178.0 / 22.0 * (i % 23) as f64)).abs() < 1e-12);
    }
}

#[test]
fn four_shards_merge_into_the_unsharded_map_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], out: &Path| {
        drmap()
            .arg("map")
            .args(SLICE)
            .args(["--index", "drmm,drmsi", "--backend", "cpu", "-q", "--out"])
            .arg(out)
            .args(extra)
            .assert()
            .success();
    };
    let whole = dir.path().join("whole");
    run(&[], &whole);
    let parts: Vec<_> = (1..=4)
        .map(|k| dir.path().join(format!("part{k}")))
        .collect();
    for (k, p) in parts.iter().enumerate() {
        run(&["--shard", &format!("{}/4", k + 1)], p);
    }
    let merged = dir.path().join("merged");
    // parts in any order
    drmap()
        .args(["merge", "-q", "--out"])
        .arg(&merged)
        .args([&parts[2], &parts[0], &parts[3], &parts[1]])
        .assert()
        .success();
    let m = meta(&whole);
    for e in m["maps"].as_array().unwrap() {
        let f = e["file"].as_str().unwrap();
        assert_eq!(read(&whole, f), read(&merged, f), "{f} differs");
    }
    assert_eq!(meta(&merged)["maps"], m["maps"]);
    assert!(meta(&merged)["shard"].is_null());

    // a missing shard and a duplicated shard are refused, and nothing is written
    for (list, needle) in [
        (vec![&parts[0], &parts[1], &parts[3]], "shard 3/4 missing"),
        (
            vec![&parts[0], &parts[1], &parts[1], &parts[2], &parts[3]],
            "shard 2/4 given twice",
        ),
        (vec![&whole], "not a shard"),
    ] {
        let bad = dir.path().join("bad");
        let assert = drmap()
            .args(["merge", "--out"])
            .arg(&bad)
            .args(list)
            .assert()
            .code(1);
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(
            stderr.contains(needle) && !stderr.contains("panicked"),
            "{stderr}"
        );
        assert!(!bad.exists(), "{needle}: wrote {bad:?}");
    }
}

#[test]
fn check_passes_for_the_cpu_twin_in_both_precisions() {
    for precision in ["f32", "f64"] {
        drmap()
            .arg("check")
            .args(SLICE)
            .args([
                "--index",
                "drmm,rmm,drmsi,reach,manip,dynmanip",
                "--backend",
                "cpu",
                "--precision",
                precision,
            ])
            .assert()
            .success()
            .stdout(
                predicates::str::contains("drmm_2").and(predicates::str::contains("FAIL").not()),
            );
    }
}

use predicates::prelude::PredicateBooleanExt;
