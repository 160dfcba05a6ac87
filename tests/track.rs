//! Tracking a hand path (docs/tracking.md) through the library: exact gradients against central
//! differences of the reference, the hand on the path by forward kinematics for every method,
//! what each method gains on the paper's arm, continuity, the dynamic programme against brute
//! force, and computed-torque control of a tracked trajectory.

use drmap::algorithm::Frames;
use drmap::analysis::simulate::motion::DesiredMotion;
use drmap::analysis::simulate::{Policy, Tracking, simulate};
use drmap::analysis::track::global::{self, Grid, Layer};
use drmap::analysis::track::{
    Gradient, Hand, HandPath, Method, Objective, Settings, Tracked, track,
};
use drmap::indices::{IndexOptions, Kind, Quantity, Workspace};
use drmap::load::urdf::ChainOptions;
use drmap::model::planar::Robot;
use drmap::model::{Model, Task};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

fn paper() -> Model {
    Robot::preset("paper").unwrap().model().unwrap()
}

fn panda() -> Model {
    Model::preset("panda", &ChainOptions::default()).unwrap()
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.to_radians()).collect()
}

/// Every index of every link that has it (reach along an oblique direction).
fn every_quantity(model: &Model) -> Vec<Quantity> {
    let ranks = model.ranks();
    let opts = IndexOptions::default();
    Kind::ALL
        .into_iter()
        .flat_map(|kind| {
            let links = if kind.per_link() {
                ranks.links(kind)
            } else {
                vec![0]
            };
            links.into_iter().map(move |link| Quantity { kind, link })
        })
        // not the hand's minsv of a pose task's six rows, which has no closed form
        .filter(|&q| drmap::engine::cpu::spatial::computes(model, q, &opts))
        .collect()
}

/// The reference's value of `qty` at q.
fn reference(
    model: &Model,
    q: &[f64],
    qty: Quantity,
    opts: &IndexOptions,
    u: &Vector3<f64>,
) -> f64 {
    let ws = Workspace::new(model, q).unwrap();
    ws.value(&ws.indices(opts), qty, u)
}

/// The exact gradient of every index at random configurations against central differences of
/// the f64 reference (the oracle; never the product's gradient).
fn check_gradients(model: &Model, configs: &[Vec<f64>]) {
    let opts = IndexOptions {
        scale: 3.0,
        weights: Some((1..model.n()).map(|j| 0.5 + j as f64).collect()),
        ..IndexOptions::default()
    };
    let u = Vector3::new(0.2, -0.5, 1.0).normalize();
    let quantities = every_quantity(model);
    let grad = Gradient::of(model, &quantities, &opts, u.into()).unwrap();
    let h = 1e-6;
    let mut checked = 0;
    for q in configs {
        let all = grad.all(q);
        for (&qty, (value, g)) in quantities.iter().zip(&all) {
            let want = reference(model, q, qty, &opts, &u);
            if !want.is_finite() || want.abs() < 1e-6 {
                continue;
            }
            assert!(
                (value - want).abs() <= 1e-8 * want.abs(),
                "{} {}: value {value} vs reference {want}",
                model.name,
                qty.name()
            );
            let scale = g.iter().fold(want.abs(), |m, x| m.max(x.abs()));
            for k in 0..q.len() {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] += h;
                b[k] -= h;
                let fd = (reference(model, &a, qty, &opts, &u)
                    - reference(model, &b, qty, &opts, &u))
                    / (2.0 * h);
                assert!(
                    (g[k] - fd).abs() <= 1e-6 * scale,
                    "{} {} ∂/∂q{}: dual {} vs central difference {fd} (scale {scale})",
                    model.name,
                    qty.name(),
                    k + 1,
                    g[k]
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= configs.len() * quantities.len() / 2, "{checked}");
}

#[test]
fn gradients_of_every_index_match_central_differences_on_planar_arms() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    let mut arms = vec![paper()];
    for n in [3, 5, 7] {
        arms.push(drmap::testing::random_robot(&mut rng, n).model().unwrap());
    }
    for model in &arms {
        let configs: Vec<Vec<f64>> = (0..3)
            .map(|_| drmap::testing::random_config(&mut rng, model.n()))
            .collect();
        check_gradients(model, &configs);
    }
}

#[test]
fn gradients_of_every_index_match_central_differences_on_spatial_arms() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(22);
    let mut arms = vec![
        panda(),
        Model::preset("pa10", &ChainOptions::default()).unwrap(),
    ];
    // random chains with prismatic joints, position and pose tasks
    arms.push(drmap::testing::random_chain(&mut rng, 5, Task::Position));
    arms.push(drmap::testing::random_chain(&mut rng, 8, Task::Pose));
    for model in &arms {
        let configs: Vec<Vec<f64>> = (0..2)
            .map(|_| drmap::testing::random_q(&mut rng, model))
            .collect();
        check_gradients(model, &configs);
    }
}

