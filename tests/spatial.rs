//! Spatial arms through the library: the planar arm written as a URDF is the planar preset, the
//! bodies locked off the chain count as rigidly attached ones, the generic ranks of the presets
//! and of the example arm, the projector of a pose task, and the DRM push in 3-D.

use drmap::algorithm::{self, Frames};
use drmap::analysis::simulate::{Policy, simulate};
use drmap::indices::{IndexOptions, Kind, reference};
use drmap::load::urdf::{self, ChainOptions};
use drmap::model::planar::Robot;
use drmap::model::{Model, Task};
use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};

/// The planar arm as a URDF: joints about +x at the tips of the links before them, links along
/// +z, inertias of thin rods about their centres, damping from the friction.
pub fn planar_urdf(robot: &Robot) -> String {
    let mut s = format!("<robot name=\"{}\">\n  <link name=\"base\"/>\n", robot.name);
    let mut offset = 0.0;
    for (i, l) in robot.links.iter().enumerate() {
        let k = i + 1;
        let parent = if i == 0 {
            "base".to_string()
        } else {
            format!("link{i}")
        };
        s += &format!(
            "  <!-- link {k} -->\n  <link name=\"link{k}\">\n    <inertial>\n      <origin xyz=\"0 0 {}\"/>\n      \
             <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" iyy=\"{}\" izz=\"0\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>\n    \
             </inertial>\n  </link>\n  <joint name=\"j{k}\" type=\"continuous\">\n    <parent link=\"{parent}\"/>\n    \
             <child link=\"link{k}\"/>\n    <origin xyz=\"0 0 {offset}\"/>\n    <axis xyz=\"1 0 0\"/>\n    \
             <dynamics damping=\"{}\" friction=\"0.1\"/>\n  </joint>\n",
            l.com, l.mass, l.inertia, l.inertia, l.friction
        );
        offset = l.length;
    }
    let n = robot.n();
    s += &format!(
        "  <link name=\"hand\"><visual><geometry><mesh filename=\"package://x/hand.stl\"/></geometry></visual></link>\n  \
         <joint name=\"flange\" type=\"fixed\">\n    <parent link=\"link{n}\"/>\n    <child link=\"hand\"/>\n    \
         <origin xyz=\"0 0 {offset}\"/>\n  </joint>\n</robot>\n"
    );
    s
}

fn paper_as_urdf() -> (Model, Model) {
    let robot = Robot::preset("paper").unwrap();
    let spatial =
        urdf::parse(&planar_urdf(&robot), "paper.urdf", &ChainOptions::default()).unwrap();
    (robot.model().unwrap(), spatial)
}

#[test]
fn the_planar_arm_written_as_a_urdf_is_the_planar_preset() {
    let (planar, spatial) = paper_as_urdf();
    assert!(!spatial.is_planar());
    assert_eq!(spatial.ranks(), planar.ranks());
    // recognised as planar, with the preset's parameters: the fast path can take it
    assert_eq!(
        spatial.as_planar().unwrap().links,
        planar.as_planar().unwrap().links
    );
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    let opts = IndexOptions {
        scale: 100.0,
        ..Default::default()
    };
    let close =
        |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0) || (a.is_nan() && b.is_nan());
    for _ in 0..50 {
        let q: Vec<f64> = (0..4).map(|_| rng.random_range(-3.0..3.0)).collect();
        let (a, b) = (
            reference(&planar, &q, &opts).unwrap(),
            reference(&spatial, &q, &opts).unwrap(),
        );
        for (x, y) in [
            (&a.drmm, &b.drmm),
            (&a.rmm, &b.rmm),
            (&a.manip, &b.manip),
            (&a.dynmanip, &b.dynmanip),
        ] {
            assert!(x.iter().zip(y).all(|(u, v)| close(*u, *v)), "{x:?} {y:?}");
        }
        assert!(close(a.drmsi, b.drmsi));
        for j in 1..4 {
            let u = Vector3::new(0.0, 0.6, 0.8);
            let (ra, rb) = (
                drmap::indices::reach(&planar, &q, j, u).unwrap(),
                drmap::indices::reach(&spatial, &q, j, u).unwrap(),
            );
            assert!(close(ra, rb));
        }
    }
    // the simulation, to 1e−9°
    let q0 = [-45f64, 90.0, -110.0, 130.0].map(f64::to_radians);
    let push = Policy::DrmPush {
        link: 2,
        dir: Vector3::z(),
        hand_acc: DVector::zeros(3),
    };
    for policy in [Policy::Free, push] {
        let a = simulate(&planar, &q0, &[0.0; 4], policy.clone(), 0.2, 1e-3).unwrap();
        let b = simulate(&spatial, &q0, &[0.0; 4], policy, 0.2, 1e-3).unwrap();
        for (sa, sb) in a.samples.iter().zip(&b.samples) {
            for (x, y) in sa.state.q.iter().zip(&sb.state.q) {
                assert!((x - y).to_degrees().abs() < 1e-9, "{x} {y}");
            }
        }
    }
}

