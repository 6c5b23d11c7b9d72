//! The GPU path. Its files form a chain, each using only those before it:
//!
//! 1. `device.rs`: adapter choice, the device, faults, the bounded waits and the one
//!    bounded readback; no kernels.
//! 2. `pipelines.rs`: the per-dim prelude and `shaders/shared/store.wgsl` before
//!    `shaders/eval.wgsl`, `at.wgsl` and `place.wgsl`, the pipeline cache, the
//!    bind-group-layout entry builder.
//! 3. `buffers.rs`: growable buffers, the slot pool, the two [`Transfer`] paths.
//! 4. `scan.rs`: the prefix sum (`shaders/shared/scan.wgsl`), for the placement within a
//!    tolerance and the tile rasteriser alike.
//! 5. `stream.rs`: chunks in flight (per segment, or at parameters), device-resident
//!    results, kernel timing.
//! 6. `place.rs`: sampling within a tolerance on the device (count, scan, place, in
//!    windows).
//! 7. this file: [`Gpu`], [`GpuOptions`]; [`Gpu`] chooses between the stream of step 5 and
//!    the placement of step 6. A `Gpu` is made with its options and keeps them;
//!    [`Gpu::share`] gives the same device with others.
//! 8. [`render`]: strokes drawn from samples on the device.
//!
//! Beside the chain, with no GPU: `layout.rs` holds the Pod twins of the kernels' data and
//! the packing of control data into tables; `plan.rs` cuts a batch into chunks;
//! `twin.rs` (tests only) runs the kernel's indexing on the CPU.

mod buffers;
mod device;
pub(crate) mod layout;
pub(crate) mod pipelines;
mod place;
mod plan;
pub mod render;
mod scan;
mod stream;
#[cfg(test)]
mod twin;

use std::sync::{Arc, OnceLock};
use std::time::Duration;

pub use buffers::Transfer;
pub use device::{AdapterChoice, DEFAULT_WAIT_BOUND, Found, RANKING, is_hardware};
pub use pipelines::{Kernel, Shape};
pub use stream::{CPU_ADAPTER_MAX_SAMPLES, KernelTime, Resident, Timings};

use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::samples::{Collect, Samples, Sink};
use crate::sampling::{Derivatives, Sampling};
use buffers::SlotPool;
use device::Device;
use pipelines::Pipelines;
use place::Placer;
use scan::Scan;
use stream::{Context, Settings};

/// How [`Gpu::with_options`] opens and uses a device: [`GpuOptions::DEFAULT`], changed by
/// the `with_*` methods, which refuse what cannot work on any device (the memory path is
/// checked against the device when the [`Gpu`] is made). The library reads no environment
/// variable; [`GpuOptions::from_env`] is the one documented place that does, for the
/// `hermite` command.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct GpuOptions {
    adapter: AdapterChoice,
    shape: Option<Shape>,
    transfer: Option<Transfer>,
    max_chunk_bytes: Option<u64>,
    wait_bound: Duration,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions::DEFAULT
    }
}

impl GpuOptions {
    /// The best adapter ([`AdapterChoice::DEFAULT`]), the shape and memory path it suits,
    /// chunks as large as its limits allow, waits bounded by [`DEFAULT_WAIT_BOUND`].
    pub const DEFAULT: GpuOptions = GpuOptions {
        adapter: AdapterChoice::DEFAULT,
        shape: None,
        transfer: None,
        max_chunk_bytes: None,
        wait_bound: DEFAULT_WAIT_BOUND,
    };

    /// These options opening the adapter `adapter` chooses.
    pub fn with_adapter(self, adapter: AdapterChoice) -> Self {
        GpuOptions { adapter, ..self }
    }

    /// These options with the kernel shape `shape` (default: [`Shape::for_adapter`]).
    pub fn with_shape(self, shape: Shape) -> Self {
        GpuOptions {
            shape: Some(shape),
            ..self
        }
    }

    /// These options with the memory path `transfer`: [`Transfer::Staging`] works on every
    /// device (and is what discrete GPUs use); [`Transfer::Mapped`] (the default where the
    /// device allows it) needs a device that maps storage buffers, and making the [`Gpu`]
    /// fails on one that does not.
    pub fn with_transfer(self, transfer: Transfer) -> Self {
        GpuOptions {
            transfer: Some(transfer),
            ..self
        }
    }

