//! The GPU backend (`shaders/planar.wgsl` through wgpu): the shader validates and its structs match
//! their Rust twins on any machine; on a GPU (lavapipe in CI) its maps meet docs/accuracy.md against the
//! reference, agree with the CPU twin, do not depend on tiling and are NaN where the hand is
//! singular.
//!
//! Without an adapter the GPU tests print `SKIP: no GPU adapter: …` and pass, unless
//! `DRMAP_REQUIRE_GPU=1` (CI), where they fail.

use drmap::algorithm::{Frames, task_jacobian};
use drmap::engine::cpu::CpuBackend;
use drmap::engine::gpu::{
    self, GpuBackend, GpuContext, GpuParams, GpuReals32, GpuReals64, GpuSelect, GpuTile,
    PipelineShape, WORKGROUP_SIZE,
};
use drmap::engine::reference::ReferenceBackend;
use drmap::engine::{Backend, Job, Kind, Needs, Precision, collect};
use drmap::indices::{Measure, singular_values};
use drmap::model::planar::{MAX_LINKS, Robot};
use drmap::slice::{MAX_AXES, Slice};
use drmap::testing::{job, random_robot};
use drmap::{Error, Result};
use rand::{Rng, SeedableRng};
use std::mem::{offset_of, size_of};

// ---------------------------------------------------------------------------------------------
// Without a GPU: the shader text and its layouts.

fn parse(precision: Precision) -> naga::Module {
    parse_for(precision, 4)
}

fn parse_for(precision: Precision, n: usize) -> naga::Module {
    let source = gpu::shader_source(precision, n);
    naga::front::wgsl::parse_str(&source)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)))
}

#[test]
fn shader_validates_for_every_arm_in_both_precisions() {
    use naga::valid::{Capabilities, ValidationFlags, Validator};
    assert_eq!(gpu::SHADER.matches(gpu::REAL_ALIAS_F32).count(), 1);
    // No other line names a float type (comments aside).
    for line in gpu::SHADER
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
    {
        assert!(!line.contains("f64"), "{line}");
        assert!(
            !line.contains("f32") || line == gpu::REAL_ALIAS_F32 || line.contains("bitcast<f32>"),
            "{line}"
        );
    }
    assert_eq!(gpu::SHADER.matches(gpu::LINKS_LINE).count(), 1);
    for n in 2..=MAX_LINKS {
        let f32_source = gpu::shader_source(Precision::F32, n);
        assert_eq!(
            f32_source.matches(&format!("const N: u32 = {n}u;")).count(),
            1
        );
        let module = parse_for(Precision::F32, n);
        assert_eq!(wgsl_u32(&module, "N") as usize, n);
        // The f32 variant needs no optional capability: it runs on every WebGPU adapter.
        if let Err(e) =
            Validator::new(ValidationFlags::all(), Capabilities::empty()).validate(&module)
        {
            panic!("n = {n}: {}", e.emit_to_string(&f32_source));
        }
        let f64_source = gpu::shader_source(Precision::F64, n);
        assert_ne!(f32_source, f64_source);
        assert_eq!(f64_source.matches(gpu::REAL_ALIAS_F64).count(), 1);
        let module = parse_for(Precision::F64, n);
        if let Err(e) =
            Validator::new(ValidationFlags::all(), Capabilities::all()).validate(&module)
        {
            panic!("n = {n}: {}", e.emit_to_string(&f64_source));
        }
        // The swap really made it f64: without FLOAT64 the variant is refused.
        assert!(
            Validator::new(ValidationFlags::all(), Capabilities::empty())
                .validate(&module)
                .is_err()
        );
    }
}

/// The value of a module-scope `const` of the shader.
fn wgsl_u32(module: &naga::Module, name: &str) -> u32 {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name} in the shader"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref e => panic!("const {name} is {e:?}"),
    }
}

#[test]
fn shader_constants_match_rust() {
    let module = parse(Precision::F32);
    assert_eq!(wgsl_u32(&module, "MAX_LINKS") as usize, MAX_LINKS);
    assert_eq!(wgsl_u32(&module, "MAX_AXES") as usize, MAX_AXES);
    assert_eq!(
        wgsl_u32(&module, "MAX_JOINTS") as usize,
        drmap::model::MAX_JOINTS
    );
    assert_eq!(wgsl_u32(&module, "WORKGROUP_SIZE"), WORKGROUP_SIZE);
    for kind in Kind::ALL {
        let name = format!("KIND_{}", kind.name().to_uppercase());
        assert_eq!(wgsl_u32(&module, &name), gpu::kind_code(kind), "{name}");
    }
}

