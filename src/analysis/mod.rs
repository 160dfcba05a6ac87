//! The analyses built on runs: the paper's figures ([`paper`]), every link of any arm
//! ([`atlas`]), hand paths ([`track`]), the dynamics ([`simulate`]) and the backends' throughput
//! ([`mod@bench`]); what the analyses that write a report folder share ([`report`]).

pub mod atlas;
pub mod bench;
pub mod paper;
pub mod report;
pub mod simulate;
pub mod track;
