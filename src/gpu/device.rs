//! The headless GPU: adapter choice (respecting `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`),
//! device and queue, and turning wgpu's errors and device loss into [`Error`]s.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::error::{Error, Result};

/// How long one wait on the device may take before it is reported as a fault.
pub const DEFAULT_WAIT_BOUND: Duration = Duration::from_secs(120);

/// A device ready for compute, with what is known about its adapter.
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    pub(crate) info: wgpu::AdapterInfo,
    pub(crate) limits: wgpu::Limits,
    /// Storage buffers can be mapped directly (unified memory): no staging copy.
    pub(crate) mappable_storage: bool,
    /// Errors not caught by a scope, and the reason the device was lost, as they arrive.
    faults: Arc<Mutex<Vec<String>>>,
    pub(crate) wait_bound: Duration,
    pub(crate) max_chunk_bytes: Option<u64>,
    pub(crate) shape: super::eval::Shape,
    pub(crate) kernels: super::eval::Kernels,
}

/// The instance for the backends `WGPU_BACKEND` names (Vulkan, Metal and DX12 by default).
fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    wgpu::Instance::new(desc)
}

/// Hardware GPUs first, then virtual and software ones.
fn rank(info: &wgpu::AdapterInfo) -> u8 {
    match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

/// Every adapter the instance finds, best first, and the index of the one [`Gpu::new`]
/// would choose (filtered by `WGPU_ADAPTER_NAME`, a case-insensitive substring).
pub fn adapters() -> (Vec<wgpu::AdapterInfo>, Option<usize>) {
    let mut found: Vec<wgpu::AdapterInfo> =
        pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
            .iter()
            .map(wgpu::Adapter::get_info)
            .collect();
    found.sort_by_key(rank);
    let wanted = std::env::var("WGPU_ADAPTER_NAME")
        .ok()
        .map(|n| n.to_lowercase());
    let chosen = found.iter().position(|a| {
        wanted
            .as_ref()
            .is_none_or(|w| a.name.to_lowercase().contains(w))
    });
    (found, chosen)
}

/// One line per fault, whatever wgpu's message looks like.
pub(crate) fn one_line(message: impl std::fmt::Display) -> String {
    message
        .to_string()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

impl Gpu {
    /// Opens the best adapter (see [`adapters`]) with its full limits.
    pub fn new() -> Result<Self> {
        let instance = instance();
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        adapters.sort_by_key(|a| rank(&a.get_info()));
        let wanted = std::env::var("WGPU_ADAPTER_NAME").ok();
        let adapter = adapters
            .into_iter()
            .find(|a| {
                wanted
                    .as_ref()
                    .is_none_or(|w| a.get_info().name.to_lowercase().contains(&w.to_lowercase()))
            })
            .ok_or_else(|| {
                Error::NoAdapter(match &wanted {
                    Some(w) => format!(" matching WGPU_ADAPTER_NAME={w:?}"),
                    None => String::new(),
                })
            })?;
        let info = adapter.get_info();
        let unified = matches!(
            info.device_type,
            wgpu::DeviceType::Cpu | wgpu::DeviceType::IntegratedGpu
        );
        let mappable_storage = unified
            && adapter
                .features()
                .contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hermite"),
            required_features: if mappable_storage {
                wgpu::Features::MAPPABLE_PRIMARY_BUFFERS
            } else {
                wgpu::Features::empty()
            },
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| {
            Error::Gpu(format!(
                "{}: cannot open the device: {}",
                info.name,
                one_line(e)
            ))
        })?;
        let faults: Arc<Mutex<Vec<String>>> = Arc::default();
        let sink = Arc::clone(&faults);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(one_line(e));
        }));
        let sink = Arc::clone(&faults);
        device.set_device_lost_callback(move |reason, message| {
            if reason != wgpu::DeviceLostReason::Destroyed {
                let m = format!("device lost ({reason:?}): {}", one_line(message));
                sink.lock().unwrap_or_else(|p| p.into_inner()).push(m);
            }
        });
        let kernels = super::eval::Kernels::new(&device)?;
        let shape = super::eval::Shape::for_adapter(&info);
        Ok(Gpu {
            device,
            queue,
            info,
            limits,
            mappable_storage,
            faults,
            wait_bound: DEFAULT_WAIT_BOUND,
            max_chunk_bytes: None,
            shape,
            kernels,
        })
    }

    /// The adapter in use.
    pub fn info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The device's limits.
    pub fn limits(&self) -> &wgpu::Limits {
        &self.limits
    }

    /// A one-line description: name, backend, device type, kernel shape.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?}, {:?} kernel)",
            self.info.name, self.info.backend, self.info.device_type, self.shape
        )
    }

    /// Sets how long one wait on the device may take before it becomes [`Error::Gpu`].
    pub fn set_wait_bound(&mut self, bound: Duration) {
        self.wait_bound = bound;
    }

    /// Runs `f` inside validation and out-of-memory error scopes; any error they catch,
    /// or any uncaptured fault or device loss reported meanwhile, becomes [`Error::Gpu`].
    pub(crate) fn scoped<T>(&self, what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = f();
        let errors = [
            pollster::block_on(validation.pop()),
            pollster::block_on(oom.pop()),
        ];
        if let Some(e) = errors.into_iter().flatten().next() {
            return Err(Error::Gpu(format!("{what}: {}", one_line(e))));
        }
        self.check_faults()?;
        result
    }

    /// Reports faults that arrived outside any scope (device loss among them).
    pub(crate) fn check_faults(&self) -> Result<()> {
        let faults = self.faults.lock().unwrap_or_else(|p| p.into_inner());
        match faults.first() {
            Some(f) => Err(Error::Gpu(f.clone())),
            None => Ok(()),
        }
    }

    /// Waits, within the bound, for `submission` to finish and its callbacks to run.
    pub(crate) fn wait(&self, submission: wgpu::SubmissionIndex) -> Result<()> {
        let r = self.device.poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: Some(self.wait_bound),
        });
        self.check_faults()?;
        match r {
            Ok(_) => Ok(()),
            Err(wgpu::PollError::Timeout) => Err(Error::Gpu(format!(
                "the device did not finish within {:?}",
                self.wait_bound
            ))),
            Err(e) => Err(Error::Gpu(one_line(e))),
        }
    }
}

impl Gpu {
    /// Test seam: submits a command that wgpu's validation rejects (a copy past the end of
    /// a buffer), so that tests can see a validation error come back as [`Error::Gpu`].
    #[doc(hidden)]
    pub fn inject_validation_error(&self) -> Result<()> {
        self.scoped("injected fault", || {
            let buffer = |usage| {
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("fault"),
                    size: 16,
                    usage,
                    mapped_at_creation: false,
                })
            };
            let (src, dst) = (
                buffer(wgpu::BufferUsages::COPY_SRC),
                buffer(wgpu::BufferUsages::COPY_DST),
            );
            let mut encoder = self.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&src, 0, &dst, 0, 64);
            self.queue.submit([encoder.finish()]);
            Ok(())
        })
    }
}
