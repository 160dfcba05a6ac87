//! The catalogue of indices: their names ([`Kind`], [`Quantity`]), their options, and the
//! generic rank of each ([`Ranks`]) — how many singular values its product takes on a given arm.

use crate::error::{Error, Result};
use crate::model::Model;

/// How many singular values enter the products `drmm_j` and `rmm_j`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum RankRule {
    /// rⱼ = min(2, j, n − j): the generic rank; the measures fall continuously to 0 at singularities.
    Generic,
    /// The paper-literal count of singular values above `tol` · σ₁ of the unprojected matrix
    /// (Jⱼ M⁻¹ for the DRMM, Jⱼ for the RMM), so that Λⱼ ≈ 0 counts as rank 0.
    Numerical {
        /// Relative tolerance.
        tol: f64,
    },
}

/// Options of the indices: the rank rule and the DRMSI weights and scale.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct IndexOptions {
    /// Which singular values the products take.
    pub rank: RankRule,
    /// Singular-value scale s of the DRMSI (the paper uses 100).
    pub scale: f64,
    /// Weights aⱼ of the DRMSI, one per intermediate link; `None` is all ones.
    pub weights: Option<Vec<f64>>,
}

impl Default for IndexOptions {
    fn default() -> Self {
        IndexOptions {
            rank: RankRule::Generic,
            scale: 1.0,
            weights: None,
        }
    }
}

impl IndexOptions {
    /// Weight aⱼ of link j (1-based).
    pub fn weight(&self, j: usize) -> f64 {
        self.weights.as_ref().map_or(1.0, |w| w[j - 1])
    }
}

/// A family of indices (docs/indices.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// `drmm_j`, links 1…n−1.
    Drmm,
    /// `rmm_j`, links 1…n−1.
    Rmm,
    /// `drmsi`, the whole arm.
    Drmsi,
    /// `manip_j`, links 1…n.
    Manip,
    /// `dynmanip_j`, links 1…n.
    Dynmanip,
    /// `reach_j(u)`, links 1…n−1.
    Reach,
}

impl Kind {
    /// Every kind, in output order.
    pub const ALL: [Kind; 6] = [
        Kind::Drmm,
        Kind::Rmm,
        Kind::Drmsi,
        Kind::Manip,
        Kind::Dynmanip,
        Kind::Reach,
    ];

    /// The name used on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Drmm => "drmm",
            Kind::Rmm => "rmm",
            Kind::Drmsi => "drmsi",
            Kind::Manip => "manip",
            Kind::Dynmanip => "dynmanip",
            Kind::Reach => "reach",
        }
    }

    /// Parses a kind name.
    pub fn parse(name: &str) -> Result<Kind> {
        Kind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                Error::Argument(format!(
                    "unknown index '{name}' (known: drmm, rmm, drmsi, manip, dynmanip, reach)"
                ))
            })
    }

    /// Whether the kind is of one link (all but the whole-arm `drmsi`).
    pub fn per_link(self) -> bool {
        self != Kind::Drmsi
    }
}

/// One output map: a kind and a link (0 for `drmsi`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Quantity {
    /// The index.
    pub kind: Kind,
    /// The link, 1-based; 0 for the whole-arm `drmsi`.
    pub link: usize,
}

impl Quantity {
    /// `drmm_2`, `drmsi`, ….
    pub fn name(&self) -> String {
        match self.kind {
            Kind::Drmsi => "drmsi".into(),
            k => format!("{}_{}", k.name(), self.link),
        }
    }