#[test]
fn division_by_reciprocal_is_exact() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let edges = [
        0,
        1,
        2,
        3,
        7,
        255,
        256,
        65535,
        65536,
        1 << 31,
        u32::MAX - 1,
        u32::MAX,
    ];
    let divisors = [
        1,
        2,
        3,
        5,
        7,
        179,
        4096,
        8191,
        65535,
        65536,
        65537,
        (1 << 31) - 1,
    ];
    let check = |c: u32, d: u32| {
        let got = gpu::divide(c, d, gpu::reciprocal(d));
        assert_eq!(got, (c / d, c % d), "{c} / {d}");
    };
    for &d in &divisors {
        for &c in &edges {
            check(c, d);
        }
        // Around multiples of d, where an estimate one short would show.
        for k in [1u64, 2, 1000, u32::MAX as u64 / d as u64] {
            for delta in [-1i64, 0, 1] {
                let c = (k * d as u64) as i64 + delta;
                if (0..=u32::MAX as i64).contains(&c) {
                    check(c as u32, d);
                }
            }
        }
    }
    for _ in 0..200_000 {
        let d = rng.random_range(1..1u32 << 31);
        check(rng.random(), d);
        check(rng.random(), rng.random_range(1..70_000));
    }
}

#[test]
fn a_folded_dispatch_covers_every_workgroup_and_wastes_less_than_a_row() {
    for max in [1, 2, 7, 65535] {
        for groups in [1, 2, 3, 64, 65534, 65535, 65536, 87381, 131_071, 1 << 24] {
            let (x, y) = gpu::fold_dispatch(groups, max);
            assert!(
                x <= max && y <= groups.div_ceil(max),
                "{groups} in {max}: {x}×{y}"
            );
            let total = x as u64 * y as u64;
            assert!(total >= groups as u64 && total - (groups as u64) < y as u64);
        }
    }
}

