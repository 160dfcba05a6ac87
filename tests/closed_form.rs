//! drmap's algorithms and reference indices against closed forms derived by hand, independent of
//! drmap's own algorithms (no CRBA, RNEA, SVD or pseudo-inverse of drmap's is used on the
//! expected side):
//!
//! - the two-link planar arm's M, h and g from the textbook (Spong, Hutchinson & Vidyasagar,
//!   *Robot Modeling and Control*, §7.4.1, "two-link revolute joint arm", written here for drmap's
//!   convention of links along +z at q = 0 and gravity along −z: heights are cᵢ cos θᵢ);
//! - its hand manipulability √det(J Jᵀ) = l₁ l₂ |sin q₂| (Yoshikawa 1985, the two-link example);
//! - a three-link planar arm: the hand Jacobian written out by hand, the null-space projectors
//!   I − J⁺J and I − (JM⁻¹)⁺(JM⁻¹) as the rank-one projectors onto n = a × b (a, b the rows of J)
//!   and onto M n, with M built from the kinetic energy of each link (Σ mᵢ J_cᵢᵀ J_cᵢ + Iᵢ J_ωᵢᵀ
//!   J_ωᵢ, the textbook construction, not drmap's CRBA);
//! - link 1's DRMM of the three-link arm in closed form (derived below the test).

use drmap::algorithm::{Frames, coriolis, crba, gravity};
use drmap::indices::{IndexOptions, Workspace, reference};
use drmap::model::Model;
use drmap::model::planar::{Link, Robot};
use nalgebra::{DMatrix, DVector, Vector3};
use rand::{Rng, SeedableRng};

/// A planar arm from its links (drmap's one constructor for the TOML arm).
fn arm(links: &[Link], gravity: f64) -> Model {
    Robot {
        name: "hand-derived".into(),
        gravity,
        links: links.to_vec(),
    }
    .model()
    .expect("a valid planar arm")
}

fn random_link(rng: &mut impl Rng) -> Link {
    let length = rng.random_range(0.2..0.8);
    Link {
        length,
        mass: rng.random_range(0.5..3.0),
        com: rng.random_range(0.1..0.9) * length,
        inertia: rng.random_range(0.005..0.1),
        friction: 0.0,
    }
}

/// ‖a − b‖ / max(‖b‖, 1e−300): the relative error of a against b.
fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

#[test]
fn two_link_arm_has_the_textbook_m_h_and_g() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(2);
    for _ in 0..50 {
        let links = [random_link(&mut rng), random_link(&mut rng)];
        let g0 = rng.random_range(1.0..20.0);
        let model = arm(&links, g0);
        let q: [f64; 2] = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        let qd: [f64; 2] = [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];
        let [a, b] = &links;
        let (m1, m2, l1, c1, c2, i1, i2) =
            (a.mass, b.mass, a.length, a.com, b.com, a.inertia, b.inertia);
        let (s1, s2, s12, c2q) = (q[0].sin(), q[1].sin(), (q[0] + q[1]).sin(), q[1].cos());
        // Spong §7.4.1: d11, d12, d22.
        let d11 = m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * c2q) + i1 + i2;
        let d12 = m2 * (c2 * c2 + l1 * c2 * c2q) + i2;
        let d22 = m2 * c2 * c2 + i2;
        let m_expected = DMatrix::from_row_slice(2, 2, &[d11, d12, d12, d22]);
        // h = C(q, q̇) q̇ with the Christoffel coefficient η = −m₂ l₁ c₂ sin q₂.
        let eta = -m2 * l1 * c2 * s2;
        let h_expected = DVector::from_vec(vec![
            eta * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            -eta * qd[0] * qd[0],
        ]);
        // V = g (m₁ c₁ cos θ₁ + m₂ (l₁ cos θ₁ + c₂ cos θ₂)): links point up at q = 0.
        let g_expected = DVector::from_vec(vec![
            -g0 * (m1 * c1 * s1 + m2 * (l1 * s1 + c2 * s12)),
            -g0 * m2 * c2 * s12,
        ]);
        let frames = Frames::new(&model, &q);
        let m = crba(&model, &frames);
        assert!(rel(&m, &m_expected) < 1e-13, "M {m} vs {m_expected}");
        let h = coriolis(&model, &frames, &qd);
        let err = (&h - &h_expected).norm() / h_expected.norm().max(1e-12);
        assert!(err < 1e-12, "h {h} vs {h_expected}");
        let g = gravity(&model, &frames);
        assert!(
            (&g - &g_expected).norm() / g_expected.norm() < 1e-13,
            "g {g} vs {g_expected}"
        );
    }
}

