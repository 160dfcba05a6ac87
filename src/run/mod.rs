//! A job end to end: the arm, slice and backend chosen from a spec ([`select`]), maps in memory
//! and on disk ([`map`]), exact values at configurations ([`eval`]) and their exact gradients
//! ([`gradient`], by the dual numbers of [`dual`]), the accuracy check against the reference
//! ([`check`], [`verify`]), the map of a pair of joints over their ranges ([`pair`]), a map in
//! memory from its spec ([`plan`]), an arm's link points ([`arm`]) and its kinematics and
//! dynamics at one state ([`inspect`]), which the faces report.
//!
//! The engines' vocabulary that the layers above need (a job, a backend and what it says of
//! itself, the index of a map) is re-exported here, so that the analyses and the faces reach
//! the engines only through runs.

pub mod arm;
pub mod check;
pub mod dual;
pub mod eval;
pub mod explore;
pub mod gradient;
pub mod inspect;
pub mod map;
pub mod pair;
pub mod plan;
pub mod select;
pub mod verify;

pub use crate::engine::{Backend, BackendInfo, Job, JobBuilder};
pub use crate::indices::{Kind, Quantity};
pub use crate::values::Precision;