/// The shader's reading of the paired trig tables (`main` in shaders/planar.wgsl, step by step) gives
/// every link angle of every configuration, for odd and even arms, 1 to 3 axes, and slices where
/// low links do not depend on axis 0.
#[test]
fn paired_tables_rebuild_every_angle_as_the_shader_reads_them() {
    let cases: [(usize, &[&str], &[&str]); 5] = [
        (
            4,
            &["q2=1:179:7", "q4=1:179:5"],
            &["q1=-q2/2", "q3=-(q2+q4)/2"],
        ),
        (3, &["q2=-60:80:6"], &["q1=12", "q3=-q2/3+5"]),
        (5, &["q5=-90:90:4", "q1=0:40:3"], &["q3=q5/2"]),
        (
            7,
            &["q7=10:50:3", "q2=1:179:4", "q4=-30:30:3"],
            &["q1=-q2/2+7", "q6=q4"],
        ),
        (
            8,
            &["q8=-50:40:3", "q2=1:179:4", "q5=0:90:3"],
            &["q1=-q2/2+7", "q3=20"],
        ),
    ];
    for (n, axes, set) in cases {
        let axes: Vec<String> = axes.iter().map(|s| s.to_string()).collect();
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let slice = Slice::parse(n, &axes, &set).unwrap();
        let job = job(
            random_robot(&mut rand::rngs::StdRng::seed_from_u64(1), n),
            slice,
            &[Kind::Drmm],
            &[],
        );
        let shape = gpu::Shape::of(&job);
        let paired = gpu::PairedTrig::new(&drmap::engine::TrigTables::new(&job.slice), n);
        let pairs = n.div_ceil(2);
        let depends = |a: usize, i: usize| (shape.depends >> (a * MAX_LINKS + i)) & 1 == 1;
        for flat in 0..job.len() {
            let idx = job.slice.unravel(flat);
            let q = job.slice.config(flat);
            let mut got = vec![(0.0, 0.0); n];
            for m in 0..pairs {
                let i = 2 * m;
                let second = i + 1 < n;
                let mut t = paired.table[m];
                if depends(0, i) || (second && depends(0, i + 1)) {
                    t = paired.table[idx[0] * pairs + m];
                }
                let (mut co, mut si) = ([t[0], t[2]], [t[1], t[3]]);
                for a in 1..shape.axes {
                    let varies = [depends(a, i), second && depends(a, i + 1)];
                    if varies[0] || varies[1] {
                        let t = paired.table[paired.offset[a] + idx[a] * pairs + m];
                        for h in 0..2 {
                            if varies[h] {
                                let (tc, ts) = (t[2 * h], t[2 * h + 1]);
                                (co[h], si[h]) = (co[h] * tc - si[h] * ts, si[h] * tc + co[h] * ts);
                            }
                        }
                    }
                }
                got[i] = (co[0], si[0]);
                if second {
                    got[i + 1] = (co[1], si[1]);
                }
            }
            let mut theta = 0.0;
            for i in 0..n {
                theta += q[i];
                let (c, s) = got[i];
                assert!(
                    (c - theta.cos()).abs() < 1e-13 && (s - theta.sin()).abs() < 1e-13,
                    "n = {n}, configuration {flat}, link {}",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn every_override_of_the_shader_is_set_by_the_job_shape() {
    let module = parse(Precision::F32);
    let mut declared: Vec<String> = module
        .overrides
        .iter()
        .map(|(_, o)| o.name.clone().expect("named override"))
        .collect();
    let job = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(5),
        &[Kind::Drmm, Kind::Manip],
        &[],
    );
    let shape = gpu::Shape::of(&job);
    assert_eq!((shape.n, shape.axes), (4, 2));
    assert_eq!(shape.needs, Needs::of(&job));
    let mut set: Vec<String> = shape
        .constants()
        .iter()
        .map(|(k, _)| k.to_string())
        .collect();
    declared.sort();
    set.sort();
    assert_eq!(declared, set);
    // Every value is an integer a u32 holds exactly (pipeline constants travel as f64).
    for (k, v) in shape.constants() {
        assert!(
            v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64,
            "{k} = {v}"
        );
    }
}

/// (member name, offset) of a WGSL struct, and its size, as naga lays it out.
fn wgsl_layout(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name} in the shader"))
        .1;
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => (
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
            *span,
        ),
        other => panic!("{name} is {other:?}"),
    }
}

fn assert_layout(module: &naga::Module, name: &str, rust: &[(&str, usize)], size: usize) {
    let (members, span) = wgsl_layout(module, name);
    let rust: Vec<(String, u32)> = rust
        .iter()
        .map(|&(n, o)| (n.to_string(), o as u32))
        .collect();
    assert_eq!(members, rust, "members and offsets of {name}");
    assert_eq!(span as usize, size, "size of {name}");
}

#[test]
fn storage_layouts_match_naga() {
    let module = parse(Precision::F32);
    assert_layout(
        &module,
        "Params",
        &[
            ("dims", offset_of!(GpuParams, dims)),
            ("reciprocal", offset_of!(GpuParams, reciprocal)),
            ("offset", offset_of!(GpuParams, offset)),
            ("slot_of", offset_of!(GpuParams, slot_of)),
            ("nan_bits", offset_of!(GpuParams, nan_bits)),
            ("pad0", offset_of!(GpuParams, pad0)),
            ("pad1", offset_of!(GpuParams, pad1)),
            ("pad2", offset_of!(GpuParams, pad2)),
        ],
        size_of::<GpuParams>(),
    );
    assert_layout(
        &module,
        "Tile",
        &[
            ("start", offset_of!(GpuTile, start)),
            ("len", offset_of!(GpuTile, len)),
            ("groups_x", offset_of!(GpuTile, groups_x)),
            ("pad0", offset_of!(GpuTile, pad0)),
            ("pad1", offset_of!(GpuTile, pad1)),
        ],
        size_of::<GpuTile>(),
    );
    macro_rules! reals {
        ($t:ty) => {
            [
                ("length", offset_of!($t, length)),
                ("arm", offset_of!($t, arm)),
                ("own", offset_of!($t, own)),
                ("weight", offset_of!($t, weight)),
                ("scale", offset_of!($t, scale)),
                ("tol", offset_of!($t, tol)),
                ("reach_dir", offset_of!($t, reach_dir)),
            ]
        };
    }
    assert_layout(
        &module,
        "Reals",
        &reals!(GpuReals32),
        size_of::<GpuReals32>(),
    );
    let module64 = parse(Precision::F64);
    assert_layout(
        &module64,
        "Reals",
        &reals!(GpuReals64),
        size_of::<GpuReals64>(),
    );
    // `Params` is the same in both variants.
    assert_eq!(
        wgsl_layout(&module64, "Params"),
        wgsl_layout(&module, "Params")
    );
}

// ---------------------------------------------------------------------------------------------
// On a GPU.

/// The GPU, or `None` (with a SKIP line) where there is none — unless `DRMAP_REQUIRE_GPU=1`.
fn gpu_or_skip() -> Option<GpuContext> {
    match GpuContext::new(&GpuSelect::default()) {
        Ok(ctx) => Some(ctx),
        Err(e @ Error::NoAdapter(_)) => {
            if std::env::var("DRMAP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("DRMAP_REQUIRE_GPU=1 and {e}");
            }
            eprintln!("SKIP: no GPU adapter: {e}");
            None
        }
        Err(e) => panic!("the GPU adapter exists but failed: {e}"),
    }
}

/// Whether the adapter computes in f64 (SHADER_F64); where it does not, a SKIP line — unless
/// `DRMAP_REQUIRE_GPU=1`, where every f64 test must run (lavapipe has SHADER_F64).
fn has_f64(ctx: &GpuContext) -> bool {
    if ctx.has_f64() {
        return true;
    }
    if std::env::var("DRMAP_REQUIRE_GPU").as_deref() == Ok("1") {
        panic!(
            "DRMAP_REQUIRE_GPU=1 and {} has no SHADER_F64",
            ctx.describe()
        );
    }
    eprintln!("SKIP: {} has no SHADER_F64", ctx.describe());
    false
}

/// Random arms of 2…8 links on a small 2-axis slice, built as in tests/accuracy.rs but swept
/// along q2 and q3 (every index is invariant under q1, the whole arm's rotation, so a q1 axis
/// would make each row's peak a tie broken by rounding).
fn random_jobs(seed: u64, steps: usize) -> Vec<Job> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (2..=8)
        .map(|n| {
            let robot = random_robot(&mut rng, n);
            let (axes, set) = if n == 2 {
                (
                    vec![format!("q1=-40:40:{steps}"), format!("q2=5:170:{steps}")],
                    vec![],
                )
            } else {
                let mut set = vec!["q1=7".to_string()];
                set.extend((4..=n).map(|k| format!("q{k}={}-q2/{k}", 25 * k)));
                (
                    vec![format!("q2=5:170:{steps}"), format!("q3=-160:160:{steps}")],
                    set,
                )
            };
            job(
                robot,
                Slice::parse(n, &axes, &set).unwrap(),
                &Kind::ALL,
                &[],
            )
        })
        .collect()
}

/// The paper's slice through a 3rd axis, q3.
fn three_axis_slice() -> Slice {
    Slice::parse(
        4,
        &[
            "q2=5:175:13".into(),
            "q3=-150:-20:11".into(),
            "q4=5:175:13".into(),
        ],
        &["q1=-q2/2".into()],
    )
    .unwrap()
}

fn run(backend: &mut dyn Backend, job: &Job) -> Vec<Vec<f64>> {
    collect(backend, job).unwrap_or_else(|e| panic!("{}: {e}", backend.info().backend))
}

/// Cells where the hand is well conditioned, σ_min(Jₙ)/σ_max(Jₙ) ≥ 1e-3 (docs/accuracy.md#f32).
fn well_conditioned(job: &Job) -> Vec<bool> {
    (0..job.len())
        .map(|c| {
            let frames = Frames::new(&job.model, &job.slice.config(c));
            let s = singular_values(&task_jacobian(&job.model, &frames));
            s[1] >= 1e-3 * s[0]
        })
        .collect()
}

/// The most valuable cell among `mask`.
fn peak(map: &[f64], mask: &[bool]) -> usize {
    (0..map.len())
        .filter(|&c| mask[c] && map[c].is_finite())
        .max_by(|&a, &b| map[a].total_cmp(&map[b]))
        .expect("a finite cell")
}

/// docs/accuracy.md#f32 for the GPU in f32: on every map max |Δ| ≤ 1e−3 · max|reference| over the well
/// conditioned cells, and the peak of drmm_2 on the reference's cell or a neighbour within 1e−5.
fn assert_contract(label: &str, job: &Job, want: &[Vec<f64>], got: &[Vec<f64>]) {
    let mask = well_conditioned(job);
    assert!(mask.iter().any(|&m| m), "{label}: no well-conditioned cell");
    for (q, qty) in job.quantities.iter().enumerate() {
        let (w, g) = (&want[q], &got[q]);
        let max = (0..w.len())
            .filter(|&c| mask[c])
            .fold(0.0f64, |m, c| m.max(w[c].abs()));
        let mut worst = (0.0f64, 0);
        for c in (0..w.len()).filter(|&c| mask[c]) {
            // invcond is NaN in every engine where Λⱼ has vanished (docs/indices.md).
            if w[c].is_nan() && g[c].is_nan() && qty.kind.measure() == Measure::Invcond {
                continue;
            }
            assert!(
                w[c].is_finite() && g[c].is_finite(),
                "{label} {}: cell {c}: reference {} GPU {}",
                qty.name(),
                w[c],
                g[c]
            );
            let d = (g[c] - w[c]).abs();
            if d > worst.0 {
                worst = (d, c);
            }
        }
        // A map that is zero but for the reference's rounding (Λⱼ of an arm without redundancy,
        // n = 2): the closed form gives zeros.
        let allowed = if max < 1e-9 { 1e-9 } else { 1e-3 * max };
        assert!(
            worst.0 <= allowed,
            "{label} {}: |Δ| = {:e} at cell {} (reference {:e}), allowed {allowed:e}",
            qty.name(),
            worst.0,
            worst.1,
            w[worst.1]
        );
    }
    if let Some(q) = job
        .quantities
        .iter()
        .position(|q| q.kind == Kind::Drmm && q.link == 2)
        && want[q].iter().any(|&x| x > 0.0)
    {
        let (w, g) = (&want[q], &got[q]);
        let (pw, pg) = (peak(w, &mask), peak(g, &mask));
        let (iw, ig) = (job.slice.unravel(pw as u64), job.slice.unravel(pg as u64));
        let neighbour = (0..MAX_AXES).all(|a| iw[a].abs_diff(ig[a]) <= 1);
        assert!(
            pw == pg || (neighbour && (w[pw] - w[pg]).abs() <= 1e-5 * w[pw]),
            "{label}: drmm_2 peaks at {:?} on the GPU, {:?} in the reference",
            job.slice.coords(pg as u64),
            job.slice.coords(pw as u64)
        );
    }
}

/// Worst relative error of `got` against `want` over cells where |want| > 1e-6 max|want| (as
/// in tests/accuracy.rs), NaN required in the same cells.
fn worst_relative(label: &str, want: &[f64], got: &[f64]) -> f64 {
    let max = want
        .iter()
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    for (c, (w, g)) in want.iter().zip(got).enumerate() {
        assert_eq!(
            w.is_nan(),
            g.is_nan(),
            "{label}: NaN mismatch at {c}: {w} {g}"
        );
    }
    if max < 1e-12 {
        // Zero but for rounding in the reference: the closed form gives exact zeros.
        return got
            .iter()
            .filter(|x| x.is_finite())
            .fold(0.0f64, |m, x| m.max(x.abs()))
            / 1e-12;
    }
    want.iter()
        .zip(got)
        .filter(|(w, _)| w.is_finite() && w.abs() > 1e-6 * max)
        .map(|(w, g)| ((g - w) / w).abs())
        .fold(0.0, f64::max)
}

#[test]
fn gpu_f32_meets_the_contract_on_the_paper_slice() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut gpu = GpuBackend::new(&ctx, Precision::F32).unwrap();
    let info = gpu.info();
    assert_eq!(info.backend, "gpu");
    assert_eq!(info.precision, Precision::F32);
    assert!(info.adapter.contains(&ctx.info.name), "{}", info.adapter);
    let job = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(61),
        &Kind::ALL,
        &[],
    );
    let want = run(&mut ReferenceBackend, &job);
    let got = run(&mut gpu, &job);
    assert_contract("paper", &job, &want, &got);
}

