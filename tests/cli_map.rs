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

// URDF arms: joints named by number or by URDF name, NaN outside the limits, shards, check,
// bench's spatial shapes.

fn npy(dir: &Path, name: &str) -> Vec<f64> {
    let bytes = read(dir, name);
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    match meta(dir)["precision"].as_str().unwrap() {
        "f32" => npy
            .into_vec::<f32>()
            .unwrap()
            .into_iter()
            .map(f64::from)
            .collect(),
        _ => npy.into_vec::<f64>().unwrap(),
    }
}

fn linspace(from: f64, to: f64, steps: usize) -> Vec<f64> {
    (0..steps)
        .map(|k| {
            if k + 1 == steps && steps > 1 {
                to
            } else {
                from + k as f64 * (to - from) / (steps - 1).max(1) as f64
            }
        })
        .collect()
}

/// The Panda's DRMMs of links 3 and 6 by the reference at q (degrees), NaN outside its limits.
fn panda_reference(q: &[f64]) -> [f64; 2] {
    let model = drmap::model::Model::preset("panda", &Default::default()).unwrap();
    let rad: Vec<f64> = q.iter().map(|d| d.to_radians()).collect();
    if !model.within_limits(&rad) {
        return [f64::NAN; 2];
    }
    let d = drmap::indices::reference(&model, &rad, &Default::default())
        .unwrap()
        .drmm;
    [d[2], d[5]]
}

#[test]
fn a_urdf_arm_maps_over_one_to_three_joints_named_by_number_or_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "--preset", "panda", "--index", "drmm", "--link", "3,6", "-q",
    ];
    // the same slices, joints by URDF name and by qK, with a setting that is a linear
    // expression of an axis
    let slices: [(&[&str], &[&str]); 3] = [
        (
            &["panda_joint4=-170:-10:9", "--set", "panda_joint2=30"],
            &["q4=-170:-10:9", "--set", "q2=30"],
        ),
        (
            &[
                "panda_joint2=-60:60:5",
                "--axis",
                "panda_joint4=-170:-10:4",
                "--set",
                "panda_joint1=-panda_joint2/2",
                "--set",
                "panda_joint6=90",
            ],
            &[
                "q2=-60:60:5",
                "--axis",
                "q4=-170:-10:4",
                "--set",
                "q1=-q2/2",
                "--set",
                "q6=90",
            ],
        ),
        (
            &[
                "panda_joint2=-60:60:3",
                "--axis",
                "q4=-170:-10:3",
                "--axis",
                "panda_joint6=20:200:4",
                "--set",
                "panda_joint3=0.5*panda_joint2 + 10",
            ],
            &[
                "q2=-60:60:3",
                "--axis",
                "q4=-170:-10:3",
                "--axis",
                "q6=20:200:4",
                "--set",
                "q3=0.5*q2 + 10",
            ],
        ),
    ];
    for (k, (named, numbered)) in slices.iter().enumerate() {
        let (a, b) = (
            dir.path().join(format!("named{k}")),
            dir.path().join(format!("q{k}")),
        );
        for (args, out) in [(named, &a), (numbered, &b)] {
            drmap()
                .arg("map")
                .args(base)
                .arg("--axis")
                .args(*args)
                .arg("--out")
                .arg(out)
                .assert()
                .success();
        }
        for f in ["drmm_3.npy", "drmm_6.npy"] {
            assert_eq!(read(&a, f), read(&b, f), "slice {k}: {f} differs");
        }
        assert_eq!(meta(&a)["shape"], meta(&b)["shape"]);
        assert_eq!(meta(&a)["axes"].as_array().unwrap().len(), k + 1);
    }
    // every cell of the 2-axis map is the reference's at its configuration, within the
    // accuracy contract of its precision (docs/accuracy.md)
    let m = meta(&dir.path().join("named1"));
    let got = [
        npy(&dir.path().join("named1"), "drmm_3.npy"),
        npy(&dir.path().join("named1"), "drmm_6.npy"),
    ];
    let mut want = [Vec::new(), Vec::new()];
    for q2 in linspace(-60.0, 60.0, 5) {
        for q4 in linspace(-170.0, -10.0, 4) {
            let w = panda_reference(&[-q2 / 2.0, q2, 0.0, q4, 0.0, 90.0, 0.0]);
            want[0].push(w[0]);
            want[1].push(w[1]);
        }
    }
    for (got, want) in got.iter().zip(&want) {
        let max = want.iter().copied().fold(0.0, f64::max);
        for (cell, (g, w)) in got.iter().zip(want).enumerate() {
            let allowed = match m["precision"].as_str() {
                Some("f64") => 1e-9 * w.abs(),
                _ => 1e-3 * max,
            };
            assert!((g - w).abs() <= allowed, "cell {cell}: {g} {w}");
        }
    }
    // a name the arm does not have is refused with the names it has
    let assert = drmap()
        .arg("map")
        .args(base)
        .args(["--axis", "knee=0:1:2", "--out"])
        .arg(dir.path().join("bad"))
        .assert()
        .code(1);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(
        stderr.contains("'knee' is not a joint") && stderr.contains("panda_joint7"),
        "{stderr}"
    );
}

