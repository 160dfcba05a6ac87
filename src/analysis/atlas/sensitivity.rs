//! How much each link's DRMM depends on each joint ([`sensitivities`], the atlas module's docs
//! say how), and the pair of joints each link is mapped over ([`choose_pair`]).

use super::{STEP, WELL_CONDITIONED};
use crate::algorithm::{Frames, draw_configs, task_jacobian};
use crate::error::Result;
use crate::indices::{Kind, Workspace, singular_values};
use crate::model::Model;
use crate::run::pair::axis_span;
use rayon::prelude::*;
use serde::Serialize;

/// How much each link's DRMM depends on each joint ([`sensitivities`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivities {
    /// What was computed, in words.
    pub method: String,
    /// Configurations drawn.
    pub samples: usize,
    /// Of them, those where the hand's task is well conditioned.
    pub well_conditioned: usize,
    /// The central differences' step, rad or m.
    pub step: f64,
    /// The samples' seed.
    pub seed: u64,
    /// Per link that has a DRMM.
    pub links: Vec<LinkSensitivity>,
}

/// One link's sensitivities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkSensitivity {
    /// The link, 1-based.
    pub link: usize,
    /// Samples where every difference of this link's DRMM was finite.
    pub used: usize,
    /// Per joint (q1 first): the mean of |wₖ ∂drmm_j/∂qₖ|, in drmm_j's unit.
    pub per_joint: Vec<f64>,
    /// The median of drmm_j over the samples used: a typical value, to tell a map that is zero
    /// to rounding at its home from one that is merely small.
    pub median: f64,
}

/// DRMMs of every link (NaN where the link has none or the hand is singular) at q (model
/// units), as the reference computes them (the product of the generic rank's largest singular
/// values of Λⱼ), without the reference's other indices.
pub(super) fn drmms(model: &Model, q: &[f64]) -> Result<Vec<f64>> {
    let ws = Workspace::new(model, q)?;
    let ranks = &model.ranks().drmm;
    if ws.hand_singular() {
        return Ok(vec![f64::NAN; ranks.len()]);
    }
    Ok(ranks
        .iter()
        .enumerate()
        .map(|(j, &r)| {
            if r == 0 {
                f64::NAN
            } else {
                singular_values(&ws.lambda(j + 1)).iter().take(r).product()
            }
        })
        .collect())
}

/// Per sample: every link's drmm_j and ∂drmm_j/∂q_k for every (j, k).
type Sample = (Vec<f64>, Vec<Vec<f64>>);

/// The sensitivities of every link's DRMM to every joint (the module's docs say how), from
/// `samples` configurations drawn uniformly within the joints' ranges with `seed`.
pub fn sensitivities(model: &Model, samples: usize, seed: u64) -> Result<Sensitivities> {
    let ranges: Vec<[f64; 2]> = model.joints.iter().map(|j| j.sample_range()).collect();
    let configs = draw_configs(model, samples, seed);
    let derivatives: Vec<Option<Sample>> = configs
        .par_iter()
        .map(|q| differentiate(model, q))
        .collect::<Result<_>>()?;
    let well_conditioned = derivatives.iter().filter(|d| d.is_some()).count();
    let links = model
        .ranks()
        .links(Kind::Drmm)
        .iter()
        .map(|&link| link_sensitivity(link, &ranges, &derivatives))
        .collect();
    Ok(Sensitivities {
        method: format!(
            "mean over random configurations within the joint limits (hand task σ_r/σ₁ ≥ {}) of \
             |w_k ∂drmm_j/∂q_k|, w_k the width of joint k's range (rad or m), by central \
             differences (step {STEP:e}) of the f64 reference",
            WELL_CONDITIONED
        ),
        samples,
        well_conditioned,
        step: STEP,
        seed,
        links,
    })
}

/// Every link's DRMM at q and its central differences along every joint; `None` where the
/// hand's task is near singular.
fn differentiate(model: &Model, q: &[f64]) -> Result<Option<Sample>> {
    crate::interrupt::check()?;
    let n = model.n();
    if model.ranks().task == 0 || hand_condition(model, q) < WELL_CONDITIONED {
        return Ok(None);
    }
    let value = drmms(model, q)?;
    let mut d = vec![vec![0.0; n]; n - 1];
    for k in 0..n {
        let mut plus = q.to_vec();
        let mut minus = q.to_vec();
        plus[k] += STEP;
        minus[k] -= STEP;
        let (a, b) = (drmms(model, &plus)?, drmms(model, &minus)?);
        for j in 0..n - 1 {
            d[j][k] = (a[j] - b[j]) / (2.0 * STEP);
        }
    }
    Ok(Some((value, d)))
}