#[test]
fn gpu_f32_meets_the_contract_on_random_arms_of_every_size() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut gpu = GpuBackend::new(&ctx, Precision::F32).unwrap();
    for job in random_jobs(23, 21) {
        let want = run(&mut ReferenceBackend, &job);
        let got = run(&mut gpu, &job);
        assert_contract(&format!("n={}", job.model.n()), &job, &want, &got);
    }
}

#[test]
fn gpu_f32_meets_the_contract_on_a_three_axis_slice() {
    let Some(ctx) = gpu_or_skip() else { return };
    let job = job(
        Robot::preset("paper").unwrap(),
        three_axis_slice(),
        &Kind::ALL,
        &[],
    );
    let want = run(&mut ReferenceBackend, &job);
    // Tiles of 300 start in the middle of rows and planes: the shader's carry must be right.
    let mut gpu = GpuBackend::new(&ctx, Precision::F32)
        .unwrap()
        .with_tile_len(300);
    let got = run(&mut gpu, &job);
    assert_eq!(gpu.timings().tiles, (job.len() as usize).div_ceil(300));
    assert_contract("3 axes", &job, &want, &got);
}

/// Every index requested alone (the pipeline compiles away what is not requested), on 1-axis
/// slices of odd arms in tiles that cut them unevenly.
#[test]
fn gpu_f32_meets_the_contract_for_each_index_alone() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = rand::rngs::StdRng::seed_from_u64(31);
    let cases: [(usize, &str, &[&str]); 2] = [
        (3, "q2=5:170:211", &["q1=7", "q3=40-q2/3"]),
        (
            5,
            "q3=-160:160:211",
            &["q1=7", "q2=60", "q4=20+q3/4", "q5=-30"],
        ),
    ];
    for (n, axis, set) in cases {
        let robot = random_robot(&mut rng, n);
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let slice = Slice::parse(n, &[axis.to_string()], &set).unwrap();
        let mut gpu = GpuBackend::new(&ctx, Precision::F32)
            .unwrap()
            .with_tile_len(97);
        for kind in Kind::ALL {
            let job = job(robot.clone(), slice.clone(), &[kind], &[]);
            let want = run(&mut ReferenceBackend, &job);
            let got = run(&mut gpu, &job);
            assert_contract(&format!("n={n} {} alone", kind.name()), &job, &want, &got);
        }
    }
}

