//! drmap: Dynamic Reconfiguration Manipulability maps of redundant planar arms.

pub mod dynamics;
pub mod error;
pub mod export;
pub mod indices;
pub mod kinematics;
pub mod robot;
pub mod testing;

pub use error::{Error, Result};
