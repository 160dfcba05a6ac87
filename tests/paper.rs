//! `drmap paper` and `drmap map --png`: the paper's reported peaks come out on its 1° grid, the
//! pushed tip follows (DRME)z while the hand stays put, every picture decodes at its stated
//! size, and the real binary prints the table.

use assert_cmd::Command;
use drmap::analysis::paper::{
    PAPER_DRMM_PEAK, PAPER_RMM_PEAK, PaperOptions, Summary, paper_config, pearson, reproduce,
};
use drmap::engine::Precision;
use drmap::engine::cpu::CpuBackend;
use drmap::export::map::MapMeta;
use drmap::model::planar::Robot;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn drmap() -> Command {
    Command::cargo_bin("drmap").unwrap()
}

/// One reproduction at 64 × 64 on the CPU fast path in f32, shared by the library tests.
fn run() -> &'static (PathBuf, Summary) {
    static RUN: OnceLock<(PathBuf, Summary)> = OnceLock::new();
    RUN.get_or_init(|| {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("paper_lib");
        let _ = std::fs::remove_dir_all(&out);
        let mut backend = CpuBackend {
            precision: Precision::F32,
        };
        let opts = PaperOptions {
            resolution: 64,
            ..PaperOptions::default()
        };
        let mut stages = Vec::new();
        let summary = reproduce(&mut backend, &opts, &out, &mut |s| stages.push(s)).unwrap();
        assert_eq!(stages.len(), 3, "every stage is announced once: {stages:?}");
        (out, summary)
    })
}

fn peak<'a>(s: &'a Summary, preset: &str, map: &str) -> &'a drmap::analysis::paper::PeakRow {
    s.peaks
        .iter()
        .find(|p| p.preset == preset && p.map == map)
        .unwrap_or_else(|| panic!("no row for {preset} {map}: {:?}", s.peaks))
}

#[test]
fn peaks_on_the_1_degree_grid_are_the_papers() {
    let (out, s) = run();
    let drmm = peak(s, "paper", "drmm_2");
    assert_eq!(drmm.at, PAPER_DRMM_PEAK);
    assert_eq!(drmm.at, [118.0, 141.0]);
    assert_eq!(drmm.matches_paper, Some(true));
    assert_eq!(peak(s, "paper", "rmm_2").at, PAPER_RMM_PEAK);
    assert_eq!(peak(s, "paper", "rmm_2").at, [90.0, 90.0]);
    // the RMM is kinematic: the inertia model does not move it, but it moves the DRMM peak
    assert_eq!(peak(s, "paper-rod", "rmm_2").at, [90.0, 90.0]);
    let rod = peak(s, "paper-rod", "drmm_2");
    assert!(
        (rod.at[0] - 144.0).abs() <= 2.0 && (rod.at[1] - 149.0).abs() <= 2.0,
        "{:?}",
        rod.at
    );
    assert_eq!(rod.matches_paper, None);
    // the peaks come from 179 × 179 maps on disk, whose map.json agrees with the table
    let meta = MapMeta::load(&out.join("maps/paper-1deg")).unwrap();
    assert_eq!(meta.shape, [179, 179]);
    let p = meta.maps[0].peak.as_ref().unwrap();
    assert_eq!(
        (p.at.as_slice(), p.value),
        (&[118.0, 141.0][..], drmm.value)
    );
    // the heatmap data is at the requested resolution
    assert_eq!(
        MapMeta::load(&out.join("maps/paper")).unwrap().shape,
        [64, 64]
    );
    // the value is an independent f64 reference's, to f32 accuracy
    let robot = Robot::preset("paper").unwrap().model().unwrap();
    let q = paper_config(118.0, 141.0);
    let reference = drmap::indices::reference(&robot, &q, &Default::default())
        .unwrap()
        .drmm[1];
    assert!(
        (drmm.value - reference).abs() <= 1e-3 * reference,
        "{} {reference}",
        drmm.value
    );
}

