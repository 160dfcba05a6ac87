//! The catalogue of indices: their names ([`Kind`], [`Quantity`]), their options, and the
//! generic rank of each ([`Ranks`]) — how many singular values its product takes on a given arm.

use crate::error::{Error, Result};
use crate::model::{HandAxes, Ranks, Task};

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
    /// Which rows of a pose task's Jacobian the hand's own indices take (`--axes`).
    pub hand_axes: HandAxes,
}

impl Default for IndexOptions {
    fn default() -> Self {
        IndexOptions {
            rank: RankRule::Generic,
            scale: 1.0,
            weights: None,
            hand_axes: HandAxes::All,
        }
    }
}

impl IndexOptions {
    /// Weight aⱼ of link j (1-based).
    pub fn weight(&self, j: usize) -> f64 {
        self.weights.as_ref().map_or(1.0, |w| w[j - 1])
    }

    /// `--axes trans|rot` takes rows of a pose task: refused for a position task.
    pub fn check_hand_axes(&self, task: Task) -> Result<()> {
        if self.hand_axes != HandAxes::All && task != Task::Pose {
            return Err(Error::Argument(format!(
                "--axes {}: the hand's translational and rotational parts are those of a pose \
                 task (--task pose); this arm's task is position",
                self.hand_axes.name()
            )));
        }
        Ok(())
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
    /// `drmm_minsv_j`: the smallest of the rⱼ singular values the DRMM multiplies.
    #[serde(rename = "drmm_minsv")]
    DrmmMinsv,
    /// `drmm_invcond_j`: the smallest of those over the largest (the DRME's isotropy, 0…1).
    #[serde(rename = "drmm_invcond")]
    DrmmInvcond,
    /// `rmm_minsv_j`.
    #[serde(rename = "rmm_minsv")]
    RmmMinsv,
    /// `rmm_invcond_j`.
    #[serde(rename = "rmm_invcond")]
    RmmInvcond,
    /// `manip_minsv_j` (Robotics Toolbox's `minsingular`).
    #[serde(rename = "manip_minsv")]
    ManipMinsv,
    /// `manip_invcond_j` (Robotics Toolbox's `invcondition`).
    #[serde(rename = "manip_invcond")]
    ManipInvcond,
    /// `dynmanip_minsv_j`.
    #[serde(rename = "dynmanip_minsv")]
    DynmanipMinsv,
    /// `dynmanip_invcond_j`.
    #[serde(rename = "dynmanip_invcond")]
    DynmanipInvcond,
}

/// How a kind sums up the singular values of its family's matrix (the r largest, r its generic
/// rank): their product, the smallest, or the smallest over the largest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// σ₁⋯σ_r (and the kinds that are no product of singular values: `drmsi`, `reach`).
    Product,
    /// σ_r.
    Minsv,
    /// σ_r / σ₁.
    Invcond,
}

impl Kind {
    /// Every kind, in output order: the products and the paper's indices, then the smallest
    /// singular values and inverse condition numbers.
    pub const ALL: [Kind; 14] = [
        Kind::Drmm,
        Kind::Rmm,
        Kind::Drmsi,
        Kind::Manip,
        Kind::Dynmanip,
        Kind::Reach,
        Kind::DrmmMinsv,
        Kind::DrmmInvcond,
        Kind::RmmMinsv,
        Kind::RmmInvcond,
        Kind::ManipMinsv,
        Kind::ManipInvcond,
        Kind::DynmanipMinsv,
        Kind::DynmanipInvcond,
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
            Kind::DrmmMinsv => "drmm_minsv",
            Kind::DrmmInvcond => "drmm_invcond",
            Kind::RmmMinsv => "rmm_minsv",
            Kind::RmmInvcond => "rmm_invcond",
            Kind::ManipMinsv => "manip_minsv",
            Kind::ManipInvcond => "manip_invcond",
            Kind::DynmanipMinsv => "dynmanip_minsv",
            Kind::DynmanipInvcond => "dynmanip_invcond",
        }
    }

    /// Parses a kind name.
    pub fn parse(name: &str) -> Result<Kind> {
        Kind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
                Error::Argument(format!(
                    "unknown index '{name}' (known: {})",
                    known.join(", ")
                ))
            })
    }

    /// Whether the kind is of one link (all but the whole-arm `drmsi`).
    pub fn per_link(self) -> bool {
        self != Kind::Drmsi
    }

    /// The product whose singular values this kind reads (itself for the products, `drmsi` and
    /// `reach`): `drmm_minsv` → `drmm`.
    pub fn family(self) -> Kind {
        match self {
            Kind::DrmmMinsv | Kind::DrmmInvcond => Kind::Drmm,
            Kind::RmmMinsv | Kind::RmmInvcond => Kind::Rmm,
            Kind::ManipMinsv | Kind::ManipInvcond => Kind::Manip,
            Kind::DynmanipMinsv | Kind::DynmanipInvcond => Kind::Dynmanip,
            k => k,
        }
    }

    /// How the kind sums up its family's singular values.
    pub fn measure(self) -> Measure {
        match self {
            Kind::DrmmMinsv | Kind::RmmMinsv | Kind::ManipMinsv | Kind::DynmanipMinsv => {
                Measure::Minsv
            }
            Kind::DrmmInvcond | Kind::RmmInvcond | Kind::ManipInvcond | Kind::DynmanipInvcond => {
                Measure::Invcond
            }
            _ => Measure::Product,
        }
    }

    /// The kind of `family` (a product) that takes `measure`.
    pub fn of(family: Kind, measure: Measure) -> Kind {
        Kind::ALL
            .into_iter()
            .find(|k| k.family() == family.family() && k.measure() == measure)
            .unwrap_or(family)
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
        match kind.family() {
            Kind::Drmm | Kind::Reach => at(&self.drmm),
            Kind::Rmm => at(&self.rmm),
            Kind::Manip => at(&self.manip),
            Kind::Dynmanip => at(&self.dynmanip),
            _ => usize::from(self.drmm.iter().any(|&r| r > 0)),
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
        } else if matches!(kind.family(), Kind::Drmm | Kind::Rmm | Kind::Reach) && link == n {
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
