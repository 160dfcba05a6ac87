//! The analyses built on runs: the paper's figures ([`paper`]), every link of any arm
//! ([`atlas`]), hand paths ([`track`]), the dynamics ([`simulate`]) and the backends' throughput
//! ([`bench`]).

pub mod atlas;
pub mod bench;
pub mod paper;
pub mod simulate;
pub mod track;
