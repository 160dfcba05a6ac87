//! Device set-up, kept apart from the work: which adapter ([`GpuSelect`]), its device and queue
//! ([`GpuContext`], shared by every shader that runs on it), the device's error log and scopes,
//! and a probe of its copy bandwidth ([`GpuContext::bandwidth`]).

use crate::error::{Error, Result};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Instant;

/// Which adapter to use. Fields left `None` fall back to the environment variables
/// `WGPU_ADAPTER_NAME` and `WGPU_BACKEND` (`vulkan`, `metal`, `dx12`, `gl`, comma-separated).
#[derive(Debug, Clone)]
pub struct GpuSelect {
    /// A case-insensitive substring of the adapter's name (`llvmpipe`, `nvidia`, …).
    pub name: Option<String>,
    /// The graphics APIs to look on.
    pub backend: Option<wgpu::Backends>,
    /// Request `SHADER_F64` where the adapter has it (default true).
    pub shader_f64: bool,
}

impl Default for GpuSelect {
    fn default() -> Self {
        GpuSelect {
            name: None,
            backend: None,
            shader_f64: true,
        }
    }
}

/// Errors the device reported outside error scopes (validation, out of memory, device loss).
pub(super) type ErrorLog = Arc<Mutex<Vec<String>>>;

pub(super) fn take_errors(log: &ErrorLog) -> Option<String> {
    let mut log = log.lock().unwrap_or_else(|e| e.into_inner());
    if log.is_empty() {
        None
    } else {
        Some(std::mem::take(&mut *log).join("; "))
    }
}

/// An adapter, its device and queue: what every [`GpuBackend`](super::GpuBackend) on it shares.
#[derive(Debug, Clone)]
pub struct GpuContext {
    /// The adapter chosen.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Name, API and kind of the adapter.
    pub info: wgpu::AdapterInfo,
    /// The device's limits (the adapter's own).
    pub limits: wgpu::Limits,
    pub(super) errors: ErrorLog,
}

/// Preference among adapters of the same request: real GPUs first, then the API.
fn preference(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    let api = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    (kind, api)
}

/// `llvmpipe (LLVM 15.0.6, 256 bits) (vulkan)`: an adapter's name and API.
fn adapter_name(a: &wgpu::Adapter) -> String {
    let info = a.get_info();
    format!("{} ({})", info.name, info.backend)
}

/// The adapter [`GpuContext::new`] takes: one that can run compute shaders, narrowed by the name
/// and API of `select` or the environment, real GPUs before software ones.
fn choose_adapter(select: &GpuSelect) -> Result<wgpu::Adapter> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if let Some(backends) = select.backend {
        desc.backends = backends;
    }
    let backends = desc.backends;
    let name = select
        .name
        .clone()
        .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
        .filter(|s| !s.is_empty());
    let instance = wgpu::Instance::new(desc);
    let adapters = pollster::block_on(instance.enumerate_adapters(backends));
    if adapters.is_empty() {
        return Err(Error::NoAdapter(format!(
            "none found on {backends:?}; install a GPU driver (mesa-vulkan-drivers gives the \
             software Vulkan GPU lavapipe) or use --backend cpu"
        )));
    }
    let available: Vec<String> = adapters.iter().map(adapter_name).collect();
    let mut candidates: Vec<wgpu::Adapter> = adapters
        .into_iter()
        .filter(|a| {
            a.get_downlevel_capabilities()
                .flags
                .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
        })
        .filter(|a| match &name {
            Some(want) => a
                .get_info()
                .name
                .to_lowercase()
                .contains(&want.to_lowercase()),
            None => true,
        })
        .collect();
    candidates.sort_by_key(|a| preference(&a.get_info()));
    let Some(adapter) = candidates.into_iter().next() else {
        let wanted = match name {
            Some(n) => format!("none with compute shaders is named like '{n}'"),
            None => "none can run compute shaders".into(),
        };
        return Err(Error::NoAdapter(format!(
            "{wanted}; found: {}",
            available.join(", ")
        )));
    };
    Ok(adapter)
}