#[test]
fn cells_outside_the_joint_limits_are_nan_and_counted_unless_ignored() {
    let dir = tempfile::tempdir().unwrap();
    // panda_joint4's limits are −176…−4°: of −180, −160, …, 0 the first and the last are out;
    // panda_joint2's are ±101°: −110 and 110 are out
    let args = [
        "map",
        "--preset",
        "panda",
        "--axis",
        "panda_joint2=-110:110:12",
        "--axis",
        "panda_joint4=-180:0:10",
        "--set",
        "panda_joint6=90",
        "--index",
        "drmm",
        "--link",
        "3",
        "-q",
    ];
    let q2 = linspace(-110.0, 110.0, 12);
    let q4 = linspace(-180.0, 0.0, 10);
    let outside = q2
        .iter()
        .flat_map(|a| q4.iter().map(move |b| (a, b)))
        .filter(|(a, b)| a.abs() > 101.0 || **b < -176.0 || **b > -4.0)
        .count();
    assert_eq!(outside, 12 * 2 + 2 * 8);
    let limited = dir.path().join("limited");
    drmap()
        .args(args)
        .arg("--out")
        .arg(&limited)
        .assert()
        .success();
    let m = meta(&limited);
    assert_eq!(m["outside_limits"], outside);
    let values = npy(&limited, "drmm_3.npy");
    let nan = values.iter().filter(|v| v.is_nan()).count();
    assert_eq!(m["maps"][0]["stats"]["nan_count"], nan);
    let ignored = dir.path().join("ignored");
    drmap()
        .args(args)
        .arg("--ignore-limits")
        .arg("--out")
        .arg(&ignored)
        .assert()
        .success();
    let m = meta(&ignored);
    assert_eq!(m["options"]["ignore_limits"], true);
    let all = npy(&ignored, "drmm_3.npy");
    let model = drmap::model::Model::preset("panda", &Default::default()).unwrap();
    let mut want = Vec::new();
    for a in &q2 {
        for b in &q4 {
            let q = [0.0, *a, 0.0, *b, 0.0, 90.0, 0.0].map(f64::to_radians);
            want.push(
                drmap::indices::reference(&model, &q, &Default::default())
                    .unwrap()
                    .drmm[2],
            );
        }
    }
    let max = want
        .iter()
        .copied()
        .filter(|w| w.is_finite())
        .fold(0.0, f64::max);
    let mut cell = 0;
    for a in &q2 {
        for b in &q4 {
            let q = [0.0, *a, 0.0, *b, 0.0, 90.0, 0.0].map(f64::to_radians);
            let want = want[cell];
            let inside = model.within_limits(&q);
            // NaN exactly outside the limits; with --ignore-limits the reference's value there
            assert_eq!(
                values[cell].is_nan(),
                !inside || want.is_nan(),
                "cell {cell}"
            );
            let allowed = match m["precision"].as_str() {
                Some("f64") => 1e-9 * want.abs(),
                _ => 1e-3 * max,
            };
            assert!(
                (all[cell] - want).abs() <= allowed || (want.is_nan() && all[cell].is_nan()),
                "cell {cell}: {} {want}",
                all[cell]
            );
            cell += 1;
        }
    }
}