#[test]
fn two_link_hand_manipulability_is_l1_l2_sin_q2() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    for _ in 0..50 {
        let links = [random_link(&mut rng), random_link(&mut rng)];
        let model = arm(&links, 9.81);
        let q: [f64; 2] = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        let got = reference(&model, &q, &IndexOptions::default())
            .unwrap()
            .manip[1];
        let expected = links[0].length * links[1].length * q[1].sin().abs();
        assert!(
            (got - expected).abs() <= 1e-12 * expected.max(1e-3),
            "{got} vs {expected}"
        );
    }
}

/// The three-link arm's hand position (y, z) and its Jacobian, written out by hand:
/// y = −Σ lₖ sin θₖ, z = Σ lₖ cos θₖ, θₖ = q₁ + … + qₖ; ∂/∂qᵢ sums the links k ≥ i.
fn hand_jacobian(l: [f64; 3], q: [f64; 3]) -> DMatrix<f64> {
    let th = [q[0], q[0] + q[1], q[0] + q[1] + q[2]];
    let mut j = DMatrix::zeros(2, 3);
    for i in 0..3 {
        for k in i..3 {
            j[(0, i)] -= l[k] * th[k].cos();
            j[(1, i)] -= l[k] * th[k].sin();
        }
    }
    j
}

/// M from the kinetic energy: each link's centre-of-mass Jacobian (by hand, as above, with
/// the link's own term at its centre of mass) and its angular Jacobian (ones up to the link).
fn energy_mass_matrix(links: &[Link; 3], q: [f64; 3]) -> DMatrix<f64> {
    let th = [q[0], q[0] + q[1], q[0] + q[1] + q[2]];
    let mut m = DMatrix::zeros(3, 3);
    for (i, link) in links.iter().enumerate() {
        let mut jc = DMatrix::zeros(2, 3);
        let mut jw = DMatrix::zeros(1, 3);
        for col in 0..=i {
            jw[(0, col)] = 1.0;
            for k in col..=i {
                let arm = if k == i { link.com } else { links[k].length };
                jc[(0, col)] -= arm * th[k].cos();
                jc[(1, col)] -= arm * th[k].sin();
            }
        }
        m += link.mass * jc.transpose() * &jc + link.inertia * jw.transpose() * &jw;
    }
    m
}

/// n = a × b for the rows a, b of a 2×3 matrix: it spans the matrix's null space.
fn null_vector(j: &DMatrix<f64>) -> DVector<f64> {
    let a = Vector3::new(j[(0, 0)], j[(0, 1)], j[(0, 2)]);
    let b = Vector3::new(j[(1, 0)], j[(1, 1)], j[(1, 2)]);
    let n = a.cross(&b);
    DVector::from_column_slice(n.as_slice())
}

/// A random three-link arm at a random configuration away from the stretched arm, with its
/// hand Jacobian J (by hand) and the null vector n of J.
struct ThreeLink {
    links: [Link; 3],
    model: Model,
    q: [f64; 3],
    l: [f64; 3],
    j: DMatrix<f64>,
    n: DVector<f64>,
}

