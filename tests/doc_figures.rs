//! Every figure that README.md and docs/ give as computed (a mean, an error, a correlation, a
//! peak, an operation count) is computed again here, from a source independent of the text, and
//! compared with the figure **as the text prints it**: each test reads its figures out of the
//! Markdown (by the words before them), so that neither the text nor the computation can change
//! without this test failing. A figure shown with d digits must be the computed value rounded
//! to d digits; a figure the text gives as a bound ("at most", "or better") must bound it.
//!
//! The text names this file next to each such figure. Speeds and timings are not here: they
//! depend on the machine, and the text names the command or script that prints them
//! (`drmap bench`, `scripts/readme-bench.sh`, `scripts/shader-compile.sh`) with the machine and
//! the date.

mod common;
use assert_cmd::Command;
use drmap::engine::cpu::CpuBackend;
use drmap::engine::reference::ReferenceBackend;
use drmap::engine::{Backend, Job, Kind, Precision, Quantity, Tile, collect, tiles};
use drmap::indices::{IndexOptions, Workspace, singular_values};
use drmap::load::urdf::ChainOptions;
use drmap::model::{Model, Task};
use drmap::slice::Slice;
use drmap::testing::random_chain;
use nalgebra::{DMatrix, Matrix2, SMatrix};
use rand::{Rng, SeedableRng, rngs::StdRng};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

// ---------------------------------------------------------------------------------------------
// Reading figures out of the text.

