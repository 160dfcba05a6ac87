//! The spatial shader (`shaders/spatial.wgsl`, the twin of `engine::cpu::spatial`): it validates for every
//! chain length in both precisions and its structs match their Rust twins on any machine; its
//! joint tables give every joint's position and the reference's limit test; on a GPU (lavapipe
//! in CI) its maps meet docs/accuracy.md against the f64 reference on the presets and on random
//! chains of 3…12 joints, position and pose tasks, 1–3-axis slices and uneven tiles, NaN exactly
//! outside the limits and where the hand is singular, and the planar arm maps alike on both
//! shaders.
//!
//! Without an adapter the GPU tests print `SKIP: no GPU adapter: …` and pass, unless
//! `DRMAP_REQUIRE_GPU=1`, where they fail.

mod common;
use drmap::engine::gpu::{
    self, ChainShape, ChainTables, GpuBackend, GpuChain32, GpuChain64, GpuContext, GpuSelect,
    PipelineShape,
};
use drmap::engine::reference::{self, ReferenceBackend};
use drmap::engine::{Backend, Job, Kind, Precision, Quantity, Tile, collect, tiles};
use drmap::load::urdf::ChainOptions;
use drmap::model::{MAX_JOINTS, Model, Task};
use drmap::run::check::compare;
use drmap::slice::Slice;
use drmap::testing::random_chain;
use drmap::{Error, Result};
use rand::{Rng, SeedableRng, rngs::StdRng};
use std::mem::{offset_of, size_of};

// ---------------------------------------------------------------------------------------------
// Without a GPU: the shader text, its layouts and its tables.

fn parse_for(precision: Precision, n: usize) -> naga::Module {
    let source = gpu::CHAIN.source(precision, n);
    naga::front::wgsl::parse_str(&source)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)))
}

