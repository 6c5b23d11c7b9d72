//! What the reports of `hermite info`, `check` and `bench` (and Python's `hermite.adapters()`
//! and `hermite.check()`) say about where they ran: the build, the host (lavapipe's speed is
//! the host CPU's), the adapters; and `info --json`'s object ([`Info`], from [`survey`]).

use serde::Serialize;
use serde_json::Value;

use crate::gpu::{Found, GpuOptions, RANKING};

/// This build of `hermite`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The machine a report comes from.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Host {
    /// The CPU's model name (`/proc/cpuinfo`; "unknown" where it is not given).
    pub cpu: String,
    /// The x86 family and model numbers, which tell CPU generations apart where the name
    /// does not (a first-generation Zen EPYC is family 23, model 1).
    pub cpu_family: Option<u32>,
    pub cpu_model: Option<u32>,
    /// Threads this process may run on.
    pub cores: usize,
    pub os: &'static str,
    pub arch: &'static str,
}

impl Host {
    /// This machine.
    pub fn here() -> Self {
        let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let field = |key: &str| {
            info.lines()
                .filter_map(|l| l.split_once(':'))
                .find(|(k, _)| k.trim() == key)
                .map(|(_, v)| v.trim().to_string())
        };
        Host {
            cpu: field("model name")
                .or_else(|| field("Hardware"))
                .unwrap_or_else(|| "unknown".into()),
            cpu_family: field("cpu family").and_then(|v| v.parse().ok()),
            cpu_model: field("model").and_then(|v| v.parse().ok()),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            os: std::env::consts::OS,
            arch: std::env::consts::ARCH,
        }
    }

    /// One line: "AMD EPYC (family 23, model 1), 2 cores, linux x86_64".
    pub fn describe(&self) -> String {
        let generation = match (self.cpu_family, self.cpu_model) {
            (Some(f), Some(m)) => format!(" (family {f}, model {m})"),
            _ => String::new(),
        };
        format!(
            "{}{generation}, {} cores, {} {}",
            self.cpu, self.cores, self.os, self.arch
        )
    }
}

/// An adapter as reports name it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Adapter {
    pub name: String,
    /// PCI vendor and device ids (0 where the backend gives none).
    pub vendor: u32,
    pub device: u32,
    /// `discrete_gpu`, `integrated_gpu`, `virtual_gpu`, `cpu` or `other`.
    pub device_type: &'static str,
    pub driver: String,
    pub driver_info: String,
    /// `vulkan`, `metal`, `dx12`, `gl`, ...
    pub backend: &'static str,
}

impl Adapter {
    pub fn of(info: &wgpu::AdapterInfo) -> Self {
        Adapter {
            name: info.name.clone(),
            vendor: info.vendor,
            device: info.device,
            device_type: device_type(info.device_type),
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
            backend: info.backend.to_str(),
        }
    }
}

fn device_type(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::DiscreteGpu => "discrete_gpu",
        wgpu::DeviceType::IntegratedGpu => "integrated_gpu",
        wgpu::DeviceType::VirtualGpu => "virtual_gpu",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::Other => "other",
    }
}

/// Feature names as wgpu spells its constants (`TIMESTAMP_QUERY`, ...).
pub fn feature_names(features: wgpu::Features) -> Vec<String> {
    features.iter_names().map(|(n, _)| n.to_string()).collect()
}

/// One adapter in `hermite info`.
#[derive(Debug, Serialize)]
pub struct Listed {
    pub index: usize,
    #[serde(flatten)]
    pub adapter: Adapter,
    pub subgroup_min_size: u32,
    pub subgroup_max_size: u32,
    /// Whether `hermite bench` can time kernels on the device's clock.
    pub timestamps: bool,
    pub features: Vec<String>,
    /// WebGPU's names (`maxStorageBufferBindingSize`, ...).
    pub limits: Value,
    /// Taken by `check`, `demo`, `bench` and `--backend gpu`.
    pub chosen: bool,
    /// Taken by `--backend auto`.
    pub auto: bool,
    pub why: String,
}

/// `hermite info --json`.
#[derive(Debug, Serialize)]
pub struct Info {
    pub hermite_version: &'static str,
    pub host: Host,
    /// The backends searched (`WGPU_BACKEND`).
    pub backends: Vec<String>,
    /// `WGPU_ADAPTER_NAME`, if set.
    pub adapter_name: Option<String>,
    /// How adapters are ranked; the best one the filters accept is chosen.
    pub ranking: &'static str,
    pub adapters: Vec<Listed>,
    /// Index of the adapter `check`, `demo`, `bench` and `--backend gpu` use.
    pub chosen: Option<usize>,
    /// Index of the adapter `--backend auto` uses (null: it evaluates on the CPU).
    pub auto: Option<usize>,
    pub why: String,
    pub auto_why: String,
}

/// Every adapter `options` lets wgpu find, what each offers, and which one is chosen and why.
pub fn survey(options: &GpuOptions) -> Info {
    let choice = options.adapter();
    let auto_choice = choice.clone().with_hardware_only(true);
    let found: Vec<Found> = choice.survey();
    let chosen = found.iter().position(|f| choice.accepts(&f.info));
    let auto = found.iter().position(|f| auto_choice.accepts(&f.info));
    let name = |i: Option<usize>| i.map(|i| found[i].info.name.clone());
    let adapters = found
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let why = match (choice.refuses(&f.info), chosen) {
                (Some(r), _) => format!("skipped: {r}"),
                (None, Some(c)) if c == i => {
                    "chosen: the best-ranked adapter the filters accept".to_string()
                }
                (None, _) => format!("skipped: ranked after {}", name(chosen).unwrap_or_default()),
            };
            let why = match auto_choice.refuses(&f.info) {
                Some(r) if chosen == Some(i) => format!("{why}; not for --backend auto: {r}"),
                _ => why,
            };
            Listed {
                index: i,
                adapter: Adapter::of(&f.info),
                subgroup_min_size: f.info.subgroup_min_size,
                subgroup_max_size: f.info.subgroup_max_size,
                timestamps: f.features.contains(wgpu::Features::TIMESTAMP_QUERY),
                features: feature_names(f.features),
                limits: serde_json::to_value(&f.limits).expect("limits serialise"),
                chosen: chosen == Some(i),
                auto: auto == Some(i),
                why,
            }
        })
        .collect();
    let why = match (chosen, found.is_empty()) {
        (Some(_), _) => format!(
            "{}: the best-ranked adapter ({RANKING}) the filters accept",
            name(chosen).unwrap_or_default()
        ),
        (None, true) => "no adapter found: install a Vulkan driver (for a software one, \
                         apt-get install mesa-vulkan-drivers)"
            .into(),
        (None, false) => "no adapter matches WGPU_ADAPTER_NAME".into(),
    };
    let auto_why = match auto {
        Some(_) => format!("{}: a hardware GPU", name(auto).unwrap_or_default()),
        None => "no hardware GPU: --backend auto evaluates on the CPU, which is faster than \
                 a software adapter on the same cores"
            .into(),
    };
    Info {
        hermite_version: VERSION,
        host: Host::here(),
        backends: choice
            .backends
            .iter_names()
            .map(|(n, _)| n.to_lowercase())
            .collect(),
        adapter_name: choice.name.clone(),
        ranking: RANKING,
        adapters,
        chosen,
        auto,
        why,
        auto_why,
    }
}
