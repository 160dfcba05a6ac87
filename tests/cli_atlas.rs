//! `drmap atlas` driven through the real binary: every link with a DRMM gets a map, the peaks
//! are the reference's values at the configurations reported, the pairs are the joints of
//! largest sensitivity by an estimate made here, the pictures exist and decode, bad input is
//! refused with nothing written, and the README's atlas command runs.

use assert_cmd::Command;
use drmap::algorithm::{Frames, task_jacobian};
use drmap::indices::{IndexOptions, Kind, reference, singular_values};
use drmap::model::Model;
use rand::{Rng, SeedableRng};
use std::path::Path;

fn drmap() -> Command {
    Command::cargo_bin("drmap").unwrap()
}

/// Runs `drmap atlas ARGS --out DIR -q` and returns summary.json.
fn atlas(args: &[&str], dir: &Path) -> serde_json::Value {
    drmap()
        .arg("atlas")
        .args(args)
        .arg("--out")
        .arg(dir)
        .arg("-q")
        .assert()
        .success();
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

/// A configuration in user units (degrees) as radians.
fn radians(model: &Model, q: &[f64]) -> Vec<f64> {
    model
        .joints
        .iter()
        .zip(q)
        .map(|(j, &v)| j.from_user(v))
        .collect()
}

/// The Panda bent at the elbow and wrist (the middle of its ranges holds the arm up straight
/// but for the elbow); small maps, few samples: the test is about what is written.
const PANDA: [&str; 7] = [
    "--preset",
    "panda",
    "--at=0,-30,0,-120,0,100,45",
    "--steps",
    "12",
    "--samples",
    "64",
];

#[test]
fn every_link_with_a_drmm_gets_a_map_whose_peak_is_the_reference_there() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("atlas");
    let s = atlas(&PANDA, &out);
    let model = Model::preset("panda", &Default::default()).unwrap();
    let links: Vec<usize> = s["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["link"].as_u64().unwrap() as usize)
        .collect();
    // the Panda's link 1 has no DRMM (its point is on joint 1's axis), every other link has one
    assert_eq!(links, model.ranks().links(Kind::Drmm));
    assert_eq!(links, [2, 3, 4, 5, 6]);
    let home = numbers(&s["home"]["q"]);
    assert_eq!(home, [0.0, -30.0, 0.0, -120.0, 0.0, 100.0, 45.0]);
    let precision = s["backend"]["precision"].as_str().unwrap().to_string();
    for l in s["links"].as_array().unwrap() {
        let j = l["link"].as_u64().unwrap() as usize;
        let dir = out.join(l["map"].as_str().unwrap());
        let meta = drmap::export::map::MapMeta::load(&dir).unwrap();
        assert_eq!(meta.shape, [12, 12]);
        assert_eq!(meta.maps[0].name, format!("drmm_{j}"));
        // the axes are the pair, across the joints' limits; nothing is outside them
        let pair: Vec<usize> = l["pair"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k.as_u64().unwrap() as usize)
            .collect();
        for (a, &k) in pair.iter().enumerate() {
            let axis = &meta.slice.axes[a];
            assert_eq!(axis.joint, k);
            let [lo, hi] = model.joints[k].limits.unwrap();
            let (lo, hi) = (lo.to_degrees(), hi.to_degrees());
            assert!(
                axis.from >= lo && axis.from - lo < 1e-3,
                "{} {lo}",
                axis.from
            );
            assert!(axis.to <= hi && hi - axis.to < 1e-3, "{} {hi}", axis.to);
        }
        assert_eq!(meta.outside_limits, Some(0));
        // the peak: the largest value of the NPY, at the configuration reported, where the
        // reference computes the same number
        let values = drmap::export::pictures::read_map(&dir, &meta, 0).unwrap();
        let max = values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        let peak = l["peak"]["value"].as_f64().unwrap();
        assert_eq!(peak, max, "link {j}");
        let config = numbers(&l["peak"]["config"]["q"]);
        let at = numbers(&l["peak"]["at"]);
        for k in 0..7 {
            let want = match pair.iter().position(|&p| p == k) {
                Some(a) => at[a],
                None => home[k],
            };
            assert!((config[k] - want).abs() < 1e-9, "link {j}, q{}", k + 1);
        }
        let truth = reference(&model, &radians(&model, &config), &IndexOptions::default())
            .unwrap()
            .drmm[j - 1];
        let tolerance = if precision == "f64" { 1e-9 } else { 1e-3 };
        assert!(
            (peak - truth).abs() <= tolerance * truth.abs(),
            "link {j}: {peak} reported, the reference gives {truth}"
        );
        // and at home
        let at_home = l["at_home"].as_f64().unwrap();
        let truth = reference(&model, &radians(&model, &home), &IndexOptions::default())
            .unwrap()
            .drmm[j - 1];
        assert!(
            (at_home - truth).abs() <= 1e-12 * truth.abs(),
            "{at_home} {truth}"
        );
    }
    // links 4 and 5 share a point (panda_joint5's and panda_joint6's origins coincide)
    assert_eq!(s["links"][3]["same_point_as"], 4);
    assert!(s["links"][2]["same_point_as"].is_null());
}

/// The sensitivities of every link's DRMM to every joint, estimated here from `samples` random
/// configurations of another seed by central differences of another step.
fn sensitivities(model: &Model, samples: usize) -> Vec<Vec<f64>> {
    let n = model.n();
    let mut rng = rand::rngs::StdRng::seed_from_u64(20_240_611);
    let ranges: Vec<[f64; 2]> = model.joints.iter().map(|j| j.sample_range()).collect();
    let drmm = |q: &[f64]| reference(model, q, &IndexOptions::default()).unwrap().drmm;
    let task_rank = model.ranks().task;
    let mut sum = vec![vec![0.0; n]; n - 1];
    let mut used = vec![0usize; n - 1];
    let h = 3e-5;
    for _ in 0..samples {
        let q: Vec<f64> = ranges
            .iter()
            .map(|&[lo, hi]| rng.random_range(lo..=hi))
            .collect();
        let s = singular_values(&task_jacobian(model, &Frames::new(model, &q)));
        if s[task_rank - 1] < 1e-2 * s[0] {
            continue;
        }
        let mut d = vec![vec![0.0; n]; n - 1];
        for k in 0..n {
            let (mut a, mut b) = (q.clone(), q.clone());
            a[k] += h;
            b[k] -= h;
            let (fa, fb) = (drmm(&a), drmm(&b));
            for j in 0..n - 1 {
                d[j][k] = (fa[j] - fb[j]) / (2.0 * h) * (ranges[k][1] - ranges[k][0]);
            }
        }
        for j in 0..n - 1 {
            if d[j].iter().all(|x| x.is_finite()) {
                used[j] += 1;
                for k in 0..n {
                    sum[j][k] += d[j][k].abs();
                }
            }
        }
    }
    sum.iter()
        .zip(&used)
        .map(|(row, &u)| row.iter().map(|x| x / u.max(1) as f64).collect())
        .collect()
}

#[test]
fn each_pair_is_the_two_joints_of_largest_sensitivity_by_an_estimate_made_here() {
    let dir = tempfile::tempdir().unwrap();
    let mut full_checks = 0;
    for (preset, at) in [
        ("panda", "--at=0,-30,0,-120,0,100,45"),
        ("pa10", "--at=0,30,0,60,0,30,0"),
    ] {
        let out = dir.path().join(preset);
        let s = atlas(
            &["--preset", preset, at, "--steps", "4", "--samples", "1024"],
            &out,
        );
        let model = Model::preset(preset, &Default::default()).unwrap();
        let mine = sensitivities(&model, 2048);
        for l in s["links"].as_array().unwrap() {
            let j = l["link"].as_u64().unwrap() as usize;
            let pair: Vec<usize> = l["pair"]
                .as_array()
                .unwrap()
                .iter()
                .map(|k| k.as_u64().unwrap() as usize)
                .collect();
            let row = &mine[j - 1];
            let mut order: Vec<usize> = (0..model.n()).collect();
            order.sort_by(|&a, &b| row[b].total_cmp(&row[a]));
            let why = format!("{preset} link {j}: atlas pair {pair:?}, estimated here {row:?}");
            // the joint about which the whole arm turns changes no singular value
            assert!(row[0] < 1e-6 * row[order[0]], "{why}");
            assert!(!pair.contains(&0), "{why}");
            // where the estimate separates its first from its second, the first is in the
            // pair; where it separates its second from its third, the pair is its first two
            if row[order[0]] > 1.2 * row[order[1]] {
                assert!(pair.contains(&order[0]), "{why}");
            }
            if row[order[1]] > 1.2 * row[order[2]] {
                let mut top = [order[0], order[1]];
                top.sort();
                assert_eq!(pair, top, "{why}");
                full_checks += 1;
            }
            // the atlas's own numbers say the same of its pair, and agree with these (another
            // sample of the same mean) to a fifth of the largest
            let theirs = numbers(&l["sensitivity"]);
            for k in 0..model.n() {
                assert!(
                    (theirs[k] - row[k]).abs() <= 0.2 * row[order[0]],
                    "{why}: {theirs:?}"
                );
            }
            let smallest_in_pair = pair
                .iter()
                .map(|&k| theirs[k])
                .fold(f64::INFINITY, f64::min);
            for k in (0..model.n()).filter(|k| !pair.contains(k)) {
                assert!(theirs[k] <= smallest_in_pair, "{why}: {theirs:?}");
            }
        }
    }
    assert!(
        full_checks >= 2,
        "only {full_checks} links had a clear second joint"
    );
}

#[test]
fn the_pictures_exist_decode_and_show_something() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("atlas");
    let s = atlas(&PANDA, &out);
    let figures = s["figures"].as_array().unwrap();
    let files: Vec<&str> = figures
        .iter()
        .map(|f| f["file"].as_str().unwrap())
        .collect();
    // a heatmap and a three-view drawing at the peak per link, and the drawing at home
    let mut expected = vec!["home.png".to_string()];
    for j in 2..=6 {
        expected.push(format!("link{j}_drmm.png"));
        expected.push(format!("link{j}_peak.png"));
    }
    for e in &expected {
        assert!(files.contains(&e.as_str()), "{e} missing from {files:?}");
    }
    assert_eq!(files.len(), expected.len());
    for f in figures {
        let file = f["file"].as_str().unwrap();
        let img = image::open(out.join(file)).unwrap().to_rgb8();
        assert_eq!(
            (img.width() as u64, img.height() as u64),
            (f["width"].as_u64().unwrap(), f["height"].as_u64().unwrap()),
            "{file}"
        );
        // three views side by side are wider than three 380-px plots; a heatmap is a plot
        // with its colour bar
        let (w, h) = if file.ends_with("_drmm.png") {
            (500, 450)
        } else {
            (3 * 380, 450)
        };
        assert!(
            img.width() > w && img.height() > h,
            "{file}: {:?}",
            img.dimensions()
        );
        assert!(img.width() < 4000 && img.height() < 2000, "{file}");
        // not blank: many colours, and much that is not white
        let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        let ink = colours.iter().filter(|c| **c != [255, 255, 255]).count();
        colours.sort();
        colours.dedup();
        assert!(colours.len() > 100, "{file}: {} colours", colours.len());
        assert!(
            ink * 20 > (img.width() * img.height()) as usize,
            "{file}: {ink} inked"
        );
    }
    // the summary lists them, beside the peaks and the timings
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for e in &expected {
        assert!(md.contains(e.as_str()), "summary.md does not list {e}");
    }
    assert!(md.contains("## Timings") && md.contains("| 6 | 2 | panda_joint2 × panda_joint6"));
    assert!(s["timings"]["total_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_planar_arm_never_maps_its_first_joint() {
    // drmm does not depend on q1 (turning the whole arm changes no singular value)
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    let s = atlas(
        &["--preset", "paper", "--steps", "8", "--samples", "64"],
        &out,
    );
    let links: Vec<u64> = s["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["link"].as_u64().unwrap())
        .collect();
    assert_eq!(links, [1, 2, 3]);
    for l in s["links"].as_array().unwrap() {
        assert!(!l["pair"].as_array().unwrap().contains(&0.into()), "{l}");
        // no limits: the axes span ±180°
        let meta =
            drmap::export::map::MapMeta::load(&out.join(l["map"].as_str().unwrap())).unwrap();
        assert_eq!(
            (meta.slice.axes[0].from, meta.slice.axes[0].to),
            (-180.0, 180.0)
        );
        assert!(meta.outside_limits.is_none());
    }
    assert!(out.join("home.png").is_file());
}

#[test]
fn bad_input_is_refused_naming_it_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (
            &["--preset", "panda", "--at=0,0,0"],
            "--at has 3 values; the arm 'panda' has 7 joints",
        ),
        (
            &["--preset", "panda", "--at=0,0,0,0,0,0,0"],
            "q4 (panda_joint4) = 0 deg is outside its limits",
        ),
        (&["--preset", "panda", "--at=0,x,0"], "--at"),
        (
            &["--preset", "panda", "--steps", "1"],
            "--steps 1: expected 2…4096",
        ),
        (&["--preset", "panda", "--samples", "2"], "--samples 2"),
        (&["--preset", "nope"], "unknown preset 'nope'"),
        (
            &["--preset", "panda", "--colormap", "rainbow"],
            "--colormap rainbow",
        ),
        (
            &["--preset", "panda", "--task", "pose", "--at=1"],
            "--at has 1 values",
        ),
    ];
    for (k, (args, needle)) in cases.iter().enumerate() {
        let out = dir.path().join(format!("case{k}"));
        let output = drmap()
            .arg("atlas")
            .args(*args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(1), "{args:?}");
        let stderr = String::from_utf8(output.stderr).unwrap();
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("Error:")).collect();
        assert_eq!(errors.len(), 1, "{args:?}: {stderr}");
        assert!(errors[0].contains(needle), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote {out:?}");
    }
    let output = drmap()
        .args(["atlas", "--preset", "panda", "--out", "-"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("-"));
}

#[test]
fn the_readme_atlas_command_runs() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let line = readme
        .lines()
        .find(|l| l.trim_start().starts_with("drmap atlas "))
        .expect("the README shows drmap atlas");
    let words: Vec<&str> = line.split('#').next().unwrap().split_whitespace().collect();
    let dir = tempfile::tempdir().unwrap();
    let mut args: Vec<String> = Vec::new();
    let mut k = 2; // after `drmap atlas`
    while k < words.len() {
        match words[k] {
            // into the temporary folder, and small: the command as written takes seconds
            "--out" => k += 1,
            "--steps" | "--samples" => k += 1,
            w => args.push(w.to_string()),
        }
        k += 1;
    }
    args.extend(["--steps", "6", "--samples", "32"].map(String::from));
    let out = dir.path().join("atlas");
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let s = atlas(&refs, &out);
    assert!(!s["links"].as_array().unwrap().is_empty());
    assert!(out.join("summary.md").is_file() && out.join("home.png").is_file());
}
