//! The device: adapter choice, device and queue, wgpu's errors and device loss turned
//! into [`Error`]s, and bounded waits. It knows nothing of the kernels.

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll, Waker};
use std::time::Duration;

use crate::error::{Error, Result, one_line};

/// How long one wait on the device may take before it is reported as a fault.
pub const DEFAULT_WAIT_BOUND: Duration = Duration::from_secs(120);

/// Which adapter a [`super::Gpu`] opens: [`AdapterChoice::DEFAULT`], changed by the
/// `with_*` methods.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AdapterChoice {
    /// The backends to look on.
    pub backends: wgpu::Backends,
    /// Only adapters whose name contains this (case-insensitive).
    pub name: Option<String>,
    /// Only hardware GPUs (discrete, integrated or virtual): no software adapter such as
    /// lavapipe, which runs on the host's cores.
    pub hardware_only: bool,
}

impl Default for AdapterChoice {
    fn default() -> Self {
        AdapterChoice::DEFAULT
    }
}

impl AdapterChoice {
    /// The best adapter of the primary backends, hardware first, then software.
    pub const DEFAULT: AdapterChoice = AdapterChoice {
        backends: wgpu::Backends::PRIMARY,
        name: None,
        hardware_only: false,
    };

    /// This choice among `backends`' adapters.
    pub fn with_backends(self, backends: wgpu::Backends) -> Self {
        AdapterChoice { backends, ..self }
    }

    /// This choice among adapters whose name contains `name` (case-insensitive).
    pub fn with_name(self, name: impl Into<String>) -> Self {
        AdapterChoice {
            name: Some(name.into()),
            ..self
        }
    }

    /// This choice among hardware GPUs only (`true`), or software adapters too.
    pub fn with_hardware_only(self, hardware_only: bool) -> Self {
        AdapterChoice {
            hardware_only,
            ..self
        }
    }

    /// Whether `info` may be chosen.
    pub fn accepts(&self, info: &wgpu::AdapterInfo) -> bool {
        self.refuses(info).is_none()
    }

    /// Every adapter on the chosen backends, best first (hardware before software), and
    /// the index of the one `Device::open` takes, if any.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn list(&self) -> (Vec<wgpu::AdapterInfo>, Option<usize>) {
        let found = self.survey();
        let chosen = found.iter().position(|a| self.accepts(&a.info));
        (found.into_iter().map(|f| f.info).collect(), chosen)
    }

    /// Every adapter on the chosen backends, best first, with what it offers.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn survey(&self) -> Vec<Found> {
        block_on(self.adapters())
            .iter()
            .map(|a| Found {
                info: a.get_info(),
                features: a.features(),
                limits: a.limits(),
            })
            .collect()
    }

    /// Why `info` may not be chosen, if it may not (a phrase for reports).
    pub fn refuses(&self, info: &wgpu::AdapterInfo) -> Option<String> {
        if let Some(w) = &self.name
            && !info.name.to_lowercase().contains(&w.to_lowercase())
        {
            return Some(format!("its name does not contain WGPU_ADAPTER_NAME={w:?}"));
        }
        if self.hardware_only && !is_hardware(info) {
            return Some(format!(
                "it is a {:?} adapter, not a hardware GPU",
                info.device_type
            ));
        }
        None
    }

    /// Every adapter on the chosen backends, best first (in a browser, the one
    /// `requestAdapter()` gives).
    async fn adapters(&self) -> Vec<wgpu::Adapter> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = self.backends;
        let instance = wgpu::Instance::new(desc);
        let mut adapters = instance.enumerate_adapters(self.backends).await;
        adapters.sort_by_key(|a| rank(&a.get_info()));
        adapters
    }

    /// Why nothing was chosen, for [`Error::NoAdapter`].
    fn refusal(&self) -> String {
        let mut why = String::new();
        if let Some(w) = &self.name {
            why += &format!(" matching WGPU_ADAPTER_NAME={w:?}");
        }
        if self.hardware_only {
            why += " (hardware only)";
        }
        why
    }
}

/// An adapter as found: what it is, offers and allows.
#[derive(Debug, Clone)]
pub struct Found {
    /// Name, ids, type, driver, backend.
    pub info: wgpu::AdapterInfo,
    /// The features it offers (not only those a device asks for).
    pub features: wgpu::Features,
    /// Its best limits.
    pub limits: wgpu::Limits,
}

/// Whether an adapter is a hardware GPU rather than a software one on the host's cores.
pub fn is_hardware(info: &wgpu::AdapterInfo) -> bool {
    matches!(
        info.device_type,
        wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
    )
}

