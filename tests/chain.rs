//! The spatial closed form (the CPU twin `engine::cpu::spatial`) against the f64 reference: presets and
//! random chains of 3…12 joints, position and pose tasks, every index, 1–3-axis slices crossing
//! the joint limits, tiles that do not divide the slice.

mod common;
use drmap::engine::cpu::CpuBackend;
use drmap::engine::reference::ReferenceBackend;
use drmap::engine::{Backend, Job, Precision, Tile, collect, tiles};
use drmap::load::urdf::ChainOptions;
use drmap::model::{Model, Task};
use drmap::run::check::compare;
use drmap::slice::Slice;
use drmap::testing::random_chain;
use rand::{SeedableRng, rngs::StdRng};

fn job(model: &Model, slice: Slice) -> Job {
    Job::builder(model.clone(), slice)
        .quantities(common::fast_path_quantities(model))
        .reach_dir([0.3, -0.5, 0.8])
        .build()
        .unwrap()
}

/// Runs `backend` in tiles of `tile_len` (uneven on purpose).
fn run_tiled(backend: &mut dyn Backend, job: &Job, tile_len: usize) -> Vec<Vec<f64>> {
    let mut maps = vec![Vec::new(); job.quantities.len()];
    let ts: Vec<Tile> = tiles(job.len(), tile_len);
    backend
        .run(job, &ts, &mut |tile, data| {
            for (q, map) in maps.iter_mut().enumerate() {
                map.extend((0..tile.len).map(|c| data.get(q, tile.len, c)));
            }
            Ok(())
        })
        .unwrap();
    maps
}

/// Both precisions of the twin meet the accuracy contract against the reference on `job`.
fn meets_contract(job: &Job, what: &str) {
    meets_contract_in(job, what, &[Precision::F64, Precision::F32]);
}

/// The twin meets the accuracy contract in `precisions`.
fn meets_contract_in(job: &Job, what: &str, precisions: &[Precision]) {
    let want = collect(&mut ReferenceBackend, job).unwrap();
    for &precision in precisions {
        let got = run_tiled(&mut CpuBackend { precision }, job, 37);
        let comparisons = compare(job, &want, &got, precision);
        let worst = comparisons
            .iter()
            .map(|c| c.max_abs_error / c.max_reference)
            .fold(0.0, f64::max);
        println!("{what} {precision:?}: worst max|Δ|/max|ref| {worst:.2e}");
        for c in comparisons {
            assert!(c.pass, "{what} {precision:?}: {c:?}");
        }
        // NaN exactly outside the limits, in every map.
        for (k, map) in got.iter().enumerate() {
            for (i, v) in map.iter().enumerate() {
                let q = drmap::engine::reference::config(job, i as u64);
                if !job.model.within_limits(&q) {
                    assert!(
                        v.is_nan(),
                        "{what} {precision:?} map {k} cell {i}: {v} outside"
                    );
                }
            }
        }
    }
}

#[test]
fn presets_meet_the_contract() {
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
                meets_contract(&job(&model, slice), &format!("{name} {task:?} {axes} axes"));
            }
        }
    }
}

#[test]
fn random_chains_meet_the_contract() {
    let mut rng = StdRng::seed_from_u64(2026);
    for n in 3..=12 {
        for task in [Task::Position, Task::Pose] {
            let model = random_chain(&mut rng, n, task);
            let axes = 1 + n % 3;
            let steps = [61, 9, 4][axes - 1];
            let slice = common::random_slice(&mut rng, &model, axes, steps);
            meets_contract(&job(&model, slice), &format!("chain-{n} {task:?}"));
        }
    }
}

/// The paper's planar arm on the spatial closed form gives the planar closed form's values.
#[test]
fn the_planar_arm_maps_alike_on_both_closed_forms() {
    let model = Model::preset("paper", &ChainOptions::default()).unwrap();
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
    for precision in [Precision::F64, Precision::F32] {
        let a = collect(&mut CpuBackend { precision }, &planar).unwrap();
        let b = collect(&mut CpuBackend { precision }, &spatial).unwrap();
        let tol = match precision {
            Precision::F64 => 1e-12,
            Precision::F32 => 1e-4,
        };
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            let max = x
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                assert_eq!(
                    u.is_nan(),
                    v.is_nan(),
                    "{} cell {i}",
                    planar.quantities[k].name()
                );
                if u.is_finite() {
                    assert!(
                        (u - v).abs() <= tol * max,
                        "{} {precision:?} cell {i}: planar {u}, spatial {v}",
                        planar.quantities[k].name()
                    );
                }
            }
        }
    }
}

/// An ill-conditioned arm: the wrist's bodies (the last three) carry 10⁻⁴ of the shoulder's mass
/// and inertia, so that M spans seven orders of magnitude; f32 still meets the contract, on arms
/// of 5, 7 and 9 joints, position and pose tasks (the null-space form where n − r ≤ r, the M⁻¹
/// form elsewhere: docs/closed-form.md#the-null-space-form).
#[test]
fn a_light_wrist_meets_the_contract_in_f32() {
    let mut rng = StdRng::seed_from_u64(99);
    for (n, task) in [
        (5, Task::Position),
        (7, Task::Position),
        (7, Task::Pose),
        (9, Task::Position),
        (9, Task::Pose),
    ] {
        let mut model = random_chain(&mut rng, n, task);
        for b in &mut model.bodies[n - 3..] {
            b.mass *= 1e-4;
            b.rot *= 1e-4;
        }
        // The lighter bodies get their own check and generic ranks.
        let model = drmap::load::check(model).unwrap();
        let slice = common::random_slice(&mut rng, &model, 2, 13);
        meets_contract(&job(&model, slice), &format!("light wrist {n} {task:?}"));
    }
}

/// `--axes trans|rot`: the hand's indices of a pose task's linear or angular rows, and their
/// minsv and invcond, on presets and random chains (the reference takes the rows of its own
/// task Jacobian; the twin its hand's three rows).
#[test]
fn the_hands_parts_of_a_pose_task_meet_the_contract() {
    use drmap::model::HandAxes;
    let mut rng = StdRng::seed_from_u64(25);
    let mut models: Vec<Model> = ["pa10", "panda"]
        .iter()
        .map(|name| {
            let opts = ChainOptions {
                task: Task::Pose,
                ..ChainOptions::default()
            };
            Model::preset(name, &opts).unwrap()
        })
        .collect();
    models.extend((4..=9).map(|n| random_chain(&mut rng, n, Task::Pose)));
    for model in &models {
        for hand_axes in [HandAxes::Trans, HandAxes::Rot] {
            let Some(quantities) = common::hand_menu(model, hand_axes) else {
                continue;
            };
            let slice = common::random_slice(&mut rng, model, 2, 13);
            let job = common::hand_axes_job(model, slice, quantities, hand_axes);
            meets_contract(&job, &format!("{} {hand_axes:?}", model.name));
        }
    }
}
