//! Opening the GPU backend.

use drmap::engine::gpu::{GpuBackend, GpuContext, GpuSelect};
use drmap::engine::{Backend, Precision};

/// The GPU backend on the adapter whose name contains `adapter` (the preferred one if None;
/// `WGPU_ADAPTER_NAME` and `WGPU_BACKEND` narrow the choice too).
pub fn open(adapter: Option<&str>, precision: Precision) -> anyhow::Result<Box<dyn Backend>> {
    let select = GpuSelect {
        name: adapter.map(str::to_string),
        shader_f64: precision == Precision::F64,
        ..GpuSelect::default()
    };
    let ctx = GpuContext::new(&select)?;
    Ok(Box::new(GpuBackend::new(&ctx, precision)?))
}
