//! The analyses built on runs: the paper's figures ([`paper`]), every link of any arm
//! ([`atlas`]), hand paths ([`track`]), the dynamics ([`simulate`]) and the backends' throughput
//! ([`bench`]); what the drawing analyses share ([`figures`]).

pub mod atlas;
pub mod bench;
pub mod figures;
pub mod paper;
pub mod simulate;
pub mod track;