/// Whether storage buffers can be mapped to the host: `MAPPABLE_PRIMARY_BUFFERS` on a
/// device that shares the host's memory (a CPU adapter or an integrated GPU).
fn maps_storage(info: &wgpu::AdapterInfo, features: wgpu::Features) -> bool {
    let unified = matches!(
        info.device_type,
        wgpu::DeviceType::Cpu | wgpu::DeviceType::IntegratedGpu
    );
    unified && features.contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS)
}

/// How adapters are ranked, for reports.
pub const RANKING: &str = "discrete GPU, integrated GPU, virtual GPU, other, CPU (software)";

/// Hardware GPUs first, then virtual and software ones ([`RANKING`]).
fn rank(info: &wgpu::AdapterInfo) -> u8 {
    match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

/// A wgpu device and queue with what is known about them, and the faults reported so far
/// (a clone shares them).
#[derive(Clone)]
pub struct Device {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    pub(crate) info: wgpu::AdapterInfo,
    pub(crate) limits: wgpu::Limits,
    /// Storage buffers can be mapped for reading and writing (`MAPPABLE_PRIMARY_BUFFERS`
    /// is enabled on a device that shares memory with the host).
    pub(crate) mappable_storage: bool,
    /// Passes can write device timestamps (`TIMESTAMP_QUERY` is enabled).
    pub(crate) timestamps: bool,
    /// Errors not caught by a scope, and the reason the device was lost, as they arrive
    /// (only on devices this crate opened: a caller's device keeps its own handlers).
    faults: Arc<Mutex<Vec<String>>>,
    /// In a browser, the error scopes [`Device::scoped`] popped and [`Device::settle`]
    /// awaits (a scope's error can only be awaited there).
    #[cfg(target_arch = "wasm32")]
    pending: std::rc::Rc<std::cell::RefCell<Vec<(String, Pending)>>>,
    pub(crate) wait_bound: Duration,
}

/// A popped error scope's error, to be awaited.
#[cfg(target_arch = "wasm32")]
type Pending = Pin<Box<dyn Future<Output = Option<wgpu::Error>>>>;

/// Runs the async core to completion on this thread: the native blocking face.
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn block_on<F: Future>(future: F) -> F::Output {
    pollster::block_on(future)
}

/// A value a wgpu callback (`map_async`) hands over, awaited as a future: woken from
/// whichever thread's poll runs the callback natively, from the browser's event loop on
/// the web.
pub(crate) struct Signal<T>(Arc<Mutex<(Option<T>, Option<Waker>)>>);

impl<T> Signal<T> {
    pub(crate) fn new() -> Self {
        Signal(Arc::default())
    }

    /// The sending half, for the callback.
    pub(crate) fn sender(&self) -> impl FnOnce(T) + Send + 'static
    where
        T: Send + 'static,
    {
        let shared = Arc::clone(&self.0);
        move |value| {
            let waker = {
                let mut s = lock(&shared);
                s.0 = Some(value);
                s.1.take()
            };
            if let Some(w) = waker {
                w.wake();
            }
        }
    }
}

impl<T> Future for Signal<T> {
    type Output = T;
    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<T> {
        let mut s = lock(&self.0);
        match s.0.take() {
            Some(value) => Poll::Ready(value),
            None => {
                s.1 = Some(cx.waker().clone());
                Poll::Pending
            }
        }
    }
}

impl Device {
    /// Opens the best adapter `choice` accepts, with its full limits,
    /// `MAPPABLE_PRIMARY_BUFFERS` where the adapter shares memory with the host, and
    /// `TIMESTAMP_QUERY` where it offers it.
    pub async fn open(choice: &AdapterChoice) -> Result<Self> {
        let adapter = choice
            .adapters()
            .await
            .into_iter()
            .find(|a| choice.accepts(&a.get_info()))
            .ok_or_else(|| Error::NoAdapter(choice.refusal()))?;
        Device::open_adapter(&adapter).await
    }

    /// Opens every adapter `choice` accepts, best first: each with what [`Device::open`]
    /// would give, or why it could not be opened.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn open_each(choice: &AdapterChoice) -> Vec<(wgpu::AdapterInfo, Result<Self>)> {
        block_on(choice.adapters())
            .into_iter()
            .filter(|a| choice.accepts(&a.get_info()))
            .map(|a| (a.get_info(), block_on(Device::open_adapter(&a))))
            .collect()
    }

    async fn open_adapter(adapter: &wgpu::Adapter) -> Result<Self> {
        let info = adapter.get_info();
        let offered = adapter.features();
        let mut features = wgpu::Features::TIMESTAMP_QUERY & offered;
        if maps_storage(&info, offered) {
            features |= wgpu::Features::MAPPABLE_PRIMARY_BUFFERS;
        }
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("hermite"),
                required_features: features,
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(|e| Error::gpu_from(format!("{}: cannot open the device", info.name), e))?;
        let faults: Arc<Mutex<Vec<String>>> = Arc::default();
        let sink = Arc::clone(&faults);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            lock(&sink).push(one_line(e));
        }));
        let sink = Arc::clone(&faults);
        device.set_device_lost_callback(move |reason, message| {
            if reason != wgpu::DeviceLostReason::Destroyed {
                let m = format!("device lost ({reason:?}): {}", one_line(message));
                lock(&sink).push(m);
            }
        });
        Ok(Device::wrap(device, queue, faults))
    }

    /// A caller's device and queue, as they are: their limits and features are used, their
    /// error handlers left alone (faults inside this crate's calls are caught by error
    /// scopes).
    pub fn from_wgpu(device: wgpu::Device, queue: wgpu::Queue) -> Self {
        Device::wrap(device, queue, Arc::default())
    }

    fn wrap(device: wgpu::Device, queue: wgpu::Queue, faults: Arc<Mutex<Vec<String>>>) -> Self {
        let info = device.adapter_info();
        let mappable_storage = maps_storage(&info, device.features());
        Device {
            timestamps: device.features().contains(wgpu::Features::TIMESTAMP_QUERY),
            limits: device.limits(),
            device,
            queue,
            info,
            mappable_storage,
            faults,
            #[cfg(target_arch = "wasm32")]
            pending: Default::default(),
            wait_bound: DEFAULT_WAIT_BOUND,
        }
    }

    /// Runs `f` inside validation and out-of-memory error scopes; any error they catch,
    /// or any uncaptured fault or device loss reported meanwhile, becomes [`Error::Gpu`].
    /// In a browser the scopes' errors can only be awaited: they are kept for
    /// [`Device::settle`], which every async call awaits before its result.
    pub(crate) fn scoped<T>(&self, what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = f();
        let (validation, oom) = (validation.pop(), oom.pop());
        let first = async move { validation.await.or(oom.await) };
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(e) = block_on(first) {
            return Err(Error::gpu_from(what, e));
        }
        #[cfg(target_arch = "wasm32")]
        self.pending
            .borrow_mut()
            .push((what.to_owned(), Box::pin(first)));
        self.check_faults()?;
        result
    }

    /// Waits for the errors of every scope popped so far (natively they are known at once)
    /// and reports the first, or any fault.
    pub(crate) async fn settle(&self) -> Result<()> {
        #[cfg(target_arch = "wasm32")]
        {
            let pending = std::mem::take(&mut *self.pending.borrow_mut());
            for (what, error) in pending {
                if let Some(e) = error.await {
                    return Err(Error::gpu_from(what, e));
                }
            }
        }
        self.check_faults()
    }

    /// Awaits everything submitted so far and the errors it raised.
    pub(crate) async fn done(&self) -> Result<()> {
        let finished = Signal::new();
        let send = finished.sender();
        self.queue.on_submitted_work_done(move || send(()));
        wait(&self.device, None, self.wait_bound)?;
        finished.await;
        self.settle().await
    }

    /// Reports faults that arrived outside any scope (device loss among them).
    pub(crate) fn check_faults(&self) -> Result<()> {
        match lock(&self.faults).first() {
            Some(f) => Err(Error::gpu(f.clone())),
            None => Ok(()),
        }
    }

    /// Maps the first `bytes` of `buffer` (whose copies are submitted) for reading, waits
    /// for it within the bound, hands its bytes to `f` and unmaps; `what` names the buffer
    /// in errors. Faults reported meanwhile come first.
    pub(crate) async fn read_async<T>(
        &self,
        buffer: &wgpu::Buffer,
        bytes: u64,
        what: &str,
        f: impl FnOnce(&[u8]) -> T,
    ) -> Result<T> {
        let value = read_async(&self.device, self.wait_bound, buffer, bytes, what, f).await;
        self.settle().await?;
        value
    }

    /// [`Device::read_async`], blocking (see [`read`]).
    pub(crate) fn read<T>(
        &self,
        buffer: &wgpu::Buffer,
        bytes: u64,
        what: &str,
        f: impl FnOnce(&[u8]) -> T,
    ) -> Result<T> {
        let value = read(&self.device, self.wait_bound, buffer, bytes, what, f);
        self.check_faults()?;
        value
    }

    /// Waits, within the bound, for `submission` to finish and its callbacks to run.
    pub(crate) fn wait(&self, submission: wgpu::SubmissionIndex) -> Result<()> {
        let r = wait(&self.device, Some(submission), self.wait_bound);
        self.check_faults()?;
        r
    }
}

