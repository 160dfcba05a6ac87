//! `drmap check` end to end: a backend's maps of a job and the reference's, computed in memory
//! and compared by the accuracy contract of [`super::check`] (docs/accuracy.md).

use super::check::{Comparison, compare};
use crate::engine::reference::ReferenceBackend;
use crate::engine::{Backend, Job, collect};
use crate::error::Result;

/// Computes every map of `job` on `backend` and on the reference, and compares them map by map.
pub fn against_reference(backend: &mut dyn Backend, job: &Job) -> Result<Vec<Comparison>> {
    let precision = backend.info().precision;
    let got = collect(backend, job)?;
    let want = collect(&mut ReferenceBackend, job)?;
    Ok(compare(job, &want, &got, precision))
}