/// A file of the repository with its line breaks and runs of spaces made single spaces, so
/// that a sentence reads the same however it is wrapped.
fn flat(file: &str) -> String {
    let text = std::fs::read_to_string(root().join(file)).unwrap();
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A number as the text prints it.
#[derive(Debug, Clone)]
struct Shown {
    /// What was read, e.g. `1.0·10⁻⁴`.
    text: String,
    value: f64,
    /// One unit in the last printed digit (0 for a bare power of ten such as `10⁻¹²`).
    unit: f64,
}

fn superscript(c: char) -> Option<i32> {
    "⁰¹²³⁴⁵⁶⁷⁸⁹".chars().position(|d| d == c).map(|d| d as i32)
}

/// Parses the number at the start of `s`: `2.52`, `0.9999`, `6 866` (a space before each group
/// of three digits), `1.0·10⁻⁴`, `10⁻¹²`, `55` (a unit such as `°` may follow). `None` if `s`
/// does not start with one.
fn parse_shown(s: &str) -> Option<Shown> {
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    let mut digits = String::new();
    let mut decimals: Option<i32> = None;
    let negative = chars.first() == Some(&'−') || chars.first() == Some(&'-');
    if negative {
        i += 1;
    }
    while i < chars.len() {
        let c = chars[i];
        if c.is_ascii_digit() {
            digits.push(c);
            if let Some(d) = decimals.as_mut() {
                *d += 1;
            }
            i += 1;
        } else if c == '.'
            && decimals.is_none()
            && chars.get(i + 1).is_some_and(|c| c.is_ascii_digit())
        {
            decimals = Some(0);
            i += 1;
        } else if (c == ' ' || c == '\u{202f}' || c == '\u{2009}')
            && decimals.is_none()
            && !digits.is_empty()
            && chars.len() >= i + 4
            && chars[i + 1..i + 4].iter().all(|c| c.is_ascii_digit())
            && !chars
                .get(i + 4)
                .is_some_and(|c| c.is_ascii_digit() || *c == '.')
        {
            i += 1; // a thousands separator: "6 866"
        } else {
            break;
        }
    }
    if digits.is_empty() {
        return None;
    }
    let mut mantissa: f64 = digits.parse::<f64>().unwrap() / 10f64.powi(decimals.unwrap_or(0));
    let mut unit = 10f64.powi(-decimals.unwrap_or(0));
    let mut exponent = 0;
    let rest: String = chars[i..].iter().collect();
    let power = if let Some(p) = rest.strip_prefix("·10") {
        Some(p)
    } else if digits == "10"
        && decimals.is_none()
        && rest.starts_with(['⁻', '⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'])
    {
        // a bare power of ten: 10⁻¹²
        mantissa = 1.0;
        unit = 0.0;
        Some(rest.as_str())
    } else {
        None
    };
    let mut used = i;
    if let Some(p) = power {
        let mut sign = 1;
        let mut k = 0;
        let pc: Vec<char> = p.chars().collect();
        if pc.first() == Some(&'⁻') {
            sign = -1;
            k = 1;
        }
        let mut e = 0;
        let start = k;
        while let Some(d) = pc.get(k).and_then(|&c| superscript(c)) {
            e = 10 * e + d;
            k += 1;
        }
        if k > start {
            exponent = sign * e;
            used = chars.len() - rest.chars().count()
                + if rest.starts_with("·10") { 3 } else { 0 }
                + k;
        }
    }
    let scale = 10f64.powi(exponent);
    let text: String = chars[..used].iter().collect();
    Some(Shown {
        text,
        value: if negative {
            -mantissa * scale
        } else {
            mantissa * scale
        },
        unit: unit * scale,
    })
}

/// The number that follows `before` in `file` (flattened); `before` must occur exactly once.
fn figure(file: &str, before: &str) -> Shown {
    let text = flat(file);
    let hits: Vec<usize> = text.match_indices(before).map(|(at, _)| at).collect();
    assert_eq!(
        hits.len(),
        1,
        "{file}: \"{before}\" occurs {} times (the figure it leads to must be unambiguous)",
        hits.len()
    );
    let after = text[hits[0] + before.len()..].trim_start();
    parse_shown(after).unwrap_or_else(|| {
        panic!(
            "{file}: no number after \"{before}\": \"{}…\"",
            &after[..after.len().min(40)]
        )
    })
}

/// Asserts that `computed`, rounded as the text rounds it, is the text's figure.
fn assert_shown(computed: f64, shown: &Shown, what: &str) {
    assert!(
        shown.unit > 0.0,
        "{what}: {} is a bound, not a rounded value",
        shown.text
    );
    assert!(
        (computed - shown.value).abs() <= 0.5 * shown.unit * (1.0 + 1e-9),
        "{what}: computed {computed:e}, the text says {}",
        shown.text
    );
    println!("{what}: {computed:e} (shown {})", shown.text);
}

/// Asserts that `computed` is at most the text's figure (a bound).
fn assert_at_most(computed: f64, shown: &Shown, what: &str) {
    assert!(
        computed <= shown.value,
        "{what}: computed {computed:e}, above the text's bound {}",
        shown.text
    );
    println!("{what}: {computed:e} (bound {})", shown.text);
}

/// The file's flattened text contains `phrase` (so that a test holding a figure the text
/// attributes to it can check that the text still names it).
fn assert_says(file: &str, phrase: &str) {
    assert!(
        flat(file).contains(phrase),
        "{file} no longer says \"{phrase}\""
    );
}

#[test]
fn numbers_are_read_as_printed() {
    let v = |s: &str| parse_shown(s).map(|x| (x.value, x.unit, x.text));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    let (x, u, t) = v("2.52 with").unwrap();
    assert!(close(x, 2.52) && close(u, 0.01) && t == "2.52");
    let (x, u, t) = v("1.0·10⁻⁴ of").unwrap();
    assert!(
        close(x, 1e-4) && close(u, 1e-5) && t == "1.0·10⁻⁴",
        "{x} {u} {t}"
    );
    let (x, u, t) = v("10⁻¹² (").unwrap();
    assert!(close(x, 1e-12) && u == 0.0 && t == "10⁻¹²");
    let (x, u, _) = v("6 866 counted").unwrap();
    assert!(close(x, 6866.0) && close(u, 1.0));
    let (x, _, _) = v("55° (where").unwrap();
    assert!(close(x, 55.0));
    let (x, u, _) = v("3.4·10⁻¹³ or better").unwrap();
    assert!(close(x, 3.4e-13) && close(u, 1e-14));
    let (x, _, _) = v("6 014 and 7 549.").unwrap();
    assert!(close(x, 6014.0));
    assert!(v("about").is_none());
}

// ---------------------------------------------------------------------------------------------
// README.md#tracking-a-hand-path: the means of `drmap track` on the paper's line.

#[test]
fn readme_track_means_are_what_drmap_track_prints() {
    let file = "README.md";
    // The README's command, as its tracking block writes it.
    let args = [
        "track",
        "--preset",
        "paper",
        "--path",
        "examples/paper-line.csv",
        "--q0=-15,30,-60,100",
        "--objective",
        "drmm:2",
        "--method",
        "pinv,gradient,global",
    ];
    let readme = flat(file).replace(" \\ ", " ");
    assert!(
        readme.contains(&format!("drmap {}", args.join(" "))),
        "the README's tracking block no longer runs `drmap {}`",
        args.join(" ")
    );
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("drmap")
        .unwrap()
        .current_dir(root())
        .args(args)
        .arg("--out")
        .arg(tmp.path().join("track.csv"))
        .args(["--json", "-q"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mean = |method: &str| {
        json["methods"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["method"] == method)
            .unwrap()["mean"]
            .as_f64()
            .unwrap()
    };
    println!(
        "means: pinv {} gradient {} global {}",
        mean("pinv"),
        mean("gradient"),
        mean("global")
    );
    assert_says(file, "`tests/doc_figures.rs` runs that command");
    assert_shown(
        mean("pinv"),
        &figure(file, "the mean DRMM of link 2 along the path:"),
        "pinv mean",
    );
    assert_shown(
        mean("gradient"),
        &figure(file, "with `pinv`,"),
        "gradient mean",
    );
    assert_shown(
        mean("global"),
        &figure(file, "with `gradient` and"),
        "global mean",
    );

    // "whose best sequence runs on the other elbow branch": q4 < 0 at every sample of global's,
    // > 0 at every sample of gradient's (which starts from --q0, q4 = 100°).
    assert_says(
        file,
        "runs on the other elbow branch (q4 < 0 at every sample",
    );
    let q4 = |method: &str| -> Vec<f64> {
        let text = std::fs::read_to_string(tmp.path().join(format!("track_{method}.csv"))).unwrap();
        let mut lines = text.lines();
        let k = lines
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "q4")
            .unwrap();
        lines
            .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
            .collect()
    };
    assert!(q4("global").iter().all(|&v| v < 0.0));
    assert!(q4("gradient").iter().all(|&v| v > 0.0));

    // "(101 samples, 2 s)"
    let path = std::fs::read_to_string(root().join("examples/paper-line.csv")).unwrap();
    let t: Vec<f64> = path
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(
        t.len() as f64,
        figure(file, "`examples/paper-line.csv` (").value
    );
    assert_eq!(
        t[t.len() - 1] - t[0],
        figure(file, "`examples/paper-line.csv` (101 samples,").value
    );
}

// ---------------------------------------------------------------------------------------------
// The paper's figures: README.md#limitations (Fig. 6 against Fig. 7) and the peak of
// `paper-rod` (README.md#robots, docs/conventions.md#presets).

#[test]
fn fig6_correlations_and_peaks_are_what_drmap_paper_reports() {
    use drmap::analysis::paper::{PaperOptions, reproduce};
    let tmp = tempfile::tempdir().unwrap();
    let mut backend = CpuBackend {
        precision: Precision::F32,
    };
    let opts = PaperOptions {
        resolution: 16,
        ..PaperOptions::default()
    };
    let s = reproduce(&mut backend, &opts, tmp.path(), &mut |_| {}).unwrap();
    let push = &s.push;
    let file = "README.md";
    let horizon = |t: f64| push.horizons.iter().find(|h| h.t == t).unwrap();
    let argmax0 = |v: &[f64]| push.q2[(0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap()];
    println!(
        "r {:?}, 0.2 s {}; peaks reach {} dz0.02 {} dz0.2 {}",
        push.horizons
            .iter()
            .map(|h| (h.t, h.pearson))
            .collect::<Vec<_>>(),
        push.pearson,
        argmax0(&push.reach),
        argmax0(&horizon(0.02).tip_dz),
        argmax0(&push.tip_dz)
    );
    assert_says(file, "`tests/doc_figures.rs` holds these figures");
    assert_shown(
        horizon(0.02).pearson,
        &figure(file, "Pearson r ="),
        "r after 0.02 s",
    );
    assert_shown(
        horizon(0.05).pearson,
        &figure(file, "after 0.02 s,"),
        "r after 0.05 s",
    );
    assert_shown(
        push.pearson,
        &figure(file, "after 0.05 s, but"),
        "r after 0.2 s",
    );
    let argmax = |v: &[f64]| {
        let k = (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
        push.q2[k]
    };
    let reach_peak = argmax(&push.reach);
    assert_eq!(reach_peak, argmax(&horizon(0.02).tip_dz));
    assert_shown(
        reach_peak,
        &figure(file, "the rise's peak moves from q2 ="),
        "(DRME)z and 0.02 s peak",
    );
    assert_shown(
        argmax(&push.tip_dz),
        &figure(file, "after 0.02 s to"),
        "0.2 s peak",
    );

    // paper-rod's DRMM peak on the 1° grid
    let rod = s
        .peaks
        .iter()
        .find(|p| p.preset == "paper-rod" && p.map == "drmm_2")
        .unwrap();
    for (file, before) in [
        ("README.md", "the DRMM peak moves from (118°, 141°) to ("),
        ("docs/conventions.md", "Its DRMM peak moves to ("),
    ] {
        assert_shown(rod.at[0], &figure(file, before), "paper-rod peak q2");
        let q4 = figure(file, &format!("{before}{}°,", rod.at[0]));
        assert_shown(rod.at[1], &q4, "paper-rod peak q4");
    }
}

// ---------------------------------------------------------------------------------------------
// Operation counts (README.md#performance, docs/closed-form.md#the-null-space-form): what
// `drmap bench` counts, by running the kernels on a counting number type.

#[test]
fn operation_counts_are_what_the_counting_kernel_gives() {
    use drmap::analysis::bench::{SpatialShape, operations_per_configuration};
    use drmap::model::planar::Robot;
    // the bench's paper job: the DRMMs of the paper arm over its slice
    let paper = Job::builder(
        Robot::preset("paper").unwrap().model().unwrap(),
        Slice::paper(16),
    )
    .build()
    .unwrap();
    let planar = operations_per_configuration(&paper).unwrap();
    println!("planar {planar}");
    let count = |name: &str| {
        let shape = SpatialShape::parse(name).unwrap();
        operations_per_configuration(&shape.job(shape.steps).unwrap()).unwrap()
    };
    let spatial: Vec<(&str, f64)> = [
        "pa10-position-1024",
        "pa10-pose-1024",
        "panda-position-1024",
        "panda-pose-1024",
    ]
    .into_iter()
    .map(|s| (s, count(s)))
    .collect();
    println!("{spatial:?}");
    assert_shown(
        planar,
        &figure("README.md", "The CPU twin does"),
        "planar twin operations",
    );
    let lo = spatial.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    let hi = spatial.iter().map(|s| s.1).fold(0.0, f64::max);
    assert_shown(
        lo,
        &figure("README.md", "The spatial twin does"),
        "fewest spatial operations",
    );
    let shown_lo = figure("README.md", "The spatial twin does").text;
    assert_shown(
        hi,
        &figure("README.md", &format!("The spatial twin does {shown_lo} to")),
        "most spatial operations",
    );
    assert_shown(
        count("panda-position-1024"),
        &figure("docs/closed-form.md", "position task the engines do"),
        "panda position operations",
    );
}

// ---------------------------------------------------------------------------------------------
// docs/tracking.md#simulating-a-tracked-trajectory: the default gains.

#[test]
fn the_default_tracking_gains_halve_an_error_in_the_time_the_text_says() {
    let file = "docs/tracking.md";
    let kp = figure(file, "by default K_p =").value;
    let kd = figure(file, "s⁻² and K_d =").value;
    let omega = kp.sqrt();
    assert_eq!(kd, 2.0 * omega, "critically damped");
    assert_eq!(omega, figure(file, "(critically damped at").value);
    // e(t) = (1 + ωt) e^(−ωt) e(0) for a critically damped error from rest: halved where
    // (1 + x) e^(−x) = 1/2, x = ωt
    let (mut a, mut b) = (0.0f64, 10.0f64);
    for _ in 0..200 {
        let x = 0.5 * (a + b);
        if (1.0 + x) * (-x).exp() > 0.5 {
            a = x;
        } else {
            b = x;
        }
    }
    assert_shown(
        a / omega,
        &figure(file, "an error halves in about"),
        "halving time",
    );
}

// ---------------------------------------------------------------------------------------------
// The spatial closed form against the reference (docs/closed-form.md#spatial-arms).

fn chain_job(model: &Model, slice: Slice, quantities: Vec<Quantity>) -> Job {
    Job::builder(model.clone(), slice)
        .quantities(quantities)
        .reach_dir([0.3, -0.5, 0.8])
        .build()
        .unwrap()
}

/// The CPU twin in tiles of 37 cells (as tests/chain.rs runs it).
fn twin(job: &Job, precision: Precision) -> Vec<Vec<f64>> {
    let mut maps = vec![Vec::new(); job.quantities.len()];
    let ts: Vec<Tile> = tiles(job.len(), 37);
    CpuBackend { precision }
        .run(job, &ts, &mut |tile, data| {
            for (q, map) in maps.iter_mut().enumerate() {
                map.extend((0..tile.len).map(|c| data.get(q, tile.len, c)));
            }
            Ok(())
        })
        .unwrap();
    maps
}

/// Per map: (max |Δ| / max |reference|, largest relative error where |reference| > 1e−6 of its
/// max, cells NaN on one side only), over the cells `mask` keeps.
fn errors(want: &[Vec<f64>], got: &[Vec<f64>], mask: Option<&[bool]>) -> Vec<(f64, f64, usize)> {
    want.iter()
        .zip(got)
        .map(|(w, g)| {
            let keep = |i: usize| mask.is_none_or(|m| m[i]);
            let max = (0..w.len())
                .filter(|&i| keep(i) && w[i].is_finite())
                .fold(0.0f64, |m, i| m.max(w[i].abs()));
            let (mut abs, mut rel, mut nan) = (0.0f64, 0.0f64, 0);
            for i in (0..w.len()).filter(|&i| keep(i)) {
                if w[i].is_nan() != g[i].is_nan() {
                    nan += 1;
                } else if w[i].is_finite() {
                    let d = (g[i] - w[i]).abs();
                    assert!(!d.is_nan());
                    abs = abs.max(d);
                    if w[i].abs() > 1e-6 * max {
                        rel = rel.max(d / w[i].abs());
                    }
                }
            }
            (if max > 0.0 { abs / max } else { abs }, rel, nan)
        })
        .collect()
}

/// Lightens the last three bodies to 10⁻⁴ of their mass and inertia, as tests/chain.rs does.
fn light_wrist(model: &Model) -> Model {
    let mut model = model.clone();
    let n = model.n();
    for b in &mut model.bodies[n - 3..] {
        b.mass *= 1e-4;
        b.rot *= 1e-4;
    }
    drmap::load::check(model).unwrap()
}

/// tests/chain.rs's light-wrist chains and slices (seed 99).
fn chain_rs_light_wrists() -> Vec<(String, Model, Slice)> {
    let mut rng = StdRng::seed_from_u64(99);
    [
        (5, Task::Position),
        (7, Task::Position),
        (7, Task::Pose),
        (9, Task::Position),
        (9, Task::Pose),
    ]
    .into_iter()
    .map(|(n, task)| {
        let model = light_wrist(&random_chain(&mut rng, n, task));
        let slice = common::random_slice(&mut rng, &model, 2, 13);
        (format!("light wrist {n} {task:?}"), model, slice)
    })
    .collect()
}

#[test]
fn light_wrist_figures_of_the_closed_form() {
    let file = "docs/closed-form.md";
    let (mut f64_rel, mut f32_of_max) = (0.0f64, 0.0f64);
    let (mut plain_e1, mut plain_e2) = (0.0f64, 0.0f64);
    for (what, model, slice) in chain_rs_light_wrists() {
        let job = chain_job(&model, slice, common::fast_path_quantities(&model));
        let want = collect(&mut ReferenceBackend, &job).unwrap();
        for (e, q) in errors(&want, &twin(&job, Precision::F64), None)
            .iter()
            .zip(&job.quantities)
        {
            assert_eq!(e.2, 0, "{what} {}: NaN mismatches in f64", q.name());
            f64_rel = f64_rel.max(e.1);
        }
        let mask = drmap::run::check::well_conditioned(&job);
        for (e, q) in errors(&want, &twin(&job, Precision::F32), Some(&mask))
            .iter()
            .zip(&job.quantities)
        {
            assert_eq!(e.2, 0, "{what} {}: NaN mismatches in f32", q.name());
            f32_of_max = f32_of_max.max(e.0);
        }
        // What the plain √e₁ (rank 1) or √e₂ (rank 2) would give instead of the product of
        // the r largest singular values of Λⱼ, by the reference's SVD of Λⱼ.
        let ranks = model.ranks().drmm.clone();
        for i in 0..job.len() {
            let q = drmap::engine::reference::config(&job, i);
            if !model.within_limits(&q) {
                continue;
            }
            let ws = Workspace::new(&model, &q).unwrap();
            if ws.hand_singular() {
                continue;
            }
            for (j, &r) in ranks.iter().enumerate() {
                let s = singular_values(&ws.lambda(j + 1));
                let (s1, s2, s3) = (
                    s[0],
                    s.get(1).copied().unwrap_or(0.0),
                    s.get(2).copied().unwrap_or(0.0),
                );
                match r {
                    1 if s1 > 0.0 => {
                        let e1 = (s1 * s1 + s2 * s2 + s3 * s3).sqrt();
                        plain_e1 = plain_e1.max((e1 - s1) / s1);
                    }
                    2 if s1 * s2 > 0.0 => {
                        let e2 = (s1 * s1 * s2 * s2 + s1 * s1 * s3 * s3 + s2 * s2 * s3 * s3).sqrt();
                        plain_e2 = plain_e2.max((e2 - s1 * s2) / (s1 * s2));
                    }
                    _ => {}
                }
            }
        }
    }
    println!(
        "light wrists: f64 rel {f64_rel:e}, f32 of max {f32_of_max:e}, plain √e₁ {plain_e1:e}, √e₂ {plain_e2:e}"
    );
    assert_says(file, "`tests/doc_figures.rs` computes these figures");
    assert_shown(
        plain_e1,
        &figure(file, "the plain √e₁ would err by up to"),
        "plain √e₁",
    );
    assert_shown(plain_e2, &figure(file, "and √e₂ by up to"), "plain √e₂");
    assert_at_most(
        f64_rel,
        &figure(file, "the roots agree with the reference to"),
        "f64 light wrists",
    );
    assert_shown(
        f32_of_max,
        &figure(file, "the worst f32 error is"),
        "f32 light wrists",
    );
}

/// The rows of the light-wrist table of docs/closed-form.md#the-null-space-form: three random
/// chains per row (seed 121), each lightened and on an 11 × 11 slice.
#[test]
fn the_null_space_table_and_the_ordinary_chains() {
    let file = "docs/closed-form.md";
    let text = std::fs::read_to_string(root().join(file)).unwrap();
    let rows: Vec<(usize, Task, Shown)> = text
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l
                .trim()
                .trim_matches('|')
                .split('|')
                .map(str::trim)
                .collect();
            let (joints, task) = cells.first()?.split_once(" joints, ")?;
            let task = match task {
                "position" => Task::Position,
                "pose" => Task::Pose,
                _ => return None,
            };
            Some((joints.parse().ok()?, task, parse_shown(cells.get(1)?)?))
        })
        .collect();
    assert!(rows.len() >= 5, "the table has {} rows", rows.len());
    let mut rng = StdRng::seed_from_u64(121);
    let (mut ordinary_lo, mut ordinary_hi) = (f64::INFINITY, 0.0f64);
    let mut worsts = Vec::new();
    let mut cond = 0.0f64;
    for (n, task, _) in &rows {
        let mut worst_light = 0.0f64;
        for _ in 0..3 {
            let model = random_chain(&mut rng, *n, *task);
            let slice = common::random_slice(&mut rng, &model, 2, 11);
            let drmms = |m: &Model| Quantity::select(m.ranks(), &[Kind::Drmm], &[]).unwrap();
            for (light, model) in [(false, model.clone()), (true, light_wrist(&model))] {
                let job = chain_job(&model, slice.clone(), drmms(&model));
                let want = collect(&mut ReferenceBackend, &job).unwrap();
                let mask = drmap::run::check::well_conditioned(&job);
                let got = twin(&job, Precision::F32);
                if light {
                    for i in 0..job.len() {
                        let q = drmap::engine::reference::config(&job, i);
                        if model.within_limits(&q) {
                            let s = singular_values(&Workspace::new(&model, &q).unwrap().m);
                            cond = cond.max(s[0] / s[s.len() - 1]);
                        }
                    }
                }
                let worst = errors(&want, &got, Some(&mask))
                    .iter()
                    .fold(0.0f64, |w, e| {
                        assert_eq!(e.2, 0, "{n} {task:?} light {light}: NaN mismatches");
                        w.max(e.0)
                    });
                if light {
                    worst_light = worst_light.max(worst);
                } else {
                    ordinary_lo = ordinary_lo.min(worst);
                    ordinary_hi = ordinary_hi.max(worst);
                }
            }
        }
        println!("row {n} {task:?}: light {worst_light:e}");
        worsts.push(worst_light);
    }
    println!("ordinary {ordinary_lo:e} … {ordinary_hi:e}; cond(M) up to {cond:e}");
    assert_shown(
        cond,
        &figure(file, "cond(M) up to"),
        "cond(M) of the light-wrist chains",
    );
    for ((n, task, shown), worst) in rows.iter().zip(&worsts) {
        assert_shown(*worst, shown, &format!("light wrist {n} joints {task:?}"));
    }
    assert_says(file, "`tests/doc_figures.rs` computes the table");
    let lo = figure(
        file,
        "With ordinary inertia (the same chains before lightening) the engine errs by",
    );
    assert_shown(ordinary_lo, &lo, "ordinary chains, least");
    assert_shown(
        ordinary_hi,
        &figure(file, &format!("the engine errs by {} to", lo.text)),
        "ordinary chains, most",
    );
}

/// tests/chain.rs's presets and random chains in f64 (docs/closed-form.md#the-null-space-form).
#[test]
fn f64_agreement_on_the_presets_and_random_chains() {
    let mut jobs = Vec::new();
    for name in ["pa10", "panda"] {
        for task in [Task::Position, Task::Pose] {
            let opts = ChainOptions {
                task,
                ..ChainOptions::default()
            };
            let model = Model::preset(name, &opts).unwrap();
            let mut rng = StdRng::seed_from_u64(7);
            for axes in 1..=3 {
                let steps = [97, 15, 6][axes - 1];
                let slice = common::random_slice(&mut rng, &model, axes, steps);
                jobs.push(chain_job(
                    &model,
                    slice,
                    common::fast_path_quantities(&model),
                ));
            }
        }
    }
    let mut rng = StdRng::seed_from_u64(2026);
    for n in 3..=12 {
        for task in [Task::Position, Task::Pose] {
            let model = random_chain(&mut rng, n, task);
            let axes = 1 + n % 3;
            let steps = [61, 9, 4][axes - 1];
            let slice = common::random_slice(&mut rng, &model, axes, steps);
            jobs.push(chain_job(
                &model,
                slice,
                common::fast_path_quantities(&model),
            ));
        }
    }
    let mut worst = 0.0f64;
    for job in &jobs {
        let want = collect(&mut ReferenceBackend, job).unwrap();
        for e in errors(&want, &twin(job, Precision::F64), None) {
            assert_eq!(e.2, 0);
            worst = worst.max(e.1);
        }
    }
    println!("f64 presets and random chains: {worst:e}");
    assert_at_most(
        worst,
        &figure(
            "docs/closed-form.md",
            "in f64 the engine agrees with the reference to",
        ),
        "f64 presets and random chains",
    );
}

// ---------------------------------------------------------------------------------------------
// docs/closed-form.md#products-of-singular-values: the Gram–Schmidt form against the Schur
// complement in f32, both written here with nalgebra from the same f32 solves.

#[test]
fn gram_schmidt_against_the_schur_complement_in_f32() {
    use drmap::model::planar::Robot;
    let file = "docs/closed-form.md";
    let count = figure(file, "In f32, on").value as usize;
    let model = Robot::preset("paper").unwrap().model().unwrap();
    let n = model.n();
    let mut rng = StdRng::seed_from_u64(5);
    type M4 = SMatrix<f32, 4, 4>;
    type X = SMatrix<f32, 4, 2>;
    // rows y, z of a 3 × n Jacobian (the planar arm moves in the y–z plane), transposed
    let planar_t = |j: &DMatrix<f64>| X::from_fn(|r, c| j[(c + 1, r)] as f32);
    let rank = |j: usize| 2.min(j).min(n - j);
    // per link j = 1…3: (max |reference|, max |Δ| of Gram–Schmidt, of Schur)
    let mut acc = vec![(0.0f64, 0.0f64, 0.0f64); n - 1];
    let mut used = 0;
    for _ in 0..count {
        let q: Vec<f64> = (0..n)
            .map(|_| rng.random_range(-180.0..180.0f64).to_radians())
            .collect();
        let ws = Workspace::new(&model, &q).unwrap();
        let s = singular_values(ws.task());
        if s[1] < 1e-3 * s[0] {
            continue; // near the stretched arm: not compared (docs/accuracy.md#f32)
        }
        used += 1;
        let reference = drmap::indices::reference(&model, &q, &IndexOptions::default()).unwrap();
        let m = M4::from_fn(|r, c| ws.m[(r, c)] as f32);
        let chol = m.cholesky().unwrap();
        let xn = chol.solve(&planar_t(ws.task()));
        // U by Gram–Schmidt on Xₙ's columns
        let u1 = xn.column(0) / xn.column(0).norm();
        let v = xn.column(1) - u1 * u1.dot(&xn.column(1));
        let u2 = v / v.norm();
        let gram_n = Matrix2::from_fn(|r, c| xn.column(r).dot(&xn.column(c)));
        let gram_n_inv = gram_n.try_inverse().unwrap();
        for j in 1..n {
            let xj = chol.solve(&planar_t(&ws.jacobian(j)));
            // Gram–Schmidt form: Yⱼ = Xⱼ − U UᵀXⱼ, u₁ then u₂ from each column
            let y = X::from_fn(|_, _| 0.0);
            let mut y = y;
            for c in 0..2 {
                let mut col = xj.column(c).into_owned();
                col -= u1 * u1.dot(&col);
                col -= u2 * u2.dot(&col);
                y.set_column(c, &col);
            }
            let (a, b) = (y.column(0), y.column(1));
            let gs = match rank(j) {
                2 => a.norm() * (b - a * (a.dot(&b) / a.dot(&a))).norm(),
                _ => lambda_max(a.dot(&a), a.dot(&b), b.dot(&b)).sqrt(),
            };
            // Schur-complement form: Sⱼ = XⱼᵀXⱼ − XⱼᵀXₙ (XₙᵀXₙ)⁻¹ XₙᵀXⱼ
            let cross = xj.transpose() * xn;
            let sj = xj.transpose() * xj - cross * gram_n_inv * cross.transpose();
            let schur = match rank(j) {
                2 => (sj[(0, 0)] * sj[(1, 1)] - sj[(0, 1)] * sj[(1, 0)])
                    .max(0.0)
                    .sqrt(),
                _ => lambda_max(sj[(0, 0)], sj[(0, 1)], sj[(1, 1)]).sqrt(),
            };
            let want = reference.drmm[j - 1];
            let e = &mut acc[j - 1];
            e.0 = e.0.max(want.abs());
            e.1 = e.1.max((gs as f64 - want).abs());
            e.2 = e.2.max((schur as f64 - want).abs());
        }
    }
    let gs = acc.iter().map(|e| e.1 / e.0).fold(0.0, f64::max);
    let schur = acc.iter().map(|e| e.2 / e.0).fold(0.0, f64::max);
    println!("{used} of {count} configurations; per link {acc:?}");
    assert_says(file, "`tests/doc_figures.rs` writes both forms");
    assert_shown(
        gs,
        &figure(file, "this Gram–Schmidt form errs by at most"),
        "Gram–Schmidt in f32",
    );
    assert_shown(
        schur,
        &figure(file, "(XₙᵀXₙ)⁻¹XₙᵀXⱼ errs by up to"),
        "Schur complement in f32",
    );
}

/// The larger eigenvalue of [a b; b d].
fn lambda_max(a: f32, b: f32, d: f32) -> f32 {
    let h = 0.5 * (a - d);
    0.5 * (a + d) + (h * h + b * b).sqrt()
}

// ---------------------------------------------------------------------------------------------
// docs/atlas.md#choosing-the-pair: why the mean of absolute values and not of squares.

/// Every link's DRMM at q (NaN where the hand is singular), by the reference's SVD of Λⱼ.
fn drmms(model: &Model, q: &[f64]) -> Vec<f64> {
    let ws = Workspace::new(model, q).unwrap();
    let singular = ws.hand_singular();
    model
        .ranks()
        .drmm
        .iter()
        .enumerate()
        .map(|(j, &r)| {
            if singular || r == 0 {
                f64::NAN
            } else {
                singular_values(&ws.lambda(j + 1)).iter().take(r).product()
            }
        })
        .collect()
}

/// Each link's pair of joints from `samples` configurations drawn with `seed`, by the mean of
/// |wₖ ∂drmm_j/∂qₖ| (what the atlas takes) and by the mean of its square, computed here as
/// docs/atlas.md#choosing-the-pair describes (central differences of the reference's DRMM,
/// step 10⁻⁵, samples where σ_r/σ₁ of the hand's task is below 10⁻² left out).
fn pairs(model: &Model, samples: usize, seed: u64) -> (Vec<[usize; 2]>, Vec<[usize; 2]>) {
    use rayon::prelude::*;
    let n = model.n();
    let ranges: Vec<[f64; 2]> = model.joints.iter().map(|j| j.sample_range()).collect();
    let links = model.ranks().links(Kind::Drmm);
    let mut rng = StdRng::seed_from_u64(seed);
    let configs: Vec<Vec<f64>> = (0..samples)
        .map(|_| {
            ranges
                .iter()
                .map(|&[lo, hi]| rng.random_range(lo..=hi))
                .collect()
        })
        .collect();
    let rows: Vec<Option<Vec<Vec<f64>>>> = configs
        .par_iter()
        .map(|q| {
            let s = singular_values(&drmap::algorithm::task_jacobian(
                model,
                &drmap::algorithm::Frames::new(model, q),
            ));
            if s[model.ranks().task - 1] < 1e-2 * s[0] {
                return None;
            }
            let h = 1e-5;
            let mut d = vec![vec![0.0; n]; n - 1];
            for k in 0..n {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] += h;
                b[k] -= h;
                let (pa, pb) = (drmms(model, &a), drmms(model, &b));
                for j in 0..n - 1 {
                    d[j][k] = (ranges[k][1] - ranges[k][0]) * (pa[j] - pb[j]) / (2.0 * h);
                }
            }
            Some(d)
        })
        .collect();
    let top2 = |v: &[f64]| {
        let mut order: Vec<usize> = (0..v.len()).collect();
        order.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
        let mut p = [order[0] + 1, order[1] + 1];
        p.sort();
        p
    };
    let mean = |link: usize, f: &dyn Fn(f64) -> f64| -> Vec<f64> {
        (0..n)
            .map(|k| {
                rows.iter()
                    .flatten()
                    .map(|d| &d[link - 1])
                    .filter(|row| row.iter().all(|x| x.is_finite()))
                    .map(|row| f(row[k]))
                    .sum::<f64>()
            })
            .collect()
    };
    (
        links
            .iter()
            .map(|&l| top2(&mean(l, &|x: f64| x.abs())))
            .collect(),
        links
            .iter()
            .map(|&l| top2(&mean(l, &|x: f64| x * x)))
            .collect(),
    )
}

#[test]
fn how_often_the_pairs_change_from_one_set_of_samples_to_the_next() {
    let file = "docs/atlas.md";
    let text = std::fs::read_to_string(root().join(file)).unwrap();
    // | samples | |·| PA-10 | |·| Panda | squares PA-10 | squares Panda |
    let table: Vec<(usize, Vec<usize>)> = text
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l
                .trim()
                .strip_prefix('|')?
                .strip_suffix('|')?
                .split('|')
                .map(str::trim)
                .collect();
            let samples = cells.first()?.parse().ok()?;
            let counts = cells[1..]
                .iter()
                .map(|c| c.parse().ok())
                .collect::<Option<Vec<usize>>>()?;
            (counts.len() == 4).then_some((samples, counts))
        })
        .collect();
    assert_eq!(table.len(), 2, "{file}: the table of changed pairs");
    assert_says(file, "the PA-10 has 3 links with a DRMM, the Panda 5");
    let models: Vec<Model> = ["pa10", "panda"]
        .iter()
        .map(|name| Model::preset(name, &ChainOptions::default()).unwrap())
        .collect();
    assert_eq!(models[0].ranks().links(Kind::Drmm).len(), 3);
    assert_eq!(models[1].ranks().links(Kind::Drmm).len(), 5);
    for (samples, shown) in &table {
        let mut counts = vec![0; 4];
        for (m, model) in models.iter().enumerate() {
            let sets: Vec<_> = (1..=4).map(|seed| pairs(model, *samples, seed)).collect();
            let links = sets[0].0.len();
            counts[m] = (0..links)
                .filter(|&l| sets.iter().any(|s| s.0[l] != sets[0].0[l]))
                .count();
            counts[2 + m] = (0..links)
                .filter(|&l| sets.iter().any(|s| s.1[l] != sets[0].1[l]))
                .count();
        }
        println!("{samples} samples: links whose pair changes {counts:?}");
        assert_eq!(&counts, shown, "{file}: {samples} samples per set");
    }
}