/// `count` draws from `seed`, less those near the stretched arm, where the null space is not a
/// line.
fn three_link_arms(seed: u64, count: usize) -> Vec<ThreeLink> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    for _ in 0..count {
        let links = [
            random_link(&mut rng),
            random_link(&mut rng),
            random_link(&mut rng),
        ];
        let model = arm(&links, 9.81);
        let q: [f64; 3] = [0, 1, 2].map(|_| rng.random_range(-3.0..3.0));
        let l = [links[0].length, links[1].length, links[2].length];
        let j = hand_jacobian(l, q);
        let n = null_vector(&j);
        if n.norm() >= 1e-3 * l.iter().product::<f64>() {
            out.push(ThreeLink {
                links,
                model,
                q,
                l,
                j,
                n,
            });
        }
    }
    out
}

#[test]
fn three_link_null_space_projectors_are_the_closed_forms() {
    let arms = three_link_arms(4, 100);
    assert!(
        arms.len() > 80,
        "only {} configurations compared",
        arms.len()
    );
    for ThreeLink {
        links,
        model,
        q,
        j,
        n,
        ..
    } in &arms
    {
        let q = *q;
        let ws = Workspace::new(model, &q).unwrap();
        // The task Jacobian's y and z rows are the hand-written J (its x row is zero).
        let task = ws.task();
        let task_yz = DMatrix::from_fn(2, 3, |r, c| task[(r + 1, c)]);
        assert!(rel(&task_yz, j) < 1e-13, "J {task_yz} vs {j}");
        let m = energy_mass_matrix(links, q);
        assert!(rel(&ws.m, &m) < 1e-13, "M {} vs {m}", ws.m);
        // I − (JM⁻¹)⁺(JM⁻¹) projects onto null(JM⁻¹) = span(M n).
        let u = &m * n;
        let p_dyn = &u * u.transpose() / u.norm_squared();
        assert!(
            rel(ws.null_projector(), &p_dyn) < 1e-9,
            "{} vs {p_dyn}",
            ws.null_projector()
        );
        // Λᵏ₁ = J₁ (I − J⁺J), and I − J⁺J = n nᵀ/‖n‖².
        let p_kin = n * n.transpose() / n.norm_squared();
        let j1 = ws.jacobian(1);
        assert!(rel(&ws.lambda_kinematic(1), &(&j1 * &p_kin)) < 1e-9);
    }
}

/// Link 1's DRMM of a three-link arm by hand. The null space of the 2×3 task is a line, so the
/// dynamic projector is P = u uᵀ with u = M n/‖M n‖ (above), and Λ₁ = J₁ M⁻¹ u uᵀ is of rank
/// one (r₁ = min(2, 1, 2) = 1): its one singular value is ‖J₁ M⁻¹ u‖ ‖u‖ = ‖J₁ n‖ / ‖M n‖. Link
/// 1's tip moves with q₁ only, J₁ = l₁ (−cos q₁, −sin q₁)ᵀ e₁ᵀ, so ‖J₁ n‖ = l₁ |n₁|:
/// DRMM₁ = l₁ |n₁| / ‖M n‖, and for the kinematic index (M = I) RMM₁ = l₁ |n₁| / ‖n‖.
#[test]
fn three_link_drmm_of_link_1_is_l1_n1_over_mn() {
    let arms = three_link_arms(5, 100);
    assert!(
        arms.len() > 80,
        "only {} configurations compared",
        arms.len()
    );
    for ThreeLink {
        links,
        model,
        q,
        l,
        n,
        ..
    } in &arms
    {
        let (q, l) = (*q, *l);
        let m = energy_mass_matrix(links, q);
        let drmm = l[0] * n[0].abs() / (&m * n).norm();
        let rmm = l[0] * n[0].abs() / n.norm();
        let got = reference(model, &q, &IndexOptions::default()).unwrap();
        assert!(
            (got.drmm[0] - drmm).abs() <= 1e-9 * drmm,
            "{} vs {drmm}",
            got.drmm[0]
        );
        assert!(
            (got.rmm[0] - rmm).abs() <= 1e-9 * rmm,
            "{} vs {rmm}",
            got.rmm[0]
        );
    }
}