    /// The quantities of `kinds` for `links` (every link that has each kind where `links` is
    /// empty). A link asked for by number that has no such index (its generic rank is 0, or it
    /// does not exist) is refused by name.
    pub fn select(ranks: &Ranks, kinds: &[Kind], links: &[usize]) -> Result<Vec<Quantity>> {
        let n = ranks.n;
        if let Some(&bad) = links.iter().find(|&&l| l == 0 || l > n) {
            return Err(Error::Argument(format!(
                "link {bad} does not exist: the arm has links 1…{n}"
            )));
        }
        let mut out = Vec::new();
        for (k, &kind) in kinds.iter().enumerate() {
            if kinds[..k].contains(&kind) {
                continue;
            }
            if !kind.per_link() {
                if !ranks.has(kind, 0) {
                    return Err(Error::Argument(
                        "drmsi: no link of this arm can reconfigure while the hand holds its task"
                            .into(),
                    ));
                }
                out.push(Quantity { kind, link: 0 });
                continue;
            }
            let have = ranks.links(kind);
            let mut chosen: Vec<usize> = if links.is_empty() {
                have.clone()
            } else {
                let mut chosen = Vec::new();
                for &l in links {
                    if have.contains(&l) {
                        chosen.push(l);
                    } else if kinds.len() == 1 || !links.iter().any(|x| have.contains(x)) {
                        return Err(Error::Argument(ranks.why_not(kind, l)));
                    }
                }
                chosen
            };
            chosen.sort_unstable();
            chosen.dedup();
            if chosen.is_empty() {
                return Err(Error::Argument(format!(
                    "{} exists for no link of this {n}-joint arm",
                    kind.name()
                )));
            }
            out.extend(chosen.into_iter().map(|link| Quantity { kind, link }));
        }
        Ok(out)
    }
}

/// Relative cut of the generic rank rule: singular values above this fraction of the largest
/// singular value of the unprojected matrix count.
pub const RANK_CUT: f64 = 1e-4;

/// The generic rank of every index of an arm: the largest numerical rank over the
/// configurations [`Model::rank_samples`] draws. Vectors are indexed by link − 1.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Ranks {
    /// Number of joints.
    pub n: usize,
    /// Rank of the hand's task Jacobian Jₙ (and of Jₙ M⁻¹).
    pub task: usize,
    /// Rank of Λⱼ, links 1…n−1.
    pub drmm: Vec<usize>,
    /// Rank of Λᵏⱼ, links 1…n−1.
    pub rmm: Vec<usize>,
    /// Rank of Jⱼ, links 1…n (n: the task Jacobian).
    pub manip: Vec<usize>,
    /// Rank of Jⱼ M⁻¹, links 1…n (n: the task Jacobian).
    pub dynmanip: Vec<usize>,
}

/// Singular values above `cut` of `scale`.
fn numerical_rank(s: &[f64], scale: f64) -> usize {
    s.iter().filter(|&&x| x > RANK_CUT * scale).count()
}

impl Ranks {
    /// The closed form for a planar arm of n links: min(2, j, n − j) for Λⱼ and Λᵏⱼ (0 for a
    /// 2-link arm, which has no redundancy), min(2, j) for Jⱼ, 2 for the task.
    pub fn planar(n: usize) -> Ranks {
        let reconf: Vec<usize> = (1..n).map(|j| 2.min(j).min(n - j).min(n - 2)).collect();
        let manip: Vec<usize> = (1..=n).map(|j| 2.min(j)).collect();
        Ranks {
            n,
            task: 2,
            drmm: reconf.clone(),
            rmm: reconf,
            manip: manip.clone(),
            dynmanip: manip,
        }
    }