#[test]
fn gpu_f64_matches_the_reference() {
    let Some(ctx) = gpu_or_skip() else { return };
    if !has_f64(&ctx) {
        return;
    }
    let mut gpu = GpuBackend::new(&ctx, Precision::F64).unwrap();
    assert_eq!(gpu.info().precision, Precision::F64);
    let mut jobs = random_jobs(11, 9);
    jobs.push(job(
        Robot::preset("paper").unwrap(),
        Slice::paper(41),
        &Kind::ALL,
        &[],
    ));
    jobs.push(job(
        Robot::preset("paper").unwrap(),
        three_axis_slice(),
        &Kind::ALL,
        &[],
    ));
    for job in jobs {
        let want = run(&mut ReferenceBackend, &job);
        let got = run(&mut gpu, &job);
        for (q, qty) in job.quantities.iter().enumerate() {
            let label = format!("n={} {}", job.model.n(), qty.name());
            let e = worst_relative(&label, &want[q], &got[q]);
            assert!(e <= 1e-9, "{label}: relative error {e:e}");
        }
    }
}

#[test]
fn gpu_f32_agrees_with_the_cpu_twin() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut gpu = GpuBackend::new(&ctx, Precision::F32).unwrap();
    let mut cpu = CpuBackend {
        precision: Precision::F32,
    };
    let paper = Robot::preset("paper").unwrap();
    // (job, allowed max |Δ| / max): the same steps in f32 differ only by rounding (contraction
    // into FMAs, the order LLVM picks), amplified by the conditioning of M and of the projection.
    // Measured on lavapipe: ≤ 4e-5 on the paper arm, ≤ 2e-4 on random arms of 7 and 8 links, about
    // each one's own error against the reference (docs/closed-form.md#products-of-singular-values: 5e-4 measured for this form in f32).
    let mut jobs = vec![
        (job(paper.clone(), Slice::paper(61), &Kind::ALL, &[]), 1e-4),
        (job(paper, three_axis_slice(), &Kind::ALL, &[]), 1e-4),
    ];
    jobs.extend(random_jobs(5, 17).into_iter().map(|j| (j, 5e-4)));
    for (job, tol) in jobs {
        let mask = well_conditioned(&job);
        let want = run(&mut cpu, &job);
        let got = run(&mut gpu, &job);
        for (q, qty) in job.quantities.iter().enumerate() {
            let label = format!("n={} {}", job.model.n(), qty.name());
            let (w, g) = (&want[q], &got[q]);
            let max = w
                .iter()
                .filter(|x| x.is_finite())
                .fold(0.0f64, |m, x| m.max(x.abs()));
            let worst = (0..w.len())
                .filter(|&c| mask[c])
                .map(|c| (g[c] - w[c]).abs())
                .fold(0.0, f64::max);
            // (the fold drops NaN: a NaN the other engine lacks fails here instead)
            let nan = (0..w.len()).find(|&c| mask[c] && w[c].is_nan() != g[c].is_nan());
            assert!(nan.is_none(), "{label}: NaN mismatch at {nan:?}");
            assert!(worst <= tol * max, "{label}: |Δ| = {worst:e} of {max:e}");
        }
    }
}