/// A chain of three revolute joints with a branch off link 2 (a body on a revolute joint).
fn branched(branch_joint: &str) -> String {
    let inertial = |x: f64| {
        format!(
            "<inertial><origin xyz=\"{x} 0.02 0.1\" rpy=\"0.1 0.2 0.3\"/><mass value=\"1.3\"/>\
             <inertia ixx=\"0.02\" iyy=\"0.03\" izz=\"0.025\" ixy=\"0.001\" ixz=\"0\" iyz=\"0.002\"/></inertial>"
        )
    };
    format!(
        "<robot name=\"b\"><link name=\"base\"/>\
         <link name=\"l1\">{}</link><link name=\"l2\">{}</link><link name=\"l3\">{}</link>\
         <link name=\"tool\">{}</link><link name=\"hand\">{}</link>\
         <joint name=\"a\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\"/></joint>\
         <joint name=\"b\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/><origin xyz=\"0 0 0.3\"/><axis xyz=\"0 1 0\"/><limit lower=\"-3\" upper=\"3\"/></joint>\
         <joint name=\"c\" type=\"revolute\"><parent link=\"l2\"/><child link=\"l3\"/><origin xyz=\"0.1 0 0.4\"/><axis xyz=\"0 1 0\"/><limit lower=\"-3\" upper=\"3\"/></joint>\
         <joint name=\"d\" type=\"revolute\"><parent link=\"l3\"/><child link=\"hand\"/><origin xyz=\"0 0 0.3\"/><axis xyz=\"1 0 0\"/><limit lower=\"-3\" upper=\"3\"/></joint>\
         {branch_joint}</robot>",
        inertial(0.0),
        inertial(0.05),
        inertial(-0.05),
        inertial(0.2),
        inertial(0.01)
    )
}