/// The paper's arm from q0 = (−15°, 30°, −60°, 100°), its hand moving on a straight line
/// 0.25 m sideways and 0.35 m down in 2 s, 101 samples.
fn paper_line() -> (Model, Vec<f64>, HandPath) {
    let model = paper();
    let q0 = deg(&[-15.0, 30.0, -60.0, 100.0]);
    let start = Hand::new(&model).position(&q0);
    let end = start + Vector3::new(0.0, 0.25, -0.35);
    let t: Vec<f64> = (0..101).map(|k| k as f64 * 0.02).collect();
    let points = (0..101)
        .map(|k| start + (end - start) * (k as f64 / 100.0))
        .collect();
    (model, q0, HandPath::new(t, points, "line").unwrap())
}

/// Runs every method on the paper's line (global at the default grid) once for the tests.
fn paper_runs() -> &'static (Model, HandPath, Vec<Tracked>) {
    static RUNS: std::sync::OnceLock<(Model, HandPath, Vec<Tracked>)> = std::sync::OnceLock::new();
    RUNS.get_or_init(|| {
        let (model, q0, path) = paper_line();
        let objective = Objective::parse("drmm:2", &model, IndexOptions::default()).unwrap();
        let runs = Method::ALL
            .iter()
            .map(|&m| {
                track(
                    &model,
                    &path,
                    Some(&q0),
                    &objective,
                    m,
                    &Settings::default(),
                )
                .unwrap()
            })
            .collect();
        (model, path, runs)
    })
}

/// The hand's distance from every path point, by forward kinematics of the run's q.
fn hand_errors(model: &Model, path: &HandPath, run: &Tracked) -> Vec<f64> {
    run.q
        .iter()
        .zip(&path.points)
        .map(|(q, p)| (Frames::new(model, q).hand.translation.vector - p).norm())
        .collect()
}

#[test]
fn every_method_keeps_the_hand_on_the_path_of_the_paper_arm() {
    let (model, path, runs) = paper_runs();
    for run in runs {
        let worst = hand_errors(model, path, run)
            .into_iter()
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-6,
            "{}: hand {worst} m off the path",
            run.method.name()
        );
        // the reported column is the same distance
        for (a, b) in hand_errors(model, path, run).iter().zip(&run.hand_error) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}

#[test]
fn gradient_beats_pinv_and_global_is_at_least_gradient_on_the_paper_line() {
    let (model, _, runs) = paper_runs();
    let (pinv, gradient, global) = (&runs[0], &runs[1], &runs[2]);
    for run in runs {
        eprintln!(
            "{}: mean {:.6e} min {:.6e} ({:.3} s)",
            run.method.name(),
            run.mean(),
            run.min(),
            run.seconds
        );
    }
    // the objective column is the index at the configuration (the reference's value)
    let o = Objective::parse("drmm:2", model, IndexOptions::default()).unwrap();
    for run in runs {
        for (q, w) in run.q.iter().zip(&run.objective) {
            let want = o.reference(model, q).unwrap();
            assert!((w - want).abs() <= 1e-9 * want.abs());
        }
    }
    assert!(
        gradient.mean() > 1.2 * pinv.mean(),
        "gradient {} pinv {}",
        gradient.mean(),
        pinv.mean()
    );
    assert!(
        global.mean() >= gradient.mean(),
        "global {} gradient {}",
        global.mean(),
        gradient.mean()
    );
    // both start where pinv does; global chooses its own start
    assert_eq!(pinv.q[0], gradient.q[0]);
    let report = global.global.as_ref().unwrap();
    assert_eq!(report.grid.steps, 180);
    assert!(report.refined_mean >= report.grid_mean);
}