#[test]
fn tiling_does_not_change_a_single_bit() {
    let Some(ctx) = gpu_or_skip() else { return };
    let job = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(53),
        &Kind::ALL,
        &[],
    );
    let mut whole = GpuBackend::new(&ctx, Precision::F32).unwrap();
    assert!(whole.tile_len(&job) >= job.len() as usize);
    let one = run(&mut whole, &job);
    assert_eq!(whole.timings().tiles, 1);
    // Tiles of odd sizes, which start in the middle of rows; read back both ways, through a
    // staging buffer as from a GPU's own memory, and mapped in place where the adapter allows.
    for (tile_len, staged) in [(1000, false), (701, true)] {
        let mut tiled = GpuBackend::new(&ctx, Precision::F32)
            .unwrap()
            .with_tile_len(tile_len);
        if staged {
            tiled = tiled.with_staging();
        }
        let many = run(&mut tiled, &job);
        assert_eq!(
            tiled.timings().tiles,
            (job.len() as usize).div_ceil(tile_len)
        );
        assert!(tiled.timings().staged || !staged);
        for (q, qty) in job.quantities.iter().enumerate() {
            let a: Vec<u64> = one[q].iter().map(|x| x.to_bits()).collect();
            let b: Vec<u64> = many[q].iter().map(|x| x.to_bits()).collect();
            assert!(a == b, "{} differs with tiles of {tile_len}", qty.name());
        }
    }
}