#[test]
fn shards_of_a_urdf_arm_merge_into_the_whole_map_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], out: &Path| {
        drmap()
            .args([
                "map",
                "--preset",
                "pa10",
                "--task",
                "pose",
                "--axis",
                "S2=-90:90:9",
                "--axis",
                "E1=10:130:7",
                "--set",
                "W1=30",
                "--index",
                "drmm,manip",
                "-q",
                "--out",
            ])
            .arg(out)
            .args(extra)
            .assert()
            .success();
    };
    let whole = dir.path().join("whole");
    run(&[], &whole);
    let parts: Vec<_> = (1..=3).map(|k| dir.path().join(format!("p{k}"))).collect();
    for (k, p) in parts.iter().enumerate() {
        run(&["--shard", &format!("{}/3", k + 1)], p);
        assert_eq!(meta(p)["robot"]["task"], "pose");
    }
    let merged = dir.path().join("merged");
    drmap()
        .args(["merge", "-q", "--out"])
        .arg(&merged)
        .args(&parts)
        .assert()
        .success();
    let m = meta(&whole);
    assert!(m["maps"].as_array().unwrap().len() >= 2);
    for e in m["maps"].as_array().unwrap() {
        let f = e["file"].as_str().unwrap();
        assert_eq!(read(&whole, f), read(&merged, f), "{f} differs");
    }
    assert_eq!(meta(&merged)["maps"], m["maps"]);
    assert_eq!(meta(&merged)["outside_limits"], m["outside_limits"]);
}

#[test]
fn check_compares_a_urdf_arm_with_the_reference() {
    // (an asymmetric slice: on one symmetric about q2 = 0 two mirrored cells tie for the peak
    // of reach, and rounding picks either, which the peak rule counts as a moved peak)
    for precision in ["f32", "f64"] {
        check_panda(&["--backend", "cpu", "--precision", precision]);
    }
}

fn check_panda(backend: &[&str]) {
    drmap()
        .arg("check")
        .args(backend)
        .args([
            "--preset",
            "panda",
            "--axis",
            "panda_joint2=-80:95:6",
            "--axis",
            "panda_joint4=-170:-10:5",
            "--set",
            "panda_joint6=90",
            "--set",
            "panda_joint3=15",
            "--index",
            "drmm,rmm,drmsi,reach,manip,dynmanip",
        ])
        .assert()
        .success()
        .stdout(
            predicates::str::contains("drmm_6")
                .and(predicates::str::contains("cpu"))
                .and(predicates::str::contains("FAIL").not()),
        );
}

#[test]
fn bench_measures_spatial_shapes_and_says_where_it_ran_a_sub_grid() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let output = drmap()
        .args([
            "bench",
            "--backend",
            "reference",
            "--size",
            "8",
            "--cube",
            "0",
            "--spatial",
            "panda-position-32,pa10-pose-6",
            "--reference-spatial",
            "64",
            "--scratch",
        ])
        .arg(dir.path().join("scratch"))
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert!(stdout.contains("panda-position-32 (8×8)"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let panda = rows
        .iter()
        .find(|r| r["slice"] == "panda-position-32")
        .unwrap();
    // 8² of the shape's 32², its ranges; the rate is of what ran
    assert_eq!(panda["sub_grid"], "8×8");
    assert_eq!(panda["configurations"], 64);
    assert_eq!(panda["spatial"], true);
    let rate = panda["rate"].as_f64().unwrap();
    assert!((rate - 64.0 / panda["compute_s"].as_f64().unwrap()).abs() < 1e-6 * rate);
    // a shape no coarser than the sub-grid runs whole
    let pa10 = rows.iter().find(|r| r["slice"] == "pa10-pose-6").unwrap();
    assert!(pa10["sub_grid"].is_null());
    assert_eq!(pa10["configurations"], 36);
    // a shape that is not one is refused naming it
    let output = drmap()
        .args([
            "bench",
            "--backend",
            "reference",
            "--spatial",
            "panda-grip-64",
        ])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("spatial shape 'panda-grip-64'"));
}
