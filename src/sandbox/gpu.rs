//! Is there a GPU adapter? Bevy's renderer panics when it finds none, so the sandbox asks wgpu
//! first, with the same backend choice Bevy makes (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`,
//! `WGPU_FORCE_FALLBACK_ADAPTER`), and turns "none" into a message and exit status 3.

use bevy::render::settings::WgpuSettings;

#[derive(Clone, Debug)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub timestamp_queries: bool,
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}, {}, GPU timestamps {})",
            self.name,
            self.backend,
            self.device_type,
            if self.timestamp_queries { "yes" } else { "no" }
        )
    }
}

/// What to tell a user with no adapter.
pub const INSTALL_HINT: &str = "no GPU adapter found. Install a Vulkan driver: on Debian or Ubuntu the \
software one is `sudo apt-get install mesa-vulkan-drivers libvulkan1` (lavapipe), or your GPU \
vendor's driver. WGPU_BACKEND and WGPU_ADAPTER_NAME, if set, narrow the search.";

/// Looks for the adapter Bevy would pick.
pub fn probe() -> Result<AdapterSummary, String> {
    let settings = WgpuSettings::default();
    let Some(backends) = settings.backends else {
        return Err("rendering is disabled (no wgpu backends selected)".into());
    };
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    desc.flags = settings.instance_flags;
    let instance = wgpu::Instance::new(desc);
    let adapters = bevy::tasks::block_on(instance.enumerate_adapters(backends));
    let wanted = std::env::var("WGPU_ADAPTER_NAME")
        .ok()
        .map(|s| s.to_lowercase());
    let force_fallback = std::env::var("WGPU_FORCE_FALLBACK_ADAPTER")
        .map(|v| !(v.is_empty() || v == "0" || v == "false"))
        .unwrap_or(settings.force_fallback_adapter);
    let chosen = adapters.into_iter().find(|a| {
        let info = a.get_info();
        let name_ok = wanted
            .as_deref()
            .is_none_or(|w| info.name.to_lowercase().contains(w));
        let fallback_ok = !force_fallback || info.device_type == wgpu::DeviceType::Cpu;
        name_ok && fallback_ok
    });
    match chosen {
        Some(a) => {
            let info = a.get_info();
            Ok(AdapterSummary {
                name: info.name,
                backend: format!("{:?}", info.backend),
                device_type: format!("{:?}", info.device_type),
                timestamp_queries: a.features().contains(wgpu::Features::TIMESTAMP_QUERY),
            })
        }
        None => Err(INSTALL_HINT.into()),
    }
}
