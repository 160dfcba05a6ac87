//! Opening the GPU backend.

use drmap::engine::gpu::{GpuBackend, GpuContext, GpuSelect};
use drmap::engine::{Backend, Precision};

/// The adapter whose name contains `adapter` (the preferred one if None; `WGPU_ADAPTER_NAME`
/// and `WGPU_BACKEND` narrow the choice too), with SHADER_F64 when f64 is asked for.
fn context(adapter: Option<&str>, precision: Precision) -> drmap::Result<GpuContext> {
    GpuContext::new(&GpuSelect {
        name: adapter.map(str::to_string),
        shader_f64: precision == Precision::F64,
        ..GpuSelect::default()
    })
}

/// The GPU backend (`--backend gpu`): any adapter, software ones included.
pub fn open(adapter: Option<&str>, precision: Precision) -> anyhow::Result<Box<dyn Backend>> {
    let ctx = context(adapter, precision)?;
    Ok(Box::new(GpuBackend::new(&ctx, precision)?))
}

/// The GPU backend for `--backend auto`: a software adapter (lavapipe, llvmpipe, WARP — a CPU
/// posing as a GPU) is refused unless named with `--adapter`: on the same cores the CPU fast path
/// is at least as fast and compiles nothing first.
pub fn open_hardware(
    adapter: Option<&str>,
    precision: Precision,
) -> anyhow::Result<Box<dyn Backend>> {
    let ctx = context(adapter, precision)?;
    if adapter.is_none() && ctx.info.device_type == wgpu::DeviceType::Cpu {
        anyhow::bail!(
            "only a software adapter, {}, which runs on the CPU's cores like the CPU fast path; --backend gpu uses it",
            ctx.info.name
        );
    }
    Ok(Box::new(GpuBackend::new(&ctx, precision)?))
}
