#![doc = include_str!("../README.md")]
//!
//! # The layers (ARCHITECTURE.md), from the ground up
//!
//! ground ([`error`], [`values`], [`slice`](mod@slice), [`interrupt`], [`ranks`], [`geometry`]) · [`model`] (the arm as data) ·
//! [`load`] (TOML, URDF, presets) · [`algorithm`] (kinematics, CRBA, RNEA, the model checks) ·
//! [`indices`] (the f64 reference) · [`engine`] (jobs, tiles, the shaders and their CPU twins) ·
//! [`export`] (files out) · [`run`] (a job end to end) · [`analysis`] (paper, atlas, track,
//! simulate, bench). The faces (`src/cli`, `python/src`) sit on top.

pub mod algorithm;
pub mod analysis;
pub mod engine;
pub mod error;
pub mod explore;
pub mod export;
pub mod geometry;
pub mod indices;
pub mod interrupt;
pub mod load;
pub mod model;
pub mod ranks;
pub mod run;
pub mod slice;
pub mod testing;
pub mod values;

pub use error::{Error, Result};