#[test]
fn locked_off_chain_bodies_count_as_rigidly_attached_ones() {
    // The tool on a revolute joint locked at 40° equals the tool on a fixed joint whose origin
    // is that rotation.
    let locked = branched(
        "<joint name=\"t\" type=\"revolute\"><parent link=\"l2\"/><child link=\"tool\"/>\
         <origin xyz=\"0.05 0.1 0.2\" rpy=\"0.3 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\"/></joint>",
    );
    // rpy of R(x, 0.3) · R(z, 40°): roll 0.3 then yaw is not the same; write the product as
    // fixed-axis angles computed here.
    let r = nalgebra::Rotation3::from_euler_angles(0.3, 0.0, 0.0)
        * nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 40f64.to_radians());
    let (roll, pitch, yaw) = r.euler_angles();
    let fixed = branched(&format!(
        "<joint name=\"t\" type=\"fixed\"><parent link=\"l2\"/><child link=\"tool\"/>\
         <origin xyz=\"0.05 0.1 0.2\" rpy=\"{roll} {pitch} {yaw}\"/></joint>"
    ));
    let opts = ChainOptions {
        tip: Some("hand".into()),
        lock: vec![("t".into(), 40.0)],
        ..Default::default()
    };
    let a = urdf::parse(&locked, "locked.urdf", &opts).unwrap();
    let b = urdf::parse(
        &fixed,
        "fixed.urdf",
        &ChainOptions {
            tip: Some("hand".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let unlocked = urdf::parse(
        &locked,
        "locked.urdf",
        &ChainOptions {
            tip: Some("hand".into()),
            ..Default::default()
        },
    )
    .unwrap();
    // (the tool's link, on no joint, is then a tree of its own: the base names the arm's)
    let without = urdf::parse(
        &branched(""),
        "none.urdf",
        &ChainOptions {
            base: Some("base".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(22);
    for _ in 0..10 {
        let q: Vec<f64> = (0..4).map(|_| rng.random_range(-2.0..2.0)).collect();
        let m = |model: &Model| algorithm::crba(model, &Frames::new(model, &q));
        let (ma, mb) = (m(&a), m(&b));
        assert!((&ma - &mb).amax() < 1e-12 * ma.amax(), "{ma} {mb}");
        // and the tool does count: at 0° it differs from 40°, and without it M is smaller
        assert!((&ma - m(&unlocked)).amax() > 1e-6);
        assert!((&ma - m(&without)).amax() > 1e-3);
        let g = |model: &Model| algorithm::gravity(model, &Frames::new(model, &q));
        assert!((g(&a) - g(&b)).amax() < 1e-12 * (1.0 + g(&a).amax()));
    }
}

#[test]
fn generic_ranks_of_the_presets() {
    let panda = Model::preset("panda", &ChainOptions::default()).unwrap();
    let r = panda.ranks();
    assert_eq!(r.task, 3);
    // link 1's point (joint 2's origin) lies on joint 1's axis: it cannot move at all
    assert_eq!((r.drmm[0], r.rmm[0], r.manip[0]), (0, 0, 0));
    let mut rng = rand::rngs::StdRng::seed_from_u64(23);
    for _ in 0..5 {
        let q = drmap::testing::random_q(&mut rng, &panda);
        let f = Frames::new(&panda, &q);
        let p = f.point(&panda, 1) - f.origin(0);
        assert!(p.cross(&f.axis[0]).norm() < 1e-12);
        let i = reference(&panda, &q, &IndexOptions::default()).unwrap();
        assert!(i.drmm[0].is_nan() && i.drmm[1] > 0.0);
    }
    // Link 2's point (joint 3's origin) keeps its distance to link 1's point, which is fixed in
    // space; link 6's point (joint 7's origin, on joint 7's axis) keeps its distance to the hand:
    // both move on spheres, rank 2.
    assert_eq!((r.drmm[1], r.drmm[5]), (2, 2), "{r:?}");
    // A chain without that structure reaches rank 3 in the middle.
    let chain = drmap::testing::random_chain(&mut rng, 7, Task::Position);
    assert_eq!(chain.ranks().drmm[2], 3, "{:?}", chain.ranks());
    let pose = Model::preset(
        "panda",
        &ChainOptions {
            task: Task::Pose,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(pose.ranks().task, 6);
    // holding the orientation too leaves one redundant joint: no link has rank above 1
    assert!(
        pose.ranks().drmm.iter().all(|&x| x <= 1),
        "{:?}",
        pose.ranks()
    );
    assert!(pose.ranks().has(Kind::Drmm, 3));
    let pa10 = Model::preset("pa10", &ChainOptions::default()).unwrap();
    assert_eq!(pa10.n(), 7);
    assert_eq!(pa10.ranks().task, 3);
}

#[test]
fn the_drm_push_holds_the_hand_and_raises_the_pushed_point_in_3d() {
    let panda = Model::preset("panda", &ChainOptions::default()).unwrap();
    let q0: Vec<f64> = [0.0, -30.0, 0.0, -120.0, 0.0, 100.0, 45.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let n = panda.n();
    for (j, dir) in [(4, Vector3::z()), (3, Vector3::new(1.0, -1.0, 0.5))] {
        let policy = Policy::DrmPush {
            link: j,
            dir,
            hand_acc: DVector::zeros(3),
        };
        let traj = simulate(&panda, &q0, &vec![0.0; n], policy, 0.1, 1e-3).unwrap();
        let start = Frames::new(&panda, &q0);
        let end = Frames::new(&panda, &traj.samples.last().unwrap().state.q);
        // the hand stays put (its acceleration is held at 0 from rest)
        assert!((end.point(&panda, n) - start.point(&panda, n)).norm() < 1e-8);
        // the pushed point moves along the push
        let moved = end.point(&panda, j) - start.point(&panda, j);
        assert!(moved.dot(&dir.normalize()) > 1e-4, "{moved}");
    }
}

/// `examples/my_arm.urdf` (the README's spatial example) under the pose task.
fn my_arm_pose() -> Model {
    let opts = ChainOptions {
        tip: Some("tool0".into()),
        task: Task::Pose,
        lock: vec![("finger_joint".into(), 0.02)],
        ..Default::default()
    };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/my_arm.urdf");
    urdf::load(&path, &opts).unwrap()
}

#[test]
fn a_pose_task_leaves_one_direction_to_a_seven_joint_arm() {
    // 7 joints, 6 task rows: the null space of Jₙ M⁻¹ is a line, so no Λⱼ has rank above 1,
    // and I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹ is a projector of rank 1 at every sampled configuration (where
    // nalgebra's SVD of Jₙ M⁻¹, condition numbers up to 10⁵, gave it a second direction of up to
    // 1e-2 on this arm, and still 7e-5 on the PA-10 with the matrix normalised first).
    let model = my_arm_pose();
    let ranks = model.ranks();
    assert_eq!((model.n(), ranks.task), (7, 6));
    // link 1's point is on joint 1's axis; links 2…4 (the elbow) swing about the shoulder–wrist
    // line; links 5 and 6 are carried with the hand
    assert_eq!(ranks.drmm, [0, 1, 1, 1, 0, 0], "{ranks:?}");
    let pose = ChainOptions {
        task: Task::Pose,
        ..Default::default()
    };
    for model in [
        model.clone(),
        Model::preset("pa10", &pose).unwrap(),
        Model::preset("panda", &pose).unwrap(),
    ] {
        let ranks = model.ranks();
        assert!(
            ranks.drmm.iter().chain(&ranks.rmm).all(|&r| r <= 1),
            "{ranks:?}"
        );
        for q in drmap::algorithm::sample_configs(&model) {
            let ws = drmap::indices::Workspace::new(&model, &q).unwrap();
            let p = ws.null_projector();
            let s = drmap::indices::singular_values(p);
            assert!(
                (s[0] - 1.0).abs() < 1e-10 && s[1] < 1e-10,
                "{}: {s:?}",
                model.name
            );
            assert!((p * p - p).norm() < 1e-10);
            let a = ws.task() * &ws.m_inv;
            assert!((&a * p).norm() < 1e-12 * a.norm());
        }
    }
    // and the indices are products of one singular value, not rounding noise
    let q: Vec<f64> = [20.0, 45.0, -30.0, 90.0, 10.0, -30.0, 15.0]
        .map(f64::to_radians)
        .to_vec();
    let i = reference(&model, &q, &IndexOptions::default()).unwrap();
    assert!(i.drmm[1..4].iter().all(|&d| d > 1e-3), "{:?}", i.drmm);
}
