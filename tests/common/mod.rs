//! What several integration tests share.

use drmap::indices::{Kind, Quantity};
use drmap::model::{Model, Task};

/// Every quantity the arm has, on every link that has it, less what only the reference
/// computes: the hand's manip and dynmanip under a pose task below rank 6.
pub fn fast_path_quantities(model: &Model) -> Vec<Quantity> {
    let ranks = model.ranks();
    let mut q: Vec<Quantity> = Kind::ALL
        .iter()
        .filter_map(|&k| Quantity::select(ranks, &[k], &[]).ok())
        .flatten()
        .collect();
    if model.task == Task::Pose && ranks.task < 6 {
        q.retain(|q| !(matches!(q.kind, Kind::Manip | Kind::Dynmanip) && q.link == model.n()));
    }
    q
}
