//! `hermite info`: the adapters, what each offers, and which one is chosen and why, as text
//! or as `info --json`'s object (`hermite::testing::report`, which Python's
//! `hermite.adapters()` reads too).

use std::process::ExitCode;

use hermite::Result;
use hermite::gpu::GpuOptions;
use hermite::testing::report::survey;

/// `hermite info [--json]`: every adapter, what it offers, and which one is chosen and why.
pub fn info(json: bool) -> Result<ExitCode> {
    let info = survey(&GpuOptions::from_env()?);
    if json {
        println!("{}", serde_json::to_string(&info).expect("info serialises"));
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "hermite {} on {}",
        info.hermite_version,
        info.host.describe()
    );
    println!(
        "backends searched: {}{}",
        info.backends.join(", "),
        info.adapter_name
            .as_ref()
            .map(|n| format!("; WGPU_ADAPTER_NAME={n:?}"))
            .unwrap_or_default()
    );
    println!("adapters, best first ({}):", info.ranking);
    for a in &info.adapters {
        let d = &a.adapter;
        println!(
            "{} {}. {}",
            if a.chosen { "*" } else { " " },
            a.index,
            d.name
        );
        println!(
            "     {}, {}, vendor {:#06x}, device {:#06x}, driver {} ({}), subgroups {}..{}",
            d.backend,
            d.device_type,
            d.vendor,
            d.device,
            d.driver,
            d.driver_info,
            a.subgroup_min_size,
            a.subgroup_max_size
        );
        println!("     {}", a.why);
        println!(
            "     device timestamps: {}",
            if a.timestamps {
                "offered (bench times kernels on the device's clock)"
            } else {
                "not offered (bench times kernels on the host's clock only)"
            }
        );
        println!("     features: {}", a.features.join(" "));
        let limits: Vec<String> = a
            .limits
            .as_object()
            .map(|o| o.iter().map(|(k, v)| format!("{k} {v}")).collect())
            .unwrap_or_default();
        for row in limits.chunks(3) {
            println!("     limits: {}", row.join(", "));
        }
    }
    println!("chosen: {}", info.why);
    println!("--backend auto: {}", info.auto_why);
    Ok(ExitCode::SUCCESS)
}