/// The one bounded readback, on any device (this crate's or a caller's): maps the first
/// `bytes` of `buffer`, whose copies are submitted, for reading, awaits the mapping
/// (natively: waits for the device at most `bound`, which runs the callback; a browser
/// runs it from its event loop), hands its bytes to `f` and unmaps; `what` names the
/// buffer in errors.
pub(crate) async fn read_async<T>(
    device: &wgpu::Device,
    bound: Duration,
    buffer: &wgpu::Buffer,
    bytes: u64,
    what: &str,
    f: impl FnOnce(&[u8]) -> T,
) -> Result<T> {
    let mapped = Signal::new();
    buffer.map_async(wgpu::MapMode::Read, ..bytes, mapped.sender());
    wait(device, None, bound)?;
    if let Err(e) = mapped.await {
        return Err(Error::gpu_from(format!("mapping {what}"), e));
    }
    let value = {
        let view = buffer
            .get_mapped_range(..bytes)
            .map_err(|e| Error::gpu_from(format!("reading {what}"), e))?;
        f(&view)
    };
    buffer.unmap();
    Ok(value)
}

/// [`read_async`], blocking.
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn read<T>(
    device: &wgpu::Device,
    bound: Duration,
    buffer: &wgpu::Buffer,
    bytes: u64,
    what: &str,
    f: impl FnOnce(&[u8]) -> T,
) -> Result<T> {
    block_on(read_async(device, bound, buffer, bytes, what, f))
}

