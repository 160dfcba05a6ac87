//! A job end to end: the arm, slice and backend chosen from a spec ([`select`]), maps in memory
//! and on disk ([`map`]), exact values at configurations ([`eval`]) and the accuracy check
//! against the reference ([`check`]); a map in memory from its spec ([`plan`]) and an arm's link
//! points ([`arm`]), which the faces report.

pub mod arm;
pub mod check;
pub mod eval;
pub mod inspect;
pub mod map;
pub mod plan;
pub mod select;
