//! The generic rank rule: how many singular values each index's product takes on an arm, sampled
//! over configurations (docs/spatial.md). The loaders run it once per model.

use super::checks::sample_configs;
use super::svd::singular_values;
use super::workspace::Workspace;
use super::{Frames, task_jacobian};
use crate::model::{Model, Ranks, Task};

/// Relative cut of the generic rank rule: singular values above this fraction of the largest
/// singular value of the unprojected matrix count.
pub const RANK_CUT: f64 = 1e-4;

/// Singular values above `cut` of `scale`.
fn numerical_rank(s: &[f64], scale: f64) -> usize {
    s.iter().filter(|&&x| x > RANK_CUT * scale).count()
}

/// The generic ranks of `model` by the rule: at each sampled configuration, the count of
/// singular values above [`RANK_CUT`] of the largest singular value of the unprojected
/// matrix (Jⱼ M⁻¹ for Λⱼ, Jⱼ for Λᵏⱼ; for Jⱼ and Jⱼ M⁻¹, the largest over every link of the
/// arm), maximised over the samples. Samples where the task itself is below its generic rank
/// are left out (the null space grows there).
pub fn generic_ranks(model: &Model) -> Ranks {
    let n = model.n();
    let configs = sample_configs(model);
    let task_s: Vec<Vec<f64>> = configs
        .iter()
        .map(|q| {
            let frames = Frames::new(model, q);
            singular_values(&task_jacobian(model, &frames))
        })
        .collect();
    let task = task_s
        .iter()
        .map(|s| numerical_rank(s, s[0]))
        .max()
        .unwrap_or(0);
    let samples: Vec<(Workspace, &Vec<f64>)> = configs
        .iter()
        .zip(&task_s)
        .filter_map(|(q, s)| Some((Workspace::with_task_rank(model, q, task).ok()?, s)))
        .collect();
    let mut r = Ranks {
        n,
        task,
        drmm: vec![0; n - 1],
        rmm: vec![0; n - 1],
        manip: vec![0; n],
        dynmanip: vec![0; n],
        hand_axes: [0; 2],
    };
    for (w, ts) in &samples {
        if task == 0 || numerical_rank(ts, ts[0]) < task {
            continue;
        }
        let jac: Vec<_> = (1..n).map(|j| w.jacobian(j)).collect();
        let dynj: Vec<_> = jac.iter().map(|jj| jj * &w.m_inv).collect();
        let s_jac: Vec<Vec<f64>> = jac.iter().map(singular_values).collect();
        let s_dyn: Vec<Vec<f64>> = dynj.iter().map(singular_values).collect();
        let top = |s: &[Vec<f64>], extra: f64| s.iter().map(|v| v[0]).fold(extra, f64::max);
        let s_hand = singular_values(&w.jacobian(n));
        if model.task == Task::Pose {
            let hand = w.task();
            for (slot, first) in r.hand_axes.iter_mut().zip([0, 3]) {
                let rows = hand.rows(first, 3).into_owned();
                let s = singular_values(&rows);
                *slot = (*slot).max(numerical_rank(&s, s[0]));
            }
        }
        let s_hand_dyn = singular_values(&(w.jacobian(n) * &w.m_inv));
        let (jac_top, dyn_top) = (top(&s_jac, s_hand[0]), top(&s_dyn, s_hand_dyn[0]));
        for j in 1..n {
            let sl = singular_values(&w.lambda(j));
            r.drmm[j - 1] = r.drmm[j - 1].max(numerical_rank(&sl, s_dyn[j - 1][0]));
            let sk = singular_values(&w.lambda_kinematic(j));
            r.rmm[j - 1] = r.rmm[j - 1].max(numerical_rank(&sk, s_jac[j - 1][0]));
            r.manip[j - 1] = r.manip[j - 1].max(numerical_rank(&s_jac[j - 1], jac_top));
            r.dynmanip[j - 1] = r.dynmanip[j - 1].max(numerical_rank(&s_dyn[j - 1], dyn_top));
        }
    }
    r.manip[n - 1] = task;
    r.dynmanip[n - 1] = task;
    if model.task == Task::Position {
        r.hand_axes = [task, 0];
    }
    r
}