#[test]
fn the_kernel_is_timed_by_the_device_where_it_has_timestamps() {
    let Some(ctx) = gpu_or_skip() else { return };
    let job = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(301),
        &[Kind::Drmm],
        &[],
    );
    let mut gpu = GpuBackend::new(&ctx, Precision::F32)
        .unwrap()
        .with_tile_len(20_000);
    run(&mut gpu, &job);
    let t = gpu.timings();
    let timed = ctx
        .device
        .features()
        .contains(wgpu::Features::TIMESTAMP_QUERY);
    assert_eq!(t.kernel.is_some(), timed, "{}", ctx.describe());
    if let Some(kernel) = t.kernel {
        // Five dispatches of work take some time, and no more than the whole run.
        assert!(
            kernel > std::time::Duration::ZERO && kernel <= t.total,
            "{kernel:?} of {:?}",
            t.total
        );
    }
}

#[test]
fn a_map_does_not_depend_on_what_ran_before() {
    // A backend holds one pipeline per job shape and runs jobs of other shapes in between: the
    // same job must give the same bits before and after (drivers that specialise pipelines on
    // their inputs, as lavapipe does with uniforms, broke this once).
    let Some(ctx) = gpu_or_skip() else { return };
    let mut gpu = GpuBackend::new(&ctx, Precision::F32).unwrap();
    let paper = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(41),
        &Kind::ALL,
        &[],
    );
    let bits =
        |maps: Vec<Vec<f64>>| -> Vec<u64> { maps.iter().flatten().map(|x| x.to_bits()).collect() };
    let first = bits(run(&mut gpu, &paper));
    for other in random_jobs(3, 9) {
        run(&mut gpu, &other);
    }
    assert!(first == bits(run(&mut gpu, &paper)));
}

#[test]
fn stretched_arm_is_nan_on_the_gpu() {
    let Some(ctx) = gpu_or_skip() else { return };
    let slice = Slice::parse(
        4,
        &["q2=-10:10:3".into(), "q4=-10:10:3".into()],
        &["q1=-q2/2".into(), "q3=-(q2+q4)/2".into()],
    )
    .unwrap();
    let job = job(
        Robot::preset("paper").unwrap(),
        slice,
        &[Kind::Drmm, Kind::Rmm, Kind::Drmsi, Kind::Reach, Kind::Manip],
        &[],
    );
    let mut precisions = vec![Precision::F32];
    if ctx.has_f64() {
        precisions.push(Precision::F64);
    }
    for precision in precisions {
        let maps = run(&mut GpuBackend::new(&ctx, precision).unwrap(), &job);
        for (q, qty) in job.quantities.iter().enumerate() {
            let nans: Vec<usize> = (0..9).filter(|&c| maps[q][c].is_nan()).collect();
            let expected: &[usize] = if qty.kind == Kind::Manip { &[] } else { &[4] };
            assert_eq!(nans, expected, "{} {}", precision.name(), qty.name());
        }
    }
}