/// In a browser nothing may block: a readback inside a synchronous call (the tile
/// rasteriser's list sizes, sampling within a tolerance, kernel timing) is an error there;
/// the async calls read back by [`read_async`].
#[cfg(target_arch = "wasm32")]
pub(crate) fn read<T>(
    _device: &wgpu::Device,
    _bound: Duration,
    _buffer: &wgpu::Buffer,
    _bytes: u64,
    what: &str,
    _f: impl FnOnce(&[u8]) -> T,
) -> Result<T> {
    Err(Error::gpu(format!(
        "reading {what} back: a blocking readback cannot run in a browser; use the async calls"
    )))
}

/// Waits at most `bound` for `submission` (`None`: everything submitted) to finish and its
/// callbacks to run. A browser's device polls itself: there this returns at once, and the
/// queue's order keeps each write after the work submitted before it.
fn wait(
    device: &wgpu::Device,
    submission: Option<wgpu::SubmissionIndex>,
    bound: Duration,
) -> Result<()> {
    let r = device.poll(wgpu::PollType::Wait {
        submission_index: submission,
        timeout: Some(bound),
    });
    match r {
        Ok(_) => Ok(()),
        Err(wgpu::PollError::Timeout) => Err(Error::gpu(format!(
            "the device did not finish within {bound:?}"
        ))),
        Err(e) => Err(Error::gpu_from("waiting for the device", e)),
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn adapter(name: &str, device_type: wgpu::DeviceType) -> wgpu::AdapterInfo {
        wgpu::AdapterInfo {
            name: name.into(),
            ..wgpu::AdapterInfo::new(device_type, wgpu::Backend::Vulkan)
        }
    }

    /// `hardware_only` (what `--backend auto` asks for) refuses software adapters such as
    /// lavapipe; the name filter is a case-insensitive substring.
    #[test]
    fn choice_filters_by_kind_and_name() {
        let lavapipe = adapter("llvmpipe (LLVM 15.0.6, 256 bits)", wgpu::DeviceType::Cpu);
        let h100 = adapter("NVIDIA H100 80GB HBM3", wgpu::DeviceType::DiscreteGpu);
        let any = AdapterChoice::default();
        assert!(any.accepts(&lavapipe) && any.accepts(&h100));
        let hardware = AdapterChoice {
            hardware_only: true,
            ..AdapterChoice::default()
        };
        assert!(!hardware.accepts(&lavapipe) && hardware.accepts(&h100));
        let named = AdapterChoice {
            name: Some("H100".into()),
            ..AdapterChoice::default()
        };
        assert!(named.accepts(&h100) && !named.accepts(&lavapipe));
        let mut ranked = [lavapipe.clone(), h100.clone()];
        ranked.sort_by_key(rank);
        assert_eq!(ranked[0].name, h100.name, "hardware first");
    }
}
