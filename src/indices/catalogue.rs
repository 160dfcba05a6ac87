//! The catalogue of indices: their names ([`Kind`], [`Quantity`]), their options, and the
//! generic rank of each ([`Ranks`]) — how many singular values its product takes on a given arm.

use crate::error::{Error, Result};
use crate::model::Ranks;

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

    /// The DRMSI weights, where given, are one per intermediate link of an arm of n joints.
    pub fn check_weights(&self, n: usize) -> Result<()> {
        match &self.weights {
            Some(w) if w.len() != n - 1 => Err(Error::Argument(format!(
                "{} DRMSI weights given, the arm has {} intermediate links",
                w.len(),
                n - 1
            ))),
            _ => Ok(()),
        }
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

pub use crate::algorithm::ranks::RANK_CUT;

impl Ranks {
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