    /// The generic ranks of `model` by the rule: at each sampled configuration, the count of
    /// singular values above [`RANK_CUT`] of the largest singular value of the unprojected
    /// matrix (Jⱼ M⁻¹ for Λⱼ, Jⱼ for Λᵏⱼ; for Jⱼ and Jⱼ M⁻¹, the largest over every link of the
    /// arm), maximised over the samples. Samples where the task itself is below its generic rank
    /// are left out (the null space grows there).
    pub fn sample(model: &Model) -> Ranks {
        let n = model.n();
        let configs = model.rank_samples();
        let task_s: Vec<Vec<f64>> = configs
            .iter()
            .map(|q| {
                let frames = crate::algorithm::Frames::new(model, q);
                super::singular_values(&crate::algorithm::task_jacobian(model, &frames))
            })
            .collect();
        let task = task_s
            .iter()
            .map(|s| numerical_rank(s, s[0]))
            .max()
            .unwrap_or(0);
        let samples: Vec<(super::Workspace, &Vec<f64>)> = configs
            .iter()
            .zip(&task_s)
            .filter_map(|(q, s)| Some((super::Workspace::with_task_rank(model, q, task).ok()?, s)))
            .collect();
        let mut r = Ranks {
            n,
            task,
            drmm: vec![0; n - 1],
            rmm: vec![0; n - 1],
            manip: vec![0; n],
            dynmanip: vec![0; n],
        };
        for (w, ts) in &samples {
            if task == 0 || numerical_rank(ts, ts[0]) < task {
                continue;
            }
            let jac: Vec<_> = (1..n).map(|j| w.jacobian(j)).collect();
            let dynj: Vec<_> = jac.iter().map(|jj| jj * &w.m_inv).collect();
            let s_jac: Vec<Vec<f64>> = jac.iter().map(super::singular_values).collect();
            let s_dyn: Vec<Vec<f64>> = dynj.iter().map(super::singular_values).collect();
            let top = |s: &[Vec<f64>], extra: f64| s.iter().map(|v| v[0]).fold(extra, f64::max);
            let s_hand = super::singular_values(&w.jacobian(n));
            let s_hand_dyn = super::singular_values(&(w.jacobian(n) * &w.m_inv));
            let (jac_top, dyn_top) = (top(&s_jac, s_hand[0]), top(&s_dyn, s_hand_dyn[0]));
            for j in 1..n {
                let sl = super::singular_values(&w.lambda(j));
                r.drmm[j - 1] = r.drmm[j - 1].max(numerical_rank(&sl, s_dyn[j - 1][0]));
                let sk = super::singular_values(&w.lambda_kinematic(j));
                r.rmm[j - 1] = r.rmm[j - 1].max(numerical_rank(&sk, s_jac[j - 1][0]));
                r.manip[j - 1] = r.manip[j - 1].max(numerical_rank(&s_jac[j - 1], jac_top));
                r.dynmanip[j - 1] = r.dynmanip[j - 1].max(numerical_rank(&s_dyn[j - 1], dyn_top));
            }
        }
        r.manip[n - 1] = task;
        r.dynmanip[n - 1] = task;
        r
    }

    /// The rank of `kind` for `link` (for `drmsi`, whether any link has a DRMM: 1 or 0).
    pub fn of(&self, kind: Kind, link: usize) -> usize {
        let at = |v: &[usize]| v.get(link.wrapping_sub(1)).copied().unwrap_or(0);
        match kind {
            Kind::Drmm | Kind::Reach => at(&self.drmm),
            Kind::Rmm => at(&self.rmm),
            Kind::Manip => at(&self.manip),
            Kind::Dynmanip => at(&self.dynmanip),
            Kind::Drmsi => usize::from(self.drmm.iter().any(|&r| r > 0)),
        }
    }

    /// Whether the arm has `kind` for `link` (0 for `drmsi`).
    pub fn has(&self, kind: Kind, link: usize) -> bool {
        self.of(kind, link) > 0
    }

    /// The links that have `kind` (empty for `drmsi`).
    pub fn links(&self, kind: Kind) -> Vec<usize> {
        if !kind.per_link() {
            return Vec::new();
        }
        (1..=self.n).filter(|&l| self.has(kind, l)).collect()
    }

    /// Why link `link` has no `kind`.
    pub fn why_not(&self, kind: Kind, link: usize) -> String {
        let n = self.n;
        let name = Quantity { kind, link }.name();
        if link == 0 || link > n {
            format!("{name}: the arm has links 1…{n}")
        } else if matches!(kind, Kind::Drmm | Kind::Rmm | Kind::Reach) && link == n {
            format!(
                "{name} does not exist: reconfiguration indices are of the intermediate links                  1…{}, link {n} is the hand",
                n - 1
            )
        } else {
            format!(
                "{name} does not exist: the generic rank of link {link} is 0 (its point cannot                  move while the hand holds its task, e.g. it lies on the first joint's axis)"
            )
        }
    }
}