/// One link's sensitivities from the samples where its DRMM and every difference are finite.
fn link_sensitivity(
    link: usize,
    ranges: &[[f64; 2]],
    derivatives: &[Option<Sample>],
) -> LinkSensitivity {
    let (values, rows): (Vec<f64>, Vec<&Vec<f64>>) = derivatives
        .iter()
        .flatten()
        .map(|(v, d)| (v[link - 1], &d[link - 1]))
        .filter(|(v, row)| v.is_finite() && row.iter().all(|x| x.is_finite()))
        .unzip();
    let per_joint = (0..ranges.len())
        .map(|k| {
            let width = ranges[k][1] - ranges[k][0];
            rows.iter().map(|row| (width * row[k]).abs()).sum::<f64>() / rows.len().max(1) as f64
        })
        .collect();
    LinkSensitivity {
        link,
        used: rows.len(),
        per_joint,
        median: median(values),
    }
}

/// σ_r/σ₁ of the hand's task Jacobian at q (model units), r the task's generic rank.
pub(super) fn hand_condition(model: &Model, q: &[f64]) -> f64 {
    let s = singular_values(&task_jacobian(model, &Frames::new(model, q)));
    match model.ranks().task {
        0 => 0.0,
        r => s[r - 1] / s[0],
    }
}

/// The median of `v` (NaN for none).
fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The two joints of largest sensitivity among those whose range is wider than a point, in
/// joint order; `None` where fewer than two joints can be swept or no sensitivity is finite.
pub fn choose_pair(model: &Model, per_joint: &[f64]) -> Option<[usize; 2]> {
    let mut order: Vec<usize> = (0..model.n())
        .filter(|&k| {
            let (from, to) = axis_span(model, k);
            to > from && per_joint[k].is_finite()
        })
        .collect();
    // largest first; ties to the earlier joint
    order.sort_by(|&a, &b| per_joint[b].total_cmp(&per_joint[a]).then(a.cmp(&b)));
    match order[..] {
        [a, b, ..] => Some([a.min(b), a.max(b)]),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::indices::{self, IndexOptions};
    use rand::{Rng, SeedableRng};

    #[test]
    fn no_link_depends_on_the_first_joint() {
        // Turning the whole arm about joint 1's axis changes no singular value: its
        // sensitivity is zero to rounding (of the differences), and it is never chosen.
        let model = crate::testing::preset("panda");
        let s = sensitivities(&model, 16, 1).unwrap();
        assert!(s.well_conditioned > 8);
        for l in &s.links {
            let top = l.per_joint.iter().copied().fold(0.0, f64::max);
            assert!(
                l.per_joint[0] < 1e-6 * top,
                "link {}: {:?}",
                l.link,
                l.per_joint
            );
            assert!(!choose_pair(&model, &l.per_joint).unwrap().contains(&0));
            // a link's DRMM depends on joints beyond it too (through M and the hand)
            assert!(top > 0.0 && l.used > 0);
        }
    }

    #[test]
    fn the_drmms_are_the_references() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for name in ["panda", "pa10", "paper"] {
            let model = crate::testing::preset(name);
            assert!(model.ranks().drmm.iter().any(|&r| r > 0));
            for q in crate::algorithm::sample_configs(&model).iter().take(8) {
                let want = indices::reference(&model, q, &IndexOptions::default())
                    .unwrap()
                    .drmm;
                let got = drmms(&model, q).unwrap();
                for (a, b) in want.iter().zip(&got) {
                    assert!(
                        a.is_nan() == b.is_nan() && (a.is_nan() || a == b),
                        "{want:?} {got:?}"
                    );
                }
            }
            // the stretched arm (the PA-10 and the paper's arm straight up): NaN everywhere
            if name != "panda" {
                let mut q = vec![0.0; model.n()];
                q[0] = rng.random_range(-1.0..1.0);
                assert!(
                    drmms(&model, &q).unwrap().iter().all(|x| x.is_nan()),
                    "{name}"
                );
            }
        }
    }
}