#[test]
fn pushed_tip_follows_the_drme_and_the_hand_stays() {
    let (_, s) = run();
    let push = &s.push;
    assert_eq!(push.q2.len(), 90, "q2 = 1, 3, …, 179");
    assert!(
        push.max_hand_drift < 1e-6,
        "hand drifted {} m",
        push.max_hand_drift
    );
    assert!(push.hand_drift.iter().all(|d| *d < 1e-6));
    // the reach is the reference's (f32 map against f64 literal formulas)
    let robot = Robot::preset("paper").unwrap().model().unwrap();
    for (q2, r) in push.q2.iter().zip(&push.reach).step_by(11) {
        let q = paper_config(*q2, 130.0);
        let reference = drmap::indices::reach(&robot, &q, 2, nalgebra::Vector3::z()).unwrap();
        assert!(
            (r - reference).abs() <= 1e-4 * 3.0,
            "q2 {q2}: {r} {reference}"
        );
    }
    // the reported correlation is the correlation of the reported series
    assert!((pearson(&push.tip_dz, &push.reach) - push.pearson).abs() < 1e-12);
    // Over a short push the arm barely moves, so Δz = ½ (DRME)z t² (the index is an
    // instantaneous acceleration): Fig. 6 follows Fig. 7 almost exactly.
    let short = &push.horizons[0];
    assert_eq!(short.t, 0.02);
    assert!(short.pearson >= 0.99, "r = {}", short.pearson);
    for ((q2, dz), r) in push.q2.iter().zip(&short.tip_dz).zip(&push.reach) {
        // below ~15° the tip of link 2 starts within a few µm of the top of its workspace
        // (links 1 and 2 nearly aligned), which caps the rise
        if *q2 < 15.0 {
            continue;
        }
        let ratio = dz / (0.5 * r * short.t * short.t);
        assert!(
            (0.98..=1.001).contains(&ratio),
            "q2 {q2}: Δz {dz} m is {ratio} × ½ (DRME)z t²"
        );
    }
    // After the paper-style 0.2 s the arm has moved tens of mm and the links 1–2 of the small-q2
    // arms reach the edge of their workspace, so the correlation is lower (reported, not hidden).
    assert!(push.pearson.is_finite() && push.pearson > 0.0 && push.pearson <= 1.0);
    let (_, max_dz) = push
        .tip_dz
        .iter()
        .copied()
        .enumerate()
        .fold((0, 0.0), |b, (i, v)| if v > b.1 { (i, v) } else { b });
    assert!(max_dz > 0.01, "the tip rises: {max_dz} m");
    // Why r < 0.99 there: with q1 = −q2/2 link 2's tip starts at height (l₁ + l₂) cos(q2/2) and
    // can never rise above l₁ + l₂, so at small q2 the 0.2 s rise is capped far below the
    // ½ (DRME)z t² that a linear relation with Fig. 7 would need.
    let reach_len = 0.6;
    let mut capped = 0;
    for ((q2, dz), r) in push.q2.iter().zip(&push.tip_dz).zip(&push.reach) {
        let room = reach_len * (1.0 - (q2.to_radians() / 2.0).cos());
        assert!(*dz <= room + 1e-9, "q2 {q2}: rose {dz} m, room {room} m");
        if 0.5 * r * push.duration * push.duration > 2.0 * room {
            capped += 1;
        }
    }
    assert!(capped >= 5, "{capped} arms capped by the workspace");
}

