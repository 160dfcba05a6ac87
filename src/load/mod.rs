//! The loaders: text in (a planar TOML file, a URDF, an MJCF, a xacro file, a preset's name), a
//! checked [`Model`] out. URDF and MJCF share the step from a tree of bodies to the chain
//! ([`tree`]).
//! The checks that need the algorithms (the mass matrix over sampled configurations, the
//! generic ranks) run here, once per model, so that the model itself stays data.

pub mod mjcf;
pub mod presets;
pub mod toml;
pub mod tree;
pub mod urdf;
pub mod xacro;

pub use presets::{PRESETS, preset_names, preset_urdf};
pub use urdf::ChainOptions;

use crate::algorithm;
use crate::error::Result;
use crate::model::Model;

/// A model from its parts, made ready for use: refused where M is singular at the sampled
/// configurations (a joint that moves no mass), then given its generic ranks.
pub fn check(mut model: Model) -> Result<Model> {
    algorithm::check_mass_matrix(&model)?;
    model.ranks = algorithm::generic_ranks(&model);
    Ok(model)
}
