//! Opening the GPU backend.

use drmap::engine::{Backend, Precision};

/// The GPU backend on the adapter whose name contains `adapter` (any, if None).
pub fn open(adapter: Option<&str>, precision: Precision) -> anyhow::Result<Box<dyn Backend>> {
    let _ = (adapter, precision);
    anyhow::bail!("the GPU backend is not built yet")
}