#[test]
fn fig6_row_reports_r_and_peaks_per_duration_without_a_verdict() {
    let (_, s) = run();
    let push = &s.push;
    let md = s.markdown();
    let row = |start: &str| -> String {
        let lines: Vec<&str> = md.lines().filter(|l| l.starts_with(start)).collect();
        assert_eq!(lines.len(), 1, "{start}: {md}");
        lines[0].to_string()
    };
    let r_row = row("| Fig. 6 vs Fig. 7");
    // the paper's words, not a threshold it never gave, and no pass/fail
    assert!(
        r_row.contains("\"shows a trend similar\" (no number)"),
        "{r_row}"
    );
    assert!(r_row.ends_with("| — |"), "{r_row}");
    for verdict in ["r ≥ 0.99", "r < 0.99", "**no**"] {
        assert!(!md.contains(verdict), "{verdict}: {md}");
    }
    // r after every push duration, in time order, the 0.2 s one last
    let mut expected: Vec<String> = push
        .horizons
        .iter()
        .map(|h| format!("{} s: {:.4}", h.t, h.pearson))
        .collect();
    expected.push(format!("{} s: {:.4}", push.duration, push.pearson));
    assert_eq!(expected.len(), 4);
    assert!(r_row.contains(&expected.join(", ")), "{r_row}");
    // where each curve peaks: the q2 of the largest value of each series
    let peak_q2 = |v: &[f64]| {
        let k = (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
        push.q2[k]
    };
    let p_row = row("| where each curve peaks (q2)");
    assert!(
        p_row.contains(&format!("(DRME)z: {}° (", peak_q2(&push.reach))),
        "{p_row}"
    );
    for h in &push.horizons {
        let at = format!("Δz after {} s: {}° (", h.t, peak_q2(&h.tip_dz));
        assert!(p_row.contains(&at), "{at} not in {p_row}");
    }
    let last = format!("Δz after {} s: {}° (", push.duration, peak_q2(&push.tip_dz));
    assert!(p_row.contains(&last), "{p_row}");
    // the short push peaks where (DRME)z does, the long one later: the curves move apart
    assert!((peak_q2(&push.horizons[0].tip_dz) - peak_q2(&push.reach)).abs() <= 2.0);
    assert!(peak_q2(&push.tip_dz) > peak_q2(&push.reach) + 10.0);
    // the hand-drift row keeps its verdict: the paper does hold the hand
    assert!(row("| largest hand drift").contains("| yes (< 1e-6 m) |"));
}

#[test]
fn every_listed_png_decodes_at_its_stated_size_and_every_file_is_there() {
    let (out, s) = run();
    let names: Vec<&str> = s.figures.iter().map(|f| f.file.as_str()).collect();
    for expected in [
        "fig5_paper.png",
        "fig5_paper-rod.png",
        "fig6_displacement.png",
        "fig6_vs_fig7.png",
        "fig7_drme_z.png",
        "fig8_drme.png",
        "fig2_dme_drme.png",
    ] {
        assert!(
            names.contains(&expected),
            "{expected} missing from {names:?}"
        );
    }
    for f in &s.figures {
        let img = image::open(out.join(&f.file))
            .unwrap_or_else(|e| panic!("{}: {e}", f.file))
            .to_rgb8();
        assert_eq!(img.dimensions(), (f.width, f.height), "{}", f.file);
        assert!(f.width >= 400 && f.height >= 300, "{} is too small", f.file);
        // not blank: a figure has more than a handful of colours
        let first = img.get_pixel(0, 0);
        assert!(
            img.pixels().filter(|p| *p != first).count() > 1000,
            "{}",
            f.file
        );
        assert!(!f.caption.is_empty());
    }
    for dir in &s.maps {
        let meta = MapMeta::load(&out.join(dir)).unwrap();
        for m in &meta.maps {
            assert!(out.join(dir).join(&m.file).is_file(), "{dir}/{}", m.file);
        }
    }
    // summary.json holds what reproduce returned; summary.md its table
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json, serde_json::to_value(s).unwrap());
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(md, s.markdown());
    assert!(md.contains("| (118°, 141°) | (118°, 141°)"), "{md}");
    let csv = std::fs::read_to_string(out.join("fig6_fig7.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + s.push.q2.len());
    // nothing half-written is left behind
    let leftovers: Vec<_> = walk(out)
        .into_iter()
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            name.starts_with('.') || name.ends_with(".tmp")
        })
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn bad_options_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    let mut backend = CpuBackend {
        precision: Precision::F32,
    };
    let opts = PaperOptions {
        resolution: 1,
        ..PaperOptions::default()
    };
    let e = reproduce(&mut backend, &opts, &out, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("resolution 1"), "{e}");
    assert!(!out.exists());
}

