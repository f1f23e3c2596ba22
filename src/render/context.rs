//! The device and queue, and a clear error when there is no adapter.

/// Which adapter to take.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AdapterChoice {
    /// The best available (a GPU when there is one).
    #[default]
    Any,
    /// A CPU (software) adapter only, as the image tests need for comparable goldens.
    Cpu,
}

/// Why rendering could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// No adapter.
    #[error(
        "no GPU adapter found ({0}). hexacal renders with Vulkan, Metal or DX12; on a machine without a GPU install Mesa's software Vulkan driver (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`) and try again"
    )]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("the graphics adapter `{adapter}` refused a device: {reason}")]
    NoDevice {
        /// Adapter name.
        adapter: String,
        /// Why.
        reason: String,
    },
    /// A bad image size.
    #[error("image size {width}×{height} is outside 16–{max} pixels per side")]
    Size {
        /// Asked width.
        width: u32,
        /// Asked height.
        height: u32,
        /// Largest side the device takes.
        max: u32,
    },
    /// Reading the image back failed.
    #[error("reading the image back failed: {0}")]
    Readback(String),
}

/// A device and its queue (a clone shares them).
#[derive(Clone)]
pub struct RenderContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What adapter it runs on.
    pub adapter_info: wgpu::AdapterInfo,
    /// Whether a texture may be viewed in a format other than its own (not on the GL backend):
    /// without it, an sRGB image is shown in a gamma-space pass by encoding it again (see
    /// [`crate::render::Blit`]).
    pub view_formats: bool,
}

/// Whether `adapter` can view a texture in another format of the same bytes.
pub fn views_other_formats(adapter: &wgpu::Adapter) -> bool {
    adapter
        .get_downlevel_capabilities()
        .flags
        .contains(wgpu::DownlevelFlags::VIEW_FORMATS)
}

/// The wgpu instance every context starts from.
fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    // Vulkan covers lavapipe and every Linux GPU; GL only when asked for (`WGPU_BACKEND=gl`),
    // as it cannot view a texture in another format (see `RenderContext::view_formats`).
    if desc.backends == wgpu::Backends::all() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    wgpu::Instance::new(desc)
}

impl RenderContext {
    /// Whether the adapter a window would be given (the high-performance one) is a software
    /// rasteriser, whose every frame is CPU work.
    pub fn default_adapter_is_cpu() -> bool {
        pollster::block_on(instance().request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .is_ok_and(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
    }

    /// A context with no window.
    pub fn headless(choice: AdapterChoice) -> Result<Self, RenderError> {
        let instance = instance();
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
        let listed: Vec<String> = adapters
            .iter()
            .map(|a| {
                let i = a.get_info();
                format!("{} ({:?}, {:?})", i.name, i.device_type, i.backend)
            })
            .collect();
        let adapter = match choice {
            AdapterChoice::Cpu => adapters
                .into_iter()
                .find(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
                .ok_or_else(|| {
                    RenderError::NoAdapter(if listed.is_empty() {
                        "none at all".into()
                    } else {
                        format!(
                            "a CPU adapter was required; found only {}",
                            listed.join(", ")
                        )
                    })
                })?,
            AdapterChoice::Any => {
                pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    ..Default::default()
                }))
                .map_err(|e| RenderError::NoAdapter(e.to_string()))?
            }
        };
        let adapter_info = adapter.get_info();
        let view_formats = views_other_formats(&adapter);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hexacal"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoDevice {
            adapter: adapter_info.name.clone(),
            reason: e.to_string(),
        })?;
        Ok(Self {
            device,
            queue,
            adapter_info,
            view_formats,
        })
    }

    /// Wraps a device made elsewhere (the window's) on `adapter`.
    pub fn from_parts(device: wgpu::Device, queue: wgpu::Queue, adapter: &wgpu::Adapter) -> Self {
        Self {
            device,
            queue,
            adapter_info: adapter.get_info(),
            view_formats: views_other_formats(adapter),
        }
    }

    /// Largest texture side.
    pub fn max_size(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// `"name (type, backend)"`.
    pub fn describe(&self) -> String {
        let i = &self.adapter_info;
        format!("{} ({:?}, {:?})", i.name, i.device_type, i.backend)
    }
}