    /// These options with one output binding (and so the chunk size) capped at `bytes`
    /// below the device's limit, to exercise chunking with small batches or to measure
    /// other chunk sizes (`hermite bench --chunk-mib`); refuses 0.
    pub fn with_max_chunk_bytes(self, bytes: u64) -> Result<Self> {
        if bytes == 0 {
            return Err(Error::Invalid(
                "a GPU chunk of 0 bytes: expected at least one byte".into(),
            ));
        }
        Ok(GpuOptions {
            max_chunk_bytes: Some(bytes),
            ..self
        })
    }

    /// These options with each wait on the device bounded by `bound`, past which the wait
    /// becomes [`Error::Gpu`]; refuses a bound of zero.
    pub fn with_wait_bound(self, bound: Duration) -> Result<Self> {
        if bound.is_zero() {
            return Err(Error::Invalid(
                "a GPU wait bound of zero: expected a positive duration".into(),
            ));
        }
        Ok(GpuOptions {
            wait_bound: bound,
            ..self
        })
    }

    /// The adapter these options open.
    pub fn adapter(&self) -> &AdapterChoice {
        &self.adapter
    }

    /// The options the environment asks for: `WGPU_BACKEND` (e.g. `vulkan`),
    /// `WGPU_ADAPTER_NAME` (a case-insensitive substring of the adapter's name),
    /// `HERMITE_KERNEL` (`tiles` or `lanes`) and `HERMITE_TRANSFER` (`mapped` or
    /// `staging`). Unknown values of the last two are errors.
    pub fn from_env() -> Result<Self> {
        let var = |name| std::env::var(name).ok().filter(|v| !v.is_empty());
        let shape = var("HERMITE_KERNEL")
            .map(|v| {
                Shape::from_name(&v).ok_or_else(|| {
                    Error::Invalid(format!("HERMITE_KERNEL={v:?}: expected tiles or lanes"))
                })
            })
            .transpose()?;
        let transfer = var("HERMITE_TRANSFER")
            .map(|v| {
                Transfer::from_name(&v).ok_or_else(|| {
                    Error::Invalid(format!(
                        "HERMITE_TRANSFER={v:?}: expected mapped or staging"
                    ))
                })
            })
            .transpose()?;
        Ok(GpuOptions {
            adapter: AdapterChoice {
                backends: wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY),
                name: var("WGPU_ADAPTER_NAME"),
                hardware_only: false,
            },
            shape,
            transfer,
            ..GpuOptions::DEFAULT
        })
    }
}

/// A device ready to evaluate splines: opened by this crate ([`Gpu::new`],
/// [`Gpu::with_options`]) or the caller's own ([`Gpu::from_device`]). Pipelines and buffers
/// are made on first use and kept; a `Gpu` may be shared between threads.
pub struct Gpu {
    device: Device,
    /// The adapter choice it was opened by ([`AdapterChoice::DEFAULT`] for a caller's
    /// device), for [`Gpu::options`].
    adapter: AdapterChoice,
    pipelines: Arc<Pipelines>,
    pool: SlotPool,
    /// The prefix sum of the placement within a tolerance, made on first use.
    scan: OnceLock<Scan>,
    settings: Settings,
}