#[test]
fn chain_shader_validates_for_every_chain_in_both_precisions() {
    use naga::valid::{Capabilities, ValidationFlags, Validator};
    let text = gpu::CHAIN_SHADER;
    assert_eq!(text.matches(gpu::REAL_ALIAS_F32).count(), 1);
    assert_eq!(text.matches(gpu::CHAIN_JOINTS_LINE).count(), 1);
    // No other line names a float type (comments aside).
    for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
        assert!(!line.contains("f64"), "{line}");
        assert!(
            !line.contains("f32") || line == gpu::REAL_ALIAS_F32 || line.contains("bitcast<f32>"),
            "{line}"
        );
    }
    for n in 2..=MAX_JOINTS {
        let f32_source = gpu::CHAIN.source(Precision::F32, n);
        assert_eq!(
            f32_source.matches(&format!("const N: u32 = {n}u;")).count(),
            1
        );
        let module = parse_for(Precision::F32, n);
        if let Err(e) =
            Validator::new(ValidationFlags::all(), Capabilities::empty()).validate(&module)
        {
            panic!("n = {n}: {}", e.emit_to_string(&f32_source));
        }
        let f64_source = gpu::CHAIN.source(Precision::F64, n);
        let module = parse_for(Precision::F64, n);
        if let Err(e) =
            Validator::new(ValidationFlags::all(), Capabilities::all()).validate(&module)
        {
            panic!("n = {n}: {}", e.emit_to_string(&f64_source));
        }
        assert!(
            Validator::new(ValidationFlags::all(), Capabilities::empty())
                .validate(&module)
                .is_err(),
            "the f64 variant needs FLOAT64"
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
fn chain_layouts_match_naga_and_the_planar_shader() {
    macro_rules! chain {
        ($t:ty) => {
            vec![
                ("rot", offset_of!($t, rot)),
                ("shift", offset_of!($t, shift)),
                ("com", offset_of!($t, com)),
                ("inertia", offset_of!($t, inertia)),
                ("total", offset_of!($t, total)),
                ("share", offset_of!($t, share)),
                ("reduced", offset_of!($t, reduced)),
                ("drmsi_coef", offset_of!($t, drmsi_coef)),
                ("armature", offset_of!($t, armature)),
                ("lower", offset_of!($t, lower)),
                ("upper", offset_of!($t, upper)),
                ("tip", offset_of!($t, tip)),
                ("reach_dir", offset_of!($t, reach_dir)),
                ("tol", offset_of!($t, tol)),
            ]
        };
    }
    let owned = |v: Vec<(&str, usize)>| -> Vec<(String, u32)> {
        v.into_iter()
            .map(|(n, o)| (n.to_string(), o as u32))
            .collect()
    };
    let m32 = parse_for(Precision::F32, 7);
    let m64 = parse_for(Precision::F64, 7);
    assert_eq!(
        wgsl_layout(&m32, "Chain"),
        (owned(chain!(GpuChain32)), size_of::<GpuChain32>() as u32)
    );
    assert_eq!(
        wgsl_layout(&m64, "Chain"),
        (owned(chain!(GpuChain64)), size_of::<GpuChain64>() as u32)
    );
    // Params and Tile are the planar shader's (one GpuParams, one GpuTile for both).
    let planar = naga::front::wgsl::parse_str(&gpu::shader_source(Precision::F32, 4)).unwrap();
    for name in ["Params", "Tile"] {
        assert_eq!(
            wgsl_layout(&m32, name),
            wgsl_layout(&planar, name),
            "{name}"
        );
        assert_eq!(
            wgsl_layout(&m64, name),
            wgsl_layout(&planar, name),
            "{name}"
        );
    }
    assert_eq!(
        wgsl_layout(&m32, "Params").1 as usize,
        size_of::<gpu::GpuParams>()
    );
    for name in ["MAX_JOINTS", "WORKGROUP_SIZE", "MAX_AXES"] {
        assert_eq!(wgsl_u32(&m32, name), wgsl_u32(&planar, name), "{name}");
    }
    assert_eq!(wgsl_u32(&m32, "MAX_JOINTS") as usize, MAX_JOINTS);
    assert_eq!(
        wgsl_u32(&m32, "MAX_ROWS") as usize,
        drmap::engine::cpu::spatial::MAX_ROWS
    );
    for kind in Kind::ALL {
        let name = format!("KIND_{}", kind.name().to_uppercase());
        assert_eq!(wgsl_u32(&m32, &name), gpu::kind_code(kind), "{name}");
    }
}

fn preset(name: &str, task: Task) -> Model {
    Model::preset(
        name,
        &ChainOptions {
            task,
            ..ChainOptions::default()
        },
    )
    .unwrap()
}

/// A slice over `axes` random joints (1…3) other than the first and the last, the ranges a
/// little wider than the limits so that some cells fall outside, the other joints at random
/// constants or expressions of one axis — or, with `mixed`, of two, so that the shader tests a
/// limit itself. (Every index but reach is invariant under q1, the whole arm's rotation, and
/// the presets' last joint turns the flange about its own axis: along either, each row's peak
/// would be a tie that rounding breaks.)
fn random_slice(
    rng: &mut impl Rng,
    model: &Model,
    axes: usize,
    steps: usize,
    mixed: bool,
) -> Slice {
    let n = model.n();
    let mut joints: Vec<usize> = (2..n).collect();
    for i in (1..joints.len()).rev() {
        joints.swap(i, rng.random_range(0..=i));
    }
    joints.extend([1, n]);
    let swept = &joints[..axes];
    let spec = swept
        .iter()
        .map(|&k| {
            let j = &model.joints[k - 1];
            let [lo, hi] = j.sample_range();
            let (lo, hi) = (j.to_user(lo) * 1.1, j.to_user(hi) * 1.1);
            format!("q{k}={lo}:{hi}:{steps}")
        })
        .collect::<Vec<_>>();
    let set = joints[axes..]
        .iter()
        .enumerate()
        .map(|(e, &k)| {
            let j = &model.joints[k - 1];
            let [lo, hi] = j.sample_range();
            let v = j.to_user(rng.random_range(lo..hi)) * 0.8;
            if mixed && axes >= 2 && e == 0 {
                // Reaches past the limits on part of the grid.
                format!("q{k}={v}+0.6*q{}-0.6*q{}", swept[0], swept[1])
            } else if rng.random_bool(0.3) {
                format!("q{k}={v}+0.25*q{}", swept[0])
            } else {
                format!("q{k}={v}")
            }
        })
        .collect::<Vec<_>>();
    Slice::parse(n, &spec, &set).unwrap()
}

fn job(model: &Model, slice: Slice) -> Job {
    Job::builder(model.clone(), slice)
        .quantities(common::fast_path_quantities(model))
        .reach_dir([0.3, -0.5, 0.8])
        .build()
        .unwrap()
}

/// The shader's reading of the joint tables (`main` in shaders/spatial.wgsl, step by step): every
/// joint's cos, sin and position as the reference's configuration, and outside the limits
/// exactly where the reference says so.
#[test]
fn chain_tables_give_every_position_and_the_reference_limits() {
    let mut rng = StdRng::seed_from_u64(4);
    let mut shader_tested = 0;
    for (name, axes) in [("pa10", 1), ("panda", 2), ("pa10", 3), ("panda", 3)] {
        let model = preset(name, Task::Position);
        let slice = random_slice(&mut rng, &model, axes, [41, 11, 5][axes - 1], true);
        let job = job(&model, slice);
        let tables = ChainTables::new(&job);
        let shape = ChainShape::of(&job, &tables);
        shader_tested += tables.tested_in_shader.count_ones();
        let n = model.n();
        let depends = |a: usize, i: usize| shape.depends[a] >> i & 1 == 1;
        let mut outside_cells = 0;
        for flat in 0..job.len() {
            let idx = job.slice.unravel(flat);
            let q = reference::config(&job, flat);
            let mut outside = false;
            for i in 0..n {
                let mut t = tables.table[i];
                if depends(0, i) {
                    t = tables.table[idx[0] * n + i];
                }
                let (mut co, mut si, mut value, mut out) = (t[0], t[1], t[2], t[3] != 0.0);
                for a in 1..shape.axes {
                    if depends(a, i) {
                        let ta = tables.table[tables.offset[a] + idx[a] * n + i];
                        (co, si) = (co * ta[0] - si * ta[1], si * ta[0] + co * ta[1]);
                        value += ta[2];
                        out |= ta[3] != 0.0;
                    }
                }
                if shape.limited >> i & 1 == 1 {
                    let [lo, hi] = model.joints[i].limits.unwrap();
                    out |= !(value >= lo && value <= hi);
                }
                outside |= out;
                assert!((value - q[i]).abs() < 1e-12, "{name}: joint {i} at {flat}");
                assert!(
                    (co - q[i].cos()).abs() < 1e-13 && (si - q[i].sin()).abs() < 1e-13,
                    "{name}: joint {i} at {flat}"
                );
            }
            // Exactly the reference's test on joints that vary along one axis; the shader's own
            // test on the sum agrees away from the limits' last bits.
            assert_eq!(outside, !model.within_limits(&q), "{name}: cell {flat}");
            outside_cells += outside as usize;
        }
        assert!(
            outside_cells > 0 && outside_cells < job.len() as usize,
            "{name}: {outside_cells} of {} cells outside",
            job.len()
        );
    }
    assert!(shader_tested > 0, "no limit was left to the shader");
}

#[test]
fn every_override_of_the_chain_shader_is_set_by_the_shape() {
    let module = parse_for(Precision::F32, 7);
    let mut declared: Vec<String> = module
        .overrides
        .iter()
        .map(|(_, o)| o.name.clone().expect("named override"))
        .collect();
    let model = preset("panda", Task::Pose);
    let job = job(
        &model,
        random_slice(&mut StdRng::seed_from_u64(1), &model, 2, 5, true),
    );
    let shape = ChainShape::of(&job, &ChainTables::new(&job));
    assert_eq!((shape.n, shape.axes, shape.rows), (7, 2, 6));
    let mut set: Vec<String> = shape.constants().into_iter().map(|(k, _)| k).collect();
    declared.sort();
    set.sort();
    assert_eq!(declared, set);
    for (k, v) in shape.constants() {
        assert!(
            v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64,
            "{k} = {v}"
        );
    }
    // The packed ranks give back the model's.
    let ranks = model.ranks();
    for (jj, &r) in ranks.drmm.iter().enumerate() {
        assert_eq!((shape.ranks[0] >> (2 * jj) & 3) as usize, r.min(3));
    }
}

// ---------------------------------------------------------------------------------------------
// On a GPU.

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

/// Runs `backend` in tiles of `tile_len` (uneven on purpose).
fn run_tiled(backend: &mut dyn Backend, job: &Job, tile_len: usize) -> Result<Vec<Vec<f64>>> {
    let mut maps = vec![Vec::new(); job.quantities.len()];
    let ts: Vec<Tile> = tiles(job.len(), tile_len);
    backend.run(job, &ts, &mut |tile, data| {
        for (q, map) in maps.iter_mut().enumerate() {
            map.extend((0..tile.len).map(|c| data.get(q, tile.len, c)));
        }
        Ok(())
    })?;
    Ok(maps)
}

/// The GPU in every precision the adapter has meets the contract against the reference on
/// `job` (f32: docs/accuracy.md#f32; f64: 1e−9 relative; peaks; NaN cells), and is NaN exactly
/// outside the limits.
fn meets_contract(ctx: &GpuContext, job: &Job, what: &str) {
    let want = collect(&mut ReferenceBackend, job).unwrap();
    meets_contract_against(ctx, job, &want, what);
}

/// Whether the adapter computes in f64 (SHADER_F64); where it does not, the f64 half of a test
/// is left out with a SKIP line — unless `DRMAP_REQUIRE_GPU=1`, where it must run.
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
    eprintln!("SKIP: {} has no SHADER_F64 (f64 left out)", ctx.describe());
    false
}

/// [`meets_contract`] against `want` (the reference's maps, or another f64 engine's).
fn meets_contract_against(ctx: &GpuContext, job: &Job, want: &[Vec<f64>], what: &str) {
    let mut precisions = vec![Precision::F32];
    if has_f64(ctx) {
        precisions.push(Precision::F64);
    }
    for precision in precisions {
        let mut gpu = GpuBackend::new(ctx, precision).unwrap().with_tile_len(97);
        let got = run_tiled(&mut gpu, job, 97).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(gpu.timings().tiles, (job.len() as usize).div_ceil(97));
        for c in compare(job, want, &got, precision) {
            assert!(c.pass, "{what} {precision:?}: {c:?}");
        }
        for (k, map) in got.iter().enumerate() {
            for (i, v) in map.iter().enumerate() {
                let q = reference::config(job, i as u64);
                if !job.model.within_limits(&q) {
                    assert!(
                        v.is_nan(),
                        "{what} {precision:?} map {k} cell {i}: {v} outside"
                    );
                } else if precision == Precision::F64 {
                    assert_eq!(v.is_nan(), want[k][i].is_nan(), "{what} map {k} cell {i}");
                }
            }
        }
    }
}

#[test]
fn gpu_meets_the_contract_on_the_presets() {
    let Some(ctx) = gpu_or_skip() else { return };
    for name in ["pa10", "panda"] {
        for task in [Task::Position, Task::Pose] {
            let model = preset(name, task);
            let mut rng = StdRng::seed_from_u64(7);
            for axes in 1..=3 {
                let steps = [97, 15, 6][axes - 1];
                let slice = random_slice(&mut rng, &model, axes, steps, axes == 3);
                meets_contract(
                    &ctx,
                    &job(&model, slice),
                    &format!("{name} {task:?} {axes} axes"),
                );
            }
        }
    }
}

/// Random chains of 3…12 joints with `task` (one test per task, so that the test threads compile
/// their pipelines side by side).
fn random_chains_meet_the_contract(task: Task, seed: u64) {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = StdRng::seed_from_u64(seed);
    for n in 3..=MAX_JOINTS {
        let model = random_chain(&mut rng, n, task);
        let axes = 1 + n % 3;
        let steps = [61, 9, 4][axes - 1];
        let slice = random_slice(&mut rng, &model, axes, steps, true);
        meets_contract(&ctx, &job(&model, slice), &format!("chain-{n} {task:?}"));
    }
}

#[test]
fn gpu_meets_the_contract_on_random_chains_with_a_position_task() {
    random_chains_meet_the_contract(Task::Position, 2026);
}

#[test]
fn gpu_meets_the_contract_on_random_chains_with_a_pose_task() {
    random_chains_meet_the_contract(Task::Pose, 2027);
}

/// The paper's planar arm on the spatial shader gives the planar shader's values.
#[test]
fn the_planar_arm_maps_alike_on_both_shaders() {
    let Some(ctx) = gpu_or_skip() else { return };
    let model = preset("paper", Task::Position);
    let slice = Slice::parse(
        4,
        &["q2=1:179:41".into(), "q4=1:179:37".into()],
        &["q1=-q2/2".into(), "q3=-(q2+q4)/2".into()],
    )
    .unwrap();
    let planar = job(&model, slice);
    assert!(planar.planar.is_some());
    let mut spatial = planar.clone();
    spatial.planar = None;
    let mut precisions = vec![(Precision::F32, 2e-4)];
    if has_f64(&ctx) {
        precisions.push((Precision::F64, 1e-11));
    }
    let mask = drmap::run::check::well_conditioned(&planar);
    for (precision, tol) in precisions {
        let mut gpu = GpuBackend::new(&ctx, precision).unwrap();
        let a = collect(&mut gpu, &planar).unwrap();
        let b = collect(&mut gpu, &spatial).unwrap();
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            let name = planar.quantities[k].name();
            let max = x
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                if precision == Precision::F32 && !mask[i] {
                    continue;
                }
                assert_eq!(u.is_nan(), v.is_nan(), "{name} cell {i}: {u} {v}");
                if u.is_finite() {
                    assert!(
                        (u - v).abs() <= tol * max,
                        "{name} {precision:?} cell {i}: planar {u}, spatial {v}"
                    );
                }
            }
        }
    }
}