#[test]
fn f64_is_refused_clearly_without_shader_f64() {
    let Some(_) = gpu_or_skip() else { return };
    let ctx = GpuContext::new(&GpuSelect {
        shader_f64: false,
        ..Default::default()
    })
    .unwrap();
    assert!(!ctx.has_f64());
    let e = GpuBackend::new(&ctx, Precision::F64).unwrap_err();
    assert!(
        matches!(&e, Error::Argument(m) if m.contains("f64") && m.contains("SHADER_F64")),
        "{e}"
    );
    // f32 still works on that context.
    assert!(GpuBackend::new(&ctx, Precision::F32).is_ok());
}

#[test]
fn a_missing_adapter_is_an_error_not_a_panic() {
    let e = GpuContext::new(&GpuSelect {
        name: Some("no adapter is called like this".into()),
        ..Default::default()
    })
    .unwrap_err();
    assert!(matches!(e, Error::NoAdapter(_)), "{e}");
}

#[test]
fn tiles_fit_the_device_limits() {
    let Some(ctx) = gpu_or_skip() else { return };
    let gpu = GpuBackend::new(&ctx, Precision::F32).unwrap();
    let big = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(179),
        &Kind::ALL,
        &[],
    );
    let len = gpu.tile_len(&big) as u64;
    let bytes = len * big.quantities.len() as u64 * 4;
    let cap = ctx
        .limits
        .max_storage_buffer_binding_size
        .min(ctx.limits.max_buffer_size)
        .min(if ctx.info.device_type == wgpu::DeviceType::Cpu {
            gpu::SOFTWARE_TILE_BYTES
        } else {
            gpu::MAX_TILE_BYTES
        });
    // The largest whole number of workgroups under the cap.
    let group_bytes = WORKGROUP_SIZE as u64 * big.quantities.len() as u64 * 4;
    assert!(bytes <= cap && bytes + group_bytes > cap);
    let groups = len.div_ceil(WORKGROUP_SIZE as u64);
    let per_dim = ctx.limits.max_compute_workgroups_per_dimension.min(65535) as u64;
    assert!(groups <= per_dim * per_dim);
}

/// Throughput on the paper slice at 2048², drmm_1…3 in f32, GPU against the CPU twin.
/// `cargo test --release --test gpu -- --ignored --nocapture throughput`.
#[test]
#[ignore]
fn throughput_of_the_paper_slice_at_2048() -> Result<()> {
    let Some(ctx) = gpu_or_skip() else {
        return Ok(());
    };
    let slice = Slice::paper(2048);
    let job = job(Robot::preset("paper").unwrap(), slice, &[Kind::Drmm], &[]);
    let total = job.len() as f64;
    let mut gpu = GpuBackend::new(&ctx, Precision::F32)?;
    let mut cpu = CpuBackend {
        precision: Precision::F32,
    };
    for round in 0..2 {
        let t = std::time::Instant::now();
        let g = collect(&mut gpu, &job)?;
        let gpu_s = t.elapsed().as_secs_f64();
        let tm = gpu.timings();
        println!(
            "round {round}: GPU {} f32: {:.3} s, {:.2} M configs/s ({} tiles; setup {:.3} s, compute {:.3} s, readback {:.3} s, sink {:.3} s)",
            gpu.info().adapter,
            gpu_s,
            total / gpu_s / 1e6,
            tm.tiles,
            tm.setup.as_secs_f64(),
            tm.compute.as_secs_f64(),
            tm.readback.as_secs_f64(),
            tm.sink.as_secs_f64(),
        );
        let t = std::time::Instant::now();
        let c = collect(&mut cpu, &job)?;
        let cpu_s = t.elapsed().as_secs_f64();
        println!(
            "round {round}: CPU f32 ({}): {:.3} s, {:.2} M configs/s",
            cpu.info().adapter,
            cpu_s,
            total / cpu_s / 1e6
        );
        let worst = (0..3)
            .map(|q| {
                let max = c[q].iter().fold(0.0f64, |m, x| m.max(x.abs()));
                g[q].iter()
                    .zip(&c[q])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / max
            })
            .fold(0.0, f64::max);
        println!("round {round}: max |GPU − CPU| / max = {worst:e}");
    }
    Ok(())
}