impl Gpu {
    /// Opens the best adapter (hardware first, then software) with default options.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new() -> Result<Self> {
        Gpu::with_options(&GpuOptions::DEFAULT)
    }

    /// Opens the adapter `options` choose, used as they say: [`Gpu::open`], blocking.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn with_options(options: &GpuOptions) -> Result<Self> {
        device::block_on(Gpu::open(options))
    }

    /// The async face: opens the adapter `options` choose (in a browser, the one
    /// `navigator.gpu.requestAdapter()` gives), used as they say.
    pub async fn open(options: &GpuOptions) -> Result<Self> {
        Gpu::build(Device::open(&options.adapter).await?, options, None)
    }

    /// Opens every adapter `options` accept, best first: each with its `Gpu`, or why it
    /// could not be opened.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn open_each(options: &GpuOptions) -> Vec<(wgpu::AdapterInfo, Result<Self>)> {
        Device::open_each(&options.adapter)
            .into_iter()
            .map(|(info, device)| (info, device.and_then(|d| Gpu::build(d, options, None))))
            .collect()
    }

    /// Evaluates on a device and queue the caller already owns (a renderer's, say), used
    /// as `options` say (their adapter choice aside). Its limits and features are used as
    /// they are; its error handlers are left alone.
    pub fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        options: &GpuOptions,
    ) -> Result<Self> {
        Gpu::build(Device::from_wgpu(device, queue), options, None)
    }

    /// Another `Gpu` on this one's device, used as `options` say (their adapter choice
    /// aside), sharing its pipelines: [`Gpu::options`] changed by a `with_*` method gives
    /// this device with another kernel shape, memory path, chunk cap or wait bound.
    pub fn share(&self, options: &GpuOptions) -> Result<Self> {
        let gpu = Gpu::build(self.device.clone(), options, Some(&self.pipelines))?;
        Ok(Gpu {
            adapter: self.adapter.clone(),
            ..gpu
        })
    }

    /// The options this `Gpu` was made with, its kernel shape and memory path as chosen.
    pub fn options(&self) -> GpuOptions {
        GpuOptions {
            adapter: self.adapter.clone(),
            shape: Some(self.settings.shape),
            transfer: Some(self.settings.transfer),
            max_chunk_bytes: self.settings.max_chunk_bytes,
            wait_bound: self.device.wait_bound,
        }
    }

    fn build(
        mut device: Device,
        options: &GpuOptions,
        pipelines: Option<&Arc<Pipelines>>,
    ) -> Result<Self> {
        let transfer = match options.transfer {
            Some(Transfer::Mapped) if !device.mappable_storage => {
                return Err(Error::Invalid(format!(
                    "{} cannot map storage buffers (MAPPABLE_PRIMARY_BUFFERS on a device \
                     sharing host memory); use the staging transfer",
                    device.info.name
                )));
            }
            Some(t) => t,
            None if device.mappable_storage => Transfer::Mapped,
            None => Transfer::Staging,
        };
        let pipelines = match pipelines {
            Some(p) => Arc::clone(p),
            None => Arc::new(Pipelines::new(&device)?),
        };
        device.wait_bound = options.wait_bound;
        Ok(Gpu {
            settings: Settings {
                shape: options.shape.unwrap_or(Shape::for_adapter(&device.info)),
                transfer,
                max_chunk_bytes: options.max_chunk_bytes,
            },
            device,
            adapter: options.adapter.clone(),
            pipelines,
            pool: SlotPool::default(),
            scan: OnceLock::new(),
        })
    }

    fn context(&self) -> Context<'_> {
        Context {
            device: &self.device,
            pipelines: &self.pipelines,
            pool: &self.pool,
            settings: self.settings,
        }
    }

    /// The placement within a tolerance on the device.
    fn placer(&self) -> Result<Placer<'_>> {
        let scan = match self.scan.get() {
            Some(scan) => scan,
            None => {
                let d = &self.device;
                let scan = d.scoped("creating the prefix sum", || Ok(Scan::new(&d.device)))?;
                self.scan.get_or_init(|| scan)
            }
        };
        Ok(Placer {
            device: &self.device,
            pipelines: &self.pipelines,
            scan,
            max_chunk_bytes: self.settings.max_chunk_bytes,
        })
    }

    /// Samples every spline of `curves` into memory.
    pub fn evaluate(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
    ) -> Result<Samples> {
        let mut out = Collect::default();
        self.stream(curves, sampling, derivatives, &mut out)?;
        Ok(out.into_samples())
    }

    /// The async face of [`Gpu::evaluate`]: samples every spline of `curves` into buffers
    /// on the device ([`Gpu::evaluate_resident`]) and reads them back, the mappings
    /// awaited. What a browser calls; natively it gives what [`Gpu::evaluate`] gives.
    pub async fn evaluate_async(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
    ) -> Result<Samples> {
        let resident = self.evaluate_resident(curves, sampling, derivatives)?;
        resident.read(self).await
    }

    /// Awaits everything submitted to the device so far and reports the errors it raised:
    /// in a browser, where a synchronous call (evaluating into resident buffers, drawing)
    /// only submits, the end of that work.
    pub async fn done(&self) -> Result<()> {
        self.device.done().await
    }

    /// Samples every spline of `curves`, telling `sink` the layout and then handing it each
    /// chunk's results in order, so that memory stays bounded by the chunk size whatever
    /// the total. Returns where the time went. Natively only: a browser reads back through
    /// [`Gpu::evaluate_async`].
    pub fn stream(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
        sink: &mut (impl Sink + ?Sized),
    ) -> Result<Timings> {
        if cfg!(target_arch = "wasm32") {
            return Err(Error::gpu(
                "a blocking evaluation cannot run in a browser: use Gpu::evaluate_async",
            ));
        }
        // Within a tolerance the samples are placed on the device; the other rules, and
        // resident buffers within a tolerance, stream chunks of known size.
        match sampling {
            Sampling::Tolerance(t) => self.placer()?.stream(curves, *t, derivatives, sink),
            _ => self.context().stream(curves, sampling, derivatives, sink),
        }
    }

    /// Samples every spline of `curves` into buffers that stay on this device, usable as
    /// storage and as vertex input by the caller's own passes (a renderer's): no readback.
    /// Per-segment sampling and given parameters alike; batches past the device's limits
    /// are evaluated chunk by chunk into the one set of buffers (at most the device's
    /// `max_buffer_size` each).
    pub fn evaluate_resident(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
    ) -> Result<Resident> {
        self.context().resident(curves, sampling, derivatives)
    }

    /// Evaluates `curves` again into buffers that an earlier [`Gpu::evaluate_resident`]
    /// made, frame after frame, with no new allocation: the curves may have moved, but
    /// must give the same layout (the same sampling and samples per spline; sampling by
    /// tolerance gives the same layout only where every segment keeps its count).
    pub fn evaluate_resident_into(&self, curves: &Curves, out: &Resident) -> Result<()> {
        self.context().resident_into(curves, out)
    }

    /// For benchmarks: the time of `kernel`'s dispatches alone (positions only, on control
    /// data already uploaded), summed over the chunks, on the host's clock and, where the
    /// device offers `TIMESTAMP_QUERY`, on the device's.
    pub fn time_kernel(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        kernel: Kernel,
    ) -> Result<KernelTime> {
        self.context().time_kernel(curves, sampling, kernel)
    }

    /// The adapter in use.
    pub fn info(&self) -> &wgpu::AdapterInfo {
        &self.device.info
    }

    /// The device's limits.
    pub fn limits(&self) -> &wgpu::Limits {
        &self.device.limits
    }

    /// The device's features.
    pub fn features(&self) -> wgpu::Features {
        self.device.device.features()
    }

    /// Whether [`Gpu::time_kernel`] reads the device's clock (`TIMESTAMP_QUERY`).
    pub fn timestamps(&self) -> bool {
        self.device.timestamps
    }

    /// The wgpu device (to share with a renderer).
    pub fn device(&self) -> &wgpu::Device {
        &self.device.device
    }

    /// The wgpu queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.device.queue
    }

    /// A one-line description: name, backend, device type, kernel shape, memory path.
    pub fn describe(&self) -> String {
        let i = &self.device.info;
        format!(
            "{} ({:?}, {:?}, {:?} kernel, {:?} transfer)",
            i.name, i.backend, i.device_type, self.settings.shape, self.settings.transfer
        )
    }

    /// The kernel shape in use.
    pub fn shape(&self) -> Shape {
        self.settings.shape
    }

    /// The memory path in use.
    pub fn transfer(&self) -> Transfer {
        self.settings.transfer
    }

    /// Test seam: submits a command that wgpu's validation rejects (a copy past the end of
    /// a buffer), so that tests can see a validation error come back as [`Error::Gpu`].
    #[doc(hidden)]
    pub fn inject_validation_error(&self) -> Result<()> {
        let d = &self.device;
        d.scoped("injected fault", || {
            let buffer = |usage| {
                d.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("fault"),
                    size: 16,
                    usage,
                    mapped_at_creation: false,
                })
            };
            let src = buffer(wgpu::BufferUsages::COPY_SRC);
            let dst = buffer(wgpu::BufferUsages::COPY_DST);
            let mut encoder = d.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&src, 0, &dst, 0, 64);
            d.queue.submit([encoder.finish()]);
            Ok(())
        })
    }
}