/// Where the hand is singular (the PA-10 stretched upright, its elbow at 0°), the reconfiguration
/// indices are NaN on the GPU exactly where the reference's are.
#[test]
fn a_singular_hand_is_nan_on_the_gpu_where_the_reference_says_so() {
    let Some(ctx) = gpu_or_skip() else { return };
    let model = preset("pa10", Task::Position);
    let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let slice = Slice::parse(
        7,
        &["q2=-30:30:7".into(), "q4=-9:9:7".into()],
        &[
            "q1=0".into(),
            "q3=0".into(),
            "q5=0".into(),
            "q6=0".into(),
            "q7=0".into(),
        ],
    )
    .unwrap();
    let job = Job::builder(model.clone(), slice)
        .quantities(
            Quantity::select(model.ranks(), &[Kind::Drmm, Kind::Rmm, Kind::Drmsi], &[]).unwrap(),
        )
        .build()
        .unwrap();
    let want = collect(&mut ReferenceBackend, &job).unwrap();
    let singular: Vec<usize> = (0..job.len() as usize)
        .filter(|&c| want[0][c].is_nan())
        .collect();
    // The middle column (q4 = 0) and nothing else.
    assert_eq!(
        singular,
        (0..7).map(|r| 7 * r + 3).collect::<Vec<_>>(),
        "{names:?}"
    );
    let mut precisions = vec![Precision::F32];
    if has_f64(&ctx) {
        precisions.push(Precision::F64);
    }
    for precision in precisions {
        let got = collect(&mut GpuBackend::new(&ctx, precision).unwrap(), &job).unwrap();
        for (k, q) in job.quantities.iter().enumerate() {
            let nans: Vec<usize> = (0..job.len() as usize)
                .filter(|&c| got[k][c].is_nan())
                .collect();
            let expected: Vec<usize> = (0..job.len() as usize)
                .filter(|&c| want[k][c].is_nan())
                .collect();
            assert_eq!(nans, expected, "{precision:?} {}", q.name());
        }
    }
}

