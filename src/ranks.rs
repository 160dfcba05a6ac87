//! The generic rank of every index on an arm: how many singular values its product takes. A word
//! of the ground: the model keeps its ranks, map.json records them, the pictures derive units from
//! them. The planar arms have a closed form; any other arm's ranks are sampled by the loader
//! (`algorithm::ranks`). What the ranks mean for each index (`of`, `links`, `why_not`) is the
//! catalogue's (`indices::catalogue`).

/// The generic rank of every index of an arm: the largest numerical rank over the
/// configurations `algorithm::sample_configs` draws. Vectors are indexed by link − 1.
#[derive(Default, Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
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
    /// Under a pose task, the rank of the hand Jacobian's linear rows and of its angular rows
    /// (and of each times M⁻¹): the hand's ranks under `--axes trans` and `--axes rot`.
    #[serde(default)]
    pub hand_axes: [usize; 2],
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
            hand_axes: [2, 0],
        }
    }

    /// These ranks with the hand's manip and dynmanip ranks those of the rows `axes` takes.
    pub fn for_axes(&self, axes: crate::model::HandAxes) -> Ranks {
        let mut ranks = self.clone();
        let rank = match axes {
            crate::model::HandAxes::All => return ranks,
            crate::model::HandAxes::Trans => self.hand_axes[0],
            crate::model::HandAxes::Rot => self.hand_axes[1],
        };
        if let (Some(m), Some(d)) = (ranks.manip.last_mut(), ranks.dynmanip.last_mut()) {
            (*m, *d) = (rank, rank);
        }
        ranks
    }
}