#[test]
fn drmap_paper_prints_the_table_and_writes_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    let assert = drmap()
        .args(["paper", "--out"])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("| quantity | paper | drmap | agrees |"),
        "{stdout}"
    );
    assert!(
        stdout
            .contains("| DRMM₂ peak (q2, q4), `paper` (I = m l²/3) | (118°, 141°) | (118°, 141°)"),
        "{stdout}"
    );
    assert!(stdout.contains("| (90°, 90°) | (90°, 90°)"), "{stdout}");
    assert!(stdout.contains("Pearson r"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["resolution"], 512);
    for f in json["figures"].as_array().unwrap() {
        let img = image::open(out.join(f["file"].as_str().unwrap())).unwrap();
        assert_eq!(img.width() as u64, f["width"].as_u64().unwrap());
        assert_eq!(img.height() as u64, f["height"].as_u64().unwrap());
    }
    assert_eq!(
        MapMeta::load(&out.join("maps/paper")).unwrap().shape,
        [512, 512]
    );
}

#[test]
fn drmap_paper_json_and_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    let assert = drmap()
        .args([
            "paper",
            "--backend",
            "cpu",
            "--resolution",
            "32",
            "--json",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let printed: serde_json::Value = serde_json::from_slice(&assert.get_output().stdout).unwrap();
    let written: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(printed, written);
    assert_eq!(printed["backend"]["backend"], "cpu");
    assert_eq!(printed["peaks"][0]["at"], serde_json::json!([118.0, 141.0]));
    let quiet = drmap()
        .args([
            "paper",
            "--backend",
            "cpu",
            "--resolution",
            "16",
            "-q",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    assert!(quiet.get_output().stdout.is_empty() && quiet.get_output().stderr.is_empty());
    drmap()
        .args(["paper", "--resolution", "1", "--out"])
        .arg(dir.path().join("never"))
        .assert()
        .failure()
        .stderr(predicates::str::contains("resolution 1"));
    assert!(!dir.path().join("never").exists());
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

#[test]
fn map_png_draws_each_map_beside_its_npy() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    drmap()
        .current_dir(dir.path())
        .arg("map")
        .args(SLICE)
        .args([
            "--index",
            "drmm,rmm",
            "--link",
            "2",
            "--backend",
            "cpu",
            "-q",
        ])
        .args(["--png", "--colormap", "magma", "--log", "--clip", "1,99"])
        .args(["--png-size", "370,230", "--out"])
        .arg(&out)
        .assert()
        .success();
    for name in ["drmm_2", "rmm_2"] {
        assert!(out.join(format!("{name}.npy")).is_file());
        let img = image::open(out.join(format!("{name}.png")))
            .unwrap()
            .to_rgb8();
        // the plot area as asked, plus axes, title and colour bar
        assert!(
            img.width() > 370 && img.height() > 230,
            "{:?}",
            img.dimensions()
        );
        assert!(img.width() < 370 + 400 && img.height() < 230 + 250);
    }
    // the same map without options: a different (viridis, linear) picture
    let plain = dir.path().join("plain");
    drmap()
        .current_dir(dir.path())
        .arg("map")
        .args(SLICE)
        .args([
            "--index",
            "drmm",
            "--link",
            "2",
            "--backend",
            "cpu",
            "-q",
            "--png",
            "--out",
        ])
        .arg(&plain)
        .assert()
        .success();
    assert_ne!(
        std::fs::read(plain.join("drmm_2.png")).unwrap(),
        std::fs::read(out.join("drmm_2.png")).unwrap()
    );

    // a 1-axis map is drawn as a line plot
    let line = dir.path().join("line");
    drmap()
        .current_dir(dir.path())
        .args(["map", "--preset", "paper", "--axis", "q2=1:179:45"])
        .args([
            "--set",
            "q4=130",
            "--set",
            "q1=-q2/2",
            "--set",
            "q3=-(q2+130)/2",
        ])
        .args(["--index", "reach", "--link", "2", "--backend", "cpu", "-q"])
        .args(["--png", "--png-size", "500,300", "--out"])
        .arg(&line)
        .assert()
        .success();
    let img = image::open(line.join("reach_2.png")).unwrap();
    assert!(img.width() > 500 && img.height() > 300);
}

#[test]
fn map_png_refusals_come_before_any_computing() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (
            &[
                "--axis",
                "q2=1:179:5",
                "--axis",
                "q3=1:9:3",
                "--axis",
                "q4=1:9:3",
                "--png",
            ],
            "3 axes",
        ),
        (&["--axis", "q2=1:179:5", "--png", "--log"], "1 axis"),
        (&["--slice", "paper", "--png", "--colormap", "jet"], "jet"),
        (&["--slice", "paper", "--png", "--clip", "99,1"], "--clip"),
        (
            &["--slice", "paper", "--png", "--png-size", "10"],
            "--png-size",
        ),
        (&["--slice", "paper", "--png", "--shard", "1/2"], "shard"),
    ];
    for (k, (args, expected)) in cases.iter().enumerate() {
        let out = dir.path().join(format!("o{k}"));
        drmap()
            .current_dir(dir.path())
            .args(["map", "--preset", "paper", "--backend", "cpu"])
            .args(*args)
            .arg("--out")
            .arg(&out)
            .assert()
            .failure()
            .stderr(predicates::str::contains(*expected));
        assert!(!out.exists(), "case {k} wrote {out:?}");
    }
    // picture options without --png are a usage error
    drmap()
        .current_dir(dir.path())
        .args([
            "map", "--preset", "paper", "--slice", "paper", "--log", "--out",
        ])
        .arg(dir.path().join("x"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--png"));
}

#[test]
fn reproduces_on_the_gpu_too() {
    use drmap::engine::gpu::{GpuBackend, GpuContext, GpuSelect};
    let ctx = match GpuContext::new(&GpuSelect::default()) {
        Ok(ctx) => ctx,
        Err(e @ drmap::Error::NoAdapter(_)) => {
            if std::env::var("DRMAP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("DRMAP_REQUIRE_GPU=1 and {e}");
            }
            eprintln!("SKIP: no GPU adapter: {e}");
            return;
        }
        Err(e) => panic!("the GPU adapter exists but failed: {e}"),
    };
    let mut gpu = GpuBackend::new(&ctx, Precision::F32).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = PaperOptions {
        resolution: 32,
        ..PaperOptions::default()
    };
    let s = reproduce(&mut gpu, &opts, dir.path(), &mut |_| {}).unwrap();
    assert_eq!(s.backend.backend, "gpu");
    let (_, cpu) = run();
    for (g, c) in s.peaks.iter().zip(&cpu.peaks) {
        // docs/accuracy.md#peaks: the same cell, or a neighbour within 1e-5 relative of the peak
        let same = g.at == c.at;
        let near = (g.at[0] - c.at[0]).abs() <= 1.0
            && (g.at[1] - c.at[1]).abs() <= 1.0
            && (g.value - c.value).abs() <= 1e-5 * c.value;
        assert!(
            same || near,
            "{} {}: gpu {:?}, cpu {:?}",
            g.preset,
            g.map,
            g.at,
            c.at
        );
        assert!((g.value - c.value).abs() <= 1e-3 * c.value);
    }
    assert!((s.push.pearson - cpu.push.pearson).abs() < 1e-4);
}