#[test]
fn joints_move_continuously_within_the_max_step() {
    let (_, _, runs) = paper_runs();
    let max_step = Settings::default().max_step;
    for run in runs {
        assert!(
            run.largest_step() <= max_step + 1e-9,
            "{}: a joint moves {}° between samples",
            run.method.name(),
            run.largest_step().to_degrees()
        );
    }
    // and with a tighter step global keeps it too
    let (model, q0, path) = paper_line();
    let objective = Objective::parse("drmm:2", &model, IndexOptions::default()).unwrap();
    let settings = Settings {
        max_step: 3f64.to_radians(),
        ..Settings::default()
    };
    for m in [Method::Gradient, Method::Global] {
        let run = track(&model, &path, Some(&q0), &objective, m, &settings).unwrap();
        assert!(run.largest_step() <= settings.max_step + 1e-9, "{m:?}");
    }
}

/// The best sum over every sequence of states, by enumeration, with no joint (of the full
/// configuration, compared modulo 360°) moving more than `max_step` between samples.
fn brute_force(layers: &[Layer], max_step: f64) -> f64 {
    fn go(layers: &[Layer], k: usize, prev: Option<usize>, max_step: f64) -> f64 {
        if k == layers.len() {
            return 0.0;
        }
        let mut best = f64::NEG_INFINITY;
        for s in 0..layers[k].w.len() {
            if !layers[k].valid(s) {
                continue;
            }
            if let Some(p) = prev
                && global::max_wrapped_change(layers[k].config(s), layers[k - 1].config(p))
                    > max_step + 1e-9
            {
                continue;
            }
            best = best.max(layers[k].w[s] + go(layers, k + 1, Some(s), max_step));
        }
        best
    }
    go(layers, 0, None, max_step)
}

/// The DP's sequence is feasible and sums to its total.
fn check_sequence(layers: &[Layer], seq: &[usize], total: f64, max_step: f64) {
    let sum: f64 = seq.iter().zip(layers).map(|(&s, l)| l.w[s]).sum();
    assert!((sum - total).abs() < 1e-12 * total.abs().max(1.0));
    for k in 1..seq.len() {
        let step =
            global::max_wrapped_change(layers[k].config(seq[k]), layers[k - 1].config(seq[k - 1]));
        assert!(step <= max_step + 1e-9);
    }
}

#[test]
fn the_dynamic_programme_finds_the_brute_force_optimum_on_a_small_grid() {
    // the paper arm's own self-motion sets on a grid of 4 values per redundant joint
    let (model, _, path) = paper_line();
    let robot = model.as_planar().unwrap();
    let objective = Objective::parse("drmm:2", &model, IndexOptions::default()).unwrap();
    let job = drmap::engine::Job::builder(
        model.clone(),
        drmap::slice::Slice::parse(4, &["q1=0:0:1".into()], &[]).unwrap(),
    )
    .quantities(vec![objective.quantity])
    .build()
    .unwrap();
    for max_step in [90f64, 120.0] {
        let max_step = max_step.to_radians();
        let grid = Grid::new(4, max_step, Some(4)).unwrap();
        let mut layers: Vec<Layer> = [0, 30, 60, 100]
            .iter()
            .map(|&k| global::states(&robot, &grid, [path.points[k].y, path.points[k].z]))
            .collect();
        global::evaluate(&job, &mut layers).unwrap();
        let (seq, total) = global::optimum(&grid, &layers, max_step).unwrap();
        let brute = brute_force(&layers, max_step);
        assert!(
            (total - brute).abs() <= 1e-12 * brute.abs(),
            "{total} {brute}"
        );
        check_sequence(&layers, &seq, total, max_step);
    }
    // random layers of a 3-joint arm: one redundant joint on a grid of 7 (wrapping), the last
    // two joints anywhere, some states invalid
    let mut rng = rand::rngs::StdRng::seed_from_u64(23);
    for trial in 0..30 {
        let max_step = rng.random_range(0.6..2.0);
        let steps = ((std::f64::consts::TAU / max_step).ceil() as usize).max(7);
        let grid = Grid::new(3, max_step, Some(steps)).unwrap();
        let layers: Vec<Layer> = (0..4)
            .map(|_| {
                let mut q = Vec::new();
                let mut w = Vec::new();
                for s in 0..grid.states() {
                    q.push(grid.value(s / 2));
                    q.push(rng.random_range(-3.1..3.1));
                    q.push(rng.random_range(-3.1..3.1));
                    w.push(if rng.random_bool(0.2) {
                        f64::NAN
                    } else {
                        rng.random_range(0.0..1.0)
                    });
                }
                Layer { q, w }
            })
            .collect();
        let brute = brute_force(&layers, max_step);
        match global::optimum(&grid, &layers, max_step) {
            Ok((seq, total)) => {
                assert!(
                    (total - brute).abs() <= 1e-12,
                    "trial {trial}: {total} {brute}"
                );
                check_sequence(&layers, &seq, total, max_step);
            }
            Err(_) => assert_eq!(brute, f64::NEG_INFINITY, "trial {trial}"),
        }
    }
}