/// An ill-conditioned arm: the wrist's bodies carry 10⁻⁴ of the others' mass and inertia, so that
/// M spans seven orders of magnitude. The shader, like its twin, meets the contract against the
/// reference on it, position and pose tasks: the pose task takes the null-space form
/// (docs/closed-form.md#the-null-space-form), in which the M⁻¹ form's f32 NaN cells and its
/// error of several per cent are gone.
#[test]
fn a_light_wrist_meets_the_contract_on_the_gpu() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = StdRng::seed_from_u64(99);
    for task in [Task::Position, Task::Pose] {
        let mut model = random_chain(&mut rng, 7, task);
        for b in &mut model.bodies[4..] {
            b.mass *= 1e-4;
            b.rot *= 1e-4;
        }
        // The lighter bodies get their own check and generic ranks.
        let model = drmap::load::check(model).unwrap();
        let slice = random_slice(&mut rng, &model, 2, 13, false);
        meets_contract(&ctx, &job(&model, slice), &format!("light wrist {task:?}"));
    }
}

#[test]
fn a_refused_job_is_an_error_not_a_panic() {
    let Some(ctx) = gpu_or_skip() else { return };
    let model = preset("pa10", Task::Position);
    let slice = Slice::parse(7, &["q2=-30:30:5".into()], &[]).unwrap();
    let job = Job::builder(model, slice)
        .options(drmap::indices::IndexOptions {
            rank: drmap::indices::RankRule::Numerical { tol: 1e-6 },
            ..Default::default()
        })
        .build()
        .unwrap();
    let e = collect(&mut GpuBackend::new(&ctx, Precision::F32).unwrap(), &job).unwrap_err();
    assert!(
        matches!(&e, Error::Argument(m) if m.contains("reference")),
        "{e}"
    );
}

/// `--axes trans|rot` on the shader: the hand's indices of a pose task's linear or angular rows
/// and their minsv and invcond (`HAND_AXES`), on presets and random pose chains.
#[test]
fn the_hands_parts_of_a_pose_task_meet_the_contract_on_the_gpu() {
    use drmap::model::HandAxes;
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = StdRng::seed_from_u64(26);
    let mut models = vec![preset("pa10", Task::Pose), preset("panda", Task::Pose)];
    models.extend([5, 7, 9].map(|n| random_chain(&mut rng, n, Task::Pose)));
    for model in &models {
        for hand_axes in [HandAxes::Trans, HandAxes::Rot] {
            let Some(quantities) = common::hand_menu(model, hand_axes) else {
                continue;
            };
            let slice = random_slice(&mut rng, model, 2, 13, true);
            let job = common::hand_axes_job(model, slice, quantities, hand_axes);
            meets_contract(&ctx, &job, &format!("{} {hand_axes:?}", model.name));
        }
    }
}
