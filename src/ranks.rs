//! The generic rank of every index on an arm: how many singular values its product takes. A word
//! of the ground: the model keeps its ranks, map.json records them, the pictures derive units from
//! them. The planar arms have a closed form; any other arm's ranks are sampled by the loader
//! (`algorithm::ranks`). [`HandAxes`] says which rows of a pose task the hand's own indices
//! take (`--axes`), each with its rank. What the ranks mean for each index (`of`, `links`,
//! `why_not`) is the catalogue's (`indices::catalogue`).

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
    pub fn for_axes(&self, axes: HandAxes) -> Ranks {
        let mut ranks = self.clone();
        let rank = match axes {
            HandAxes::All => return ranks,
            HandAxes::Trans => self.hand_axes[0],
            HandAxes::Rot => self.hand_axes[1],
        };
        if let (Some(m), Some(d)) = (ranks.manip.last_mut(), ranks.dynmanip.last_mut()) {
            (*m, *d) = (rank, rank);
        }
        ranks
    }
}

/// Which rows of a pose task's Jacobian the hand's own indices (`manip_n`, `dynmanip_n` and their
/// `minsv`, `invcond`) take (`--axes`, Robotics Toolbox's `axes=`): all six, the linear three
/// or the angular three. The task that the null space keeps is the whole pose in every case.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HandAxes {
    /// The task's rows.
    #[default]
    All,
    /// The linear rows 0…2.
    Trans,
    /// The angular rows 3…5.
    Rot,
}

impl HandAxes {
    /// Parses `all`, `trans` or `rot`.
    pub fn parse(text: &str) -> crate::error::Result<HandAxes> {
        match text {
            "all" => Ok(HandAxes::All),
            "trans" => Ok(HandAxes::Trans),
            "rot" => Ok(HandAxes::Rot),
            other => Err(crate::error::Error::Argument(format!(
                "--axes '{other}': expected all, trans or rot"
            ))),
        }
    }

    /// `all`, `trans` or `rot`.
    pub fn name(self) -> &'static str {
        match self {
            HandAxes::All => "all",
            HandAxes::Trans => "trans",
            HandAxes::Rot => "rot",
        }
    }

    /// The first of the three rows taken, where three are (`None`: all of the task's).
    pub fn first_row(self) -> Option<usize> {
        match self {
            HandAxes::All => None,
            HandAxes::Trans => Some(0),
            HandAxes::Rot => Some(3),
        }
    }

    /// The code the spatial shader and its twin read: 0 all, 1 trans, 2 rot.
    pub fn code(self) -> u32 {
        self as u32
    }
}