impl GpuContext {
    /// Chooses an adapter that can run compute shaders (a name or API in `select` or the
    /// environment narrows the choice; otherwise discrete before integrated before software)
    /// and creates its device with the adapter's own limits, `SHADER_F64` where present and
    /// asked for, and on a software adapter `MAPPABLE_PRIMARY_BUFFERS` where present (its
    /// results are then read where the shader wrote them).
    pub fn new(select: &GpuSelect) -> Result<GpuContext> {
        // A software adapter (lavapipe) runs shaders in threads it starts here, and a thread
        // starts with its creator's floating-point environment: with subnormals flushed, as the
        // CPU twin runs and as WGSL lets a GPU run (unflushed, lavapipe's f32 ran at half its
        // f64 speed on pose tasks). The mode of this thread is restored on return.
        let _flush = crate::engine::cpu::subnormal::FlushSubnormals::on_this_thread();
        let adapter = choose_adapter(select)?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let mut features = wgpu::Features::empty();
        if select.shader_f64 && adapter.features().contains(wgpu::Features::SHADER_F64) {
            features |= wgpu::Features::SHADER_F64;
        }
        // The kernel's own time, from the device's clock, where it has one.
        if adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        // A software adapter's buffers are host memory: its results are read where the shader
        // wrote them, without a copy to a staging buffer (GpuBackend::run_typed).
        let mappable = wgpu::Features::MAPPABLE_PRIMARY_BUFFERS;
        if info.device_type == wgpu::DeviceType::Cpu && adapter.features().contains(mappable) {
            features |= mappable;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("drmap"),
            required_features: features,
            required_limits: limits.clone(),
            memory_hints: wgpu::MemoryHints::Performance,
            ..Default::default()
        }))
        .map_err(|e| Error::Device(format!("{}: {e}", adapter_name(&adapter))))?;
        let errors: ErrorLog = Arc::default();
        let log = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            log.lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(e.to_string());
        }));
        let log = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            if reason != wgpu::DeviceLostReason::Destroyed {
                log.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push(format!("device lost ({reason:?}): {message}"));
            }
        });
        Ok(GpuContext {
            adapter,
            device,
            queue,
            info,
            limits,
            errors,
        })
    }

    /// `llvmpipe (LLVM 15.0.6, 256 bits) (vulkan)`.
    pub fn describe(&self) -> String {
        format!("{} ({})", self.info.name, self.info.backend)
    }

    /// Whether f64 shaders run on this device.
    pub fn has_f64(&self) -> bool {
        self.device.features().contains(wgpu::Features::SHADER_F64)
    }
}

/// The copy bandwidths of a GPU, bytes per second: the limit a map's readback runs against.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Bandwidth {
    /// Buffer to buffer on the device.
    pub device_copy: f64,
    /// Device to a mapped host buffer, mapping included.
    pub readback: f64,
}

impl GpuContext {
    /// Measures [`Bandwidth`] with buffers of `bytes` (best of three of each copy).
    pub fn bandwidth(&self, bytes: u64) -> Result<Bandwidth> {
        let bytes = bytes.min(self.limits.max_buffer_size) & !3;
        let buffer = |usage, label| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage,
                mapped_at_creation: false,
            })
        };
        let src = buffer(
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            "src",
        );
        let dst = buffer(
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            "dst",
        );
        let host = buffer(
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            "host",
        );
        let copy = |to: &wgpu::Buffer| -> Result<f64> {
            let started = Instant::now();
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("copy"),
                });
            encoder.copy_buffer_to_buffer(&src, 0, to, 0, bytes);
            let index = self.queue.submit([encoder.finish()]);
            self.device
                .poll(wgpu::PollType::Wait {
                    submission_index: Some(index),
                    timeout: None,
                })
                .map_err(|e| Error::Device(format!("measuring bandwidth: {e}")))?;
            if std::ptr::eq(to, &host) {
                let (tx, rx) = mpsc::channel();
                host.map_async(wgpu::MapMode::Read, .., move |r| {
                    let _ = tx.send(r);
                });
                self.device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .map_err(|e| Error::Device(format!("measuring bandwidth: {e}")))?;
                rx.recv()
                    .map_err(|_| Error::Device("the buffer was never mapped".into()))?
                    .map_err(|e| Error::Device(format!("mapping: {e}")))?;
                {
                    let view = host
                        .get_mapped_range(..)
                        .map_err(|e| Error::Device(format!("reading: {e}")))?;
                    std::hint::black_box(view[view.len() - 1]);
                }
                host.unmap();
            }
            Ok(started.elapsed().as_secs_f64())
        };
        let best = |to: &wgpu::Buffer| -> Result<f64> {
            let mut t = f64::INFINITY;
            for _ in 0..3 {
                t = t.min(copy(to)?);
            }
            Ok(bytes as f64 / t)
        };
        Ok(Bandwidth {
            device_copy: best(&dst)?,
            readback: best(&host)?,
        })
    }
}

/// Runs `f` inside validation and out-of-memory error scopes; the first error becomes
/// [`Error::Device`], prefixed with `what`.
pub(super) fn scoped<R>(device: &wgpu::Device, what: &str, f: impl FnOnce() -> R) -> Result<R> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let r = f();
    let invalid = pollster::block_on(validation.pop());
    let out_of_memory = pollster::block_on(oom.pop());
    match invalid.or(out_of_memory) {
        Some(e) => Err(Error::Device(format!("{what}: {e}"))),
        None => Ok(r),
    }
}
