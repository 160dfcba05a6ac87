//! The checks of a model that need its algorithms (Pinocchio's `check-model`): the configurations
//! they sample, and a mass matrix that is positive definite there. The loaders run them.

use super::{Frames, crba};
use crate::error::{Error, Result};
use crate::model::Model;

/// The configurations the generic rank rule samples: 64 uniform draws within the limits,
/// from a fixed seed.
pub fn sample_configs(model: &Model) -> Vec<Vec<f64>> {
    draw_configs(model, 64, 0x5eed_d2a0)
}

/// `samples` configurations drawn uniformly within the joints' sampling ranges from `seed`, q1
/// first in each (a range that is a single value gives that value).
pub fn draw_configs(model: &Model, samples: usize, seed: u64) -> Vec<Vec<f64>> {
    use rand::{Rng, SeedableRng};
    let ranges: Vec<[f64; 2]> = model.joints.iter().map(|j| j.sample_range()).collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..samples)
        .map(|_| {
            ranges
                .iter()
                .map(|&[lo, hi]| {
                    if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    }
                })
                .collect()
        })
        .collect()
}

/// The error of a configuration at which `model`'s inertia matrix M is singular (M⁻¹ or q̈ is
/// asked for there).
pub fn singular_inertia(model: &Model) -> Error {
    Error::Model(format!(
        "{}: the inertia matrix is singular at this configuration",
        model.name
    ))
}

/// Refuses a chain whose inertia matrix is singular, naming a joint that moves no mass.
pub fn check_mass_matrix(model: &Model) -> Result<()> {
    let n = model.n();
    for q in sample_configs(model) {
        let frames = Frames::new(model, &q);
        let m = crba(model, &frames);
        let scale = (0..n).map(|k| m[(k, k)]).fold(0.0, f64::max);
        if let Some(k) = (0..n).find(|&k| m[(k, k)].is_nan() || m[(k, k)] <= 1e-12 * scale) {
            return Err(Error::Model(format!(
                "{}: joint '{}' moves no mass or inertia (its diagonal entry of M is {:e}): \
                 M is singular",
                model.name,
                model.joints[k].name,
                m[(k, k)]
            )));
        }
        let eig = m.symmetric_eigen().eigenvalues;
        if eig.min().is_nan() || eig.min() <= 1e-12 * eig.max() {
            return Err(Error::Model(format!(
                "{}: the inertia matrix is singular at q = {:?} (two joints move the same \
                 mass the same way?)",
                model.name, q
            )));
        }
    }
    Ok(())
}