#[test]
fn the_default_gain_raises_the_objective_on_panda_too() {
    let model = panda();
    let q0 = deg(&[0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]);
    let hand = Hand::new(&model);
    let start = hand.position(&q0);
    let t: Vec<f64> = (0..61).map(|k| k as f64 * 0.05).collect();
    // a circle of 0.1 m radius in a vertical plane in front of the arm
    let points = t
        .iter()
        .map(|&s| {
            let a = std::f64::consts::TAU * s / 3.0;
            start + Vector3::new(0.0, 0.1 * a.sin(), 0.1 * (a.cos() - 1.0))
        })
        .collect();
    let path = HandPath::new(t, points, "circle").unwrap();
    for text in ["drmm:4", "drmsi", "manip:4"] {
        let objective = Objective::parse(text, &model, IndexOptions::default()).unwrap();
        let run = |m| {
            track(
                &model,
                &path,
                Some(&q0),
                &objective,
                m,
                &Settings::default(),
            )
            .unwrap()
        };
        let (pinv, gradient) = (run(Method::Pinv), run(Method::Gradient));
        for r in [&pinv, &gradient] {
            let worst = hand_errors(&model, &path, r)
                .into_iter()
                .fold(0.0, f64::max);
            assert!(worst < 1e-6, "{text} {}: {worst}", r.method.name());
            assert!(r.largest_step() <= Settings::default().max_step + 0.05);
        }
        assert!(
            gradient.mean() > 1.2 * pinv.mean(),
            "{text}: gradient {} pinv {}",
            gradient.mean(),
            pinv.mean()
        );
    }
}

/// The distance of p from the polyline through `points`.
fn from_polyline(points: &[Vector3<f64>], p: &Vector3<f64>) -> f64 {
    points
        .windows(2)
        .map(|s| {
            let d = s[1] - s[0];
            let u = ((p - s[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            (s[0] + d * u - p).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn computed_torque_control_follows_a_tracked_trajectory() {
    let (model, path, runs) = paper_runs();
    let gradient = &runs[1];
    let motion = DesiredMotion::new(path.t[0], path.dt(), gradient.q.clone()).unwrap();
    let start = motion.at(path.t[0]);
    let policy = Policy::Track(Box::new(Tracking::new(motion.clone())));
    let duration = path.t[path.len() - 1] - path.t[0];
    let traj = simulate(model, &start.q, &start.qd, policy, duration, 1e-3).unwrap();
    let mut worst: f64 = 0.0;
    for s in &traj.samples {
        let hand = Frames::new(model, &s.state.q).hand.translation.vector;
        worst = worst.max(from_polyline(&path.points, &hand));
    }
    assert!(worst < 1e-4, "the hand leaves the path by {worst} m");
    // and it ends where the path does
    let last = &traj.samples.last().unwrap().state.q;
    let end = Frames::new(model, last).hand.translation.vector;
    assert!((end - path.points[path.len() - 1]).norm() < 1e-4);
    // started 2° off, the control pulls the arm onto the trajectory
    let mut off = start.q.clone();
    off[1] += 2f64.to_radians();
    let policy = Policy::Track(Box::new(Tracking::new(motion)));
    let traj = simulate(model, &off, &start.qd, policy, duration, 1e-3).unwrap();
    let last = &traj.samples.last().unwrap().state.q;
    let end = Frames::new(model, last).hand.translation.vector;
    assert!((end - path.points[path.len() - 1]).norm() < 1e-4);
}
