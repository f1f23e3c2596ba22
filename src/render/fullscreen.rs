//! The full-screen passes: the background gradient under the scene, and the text overlay
//! (labels, legend, title) rasterised on the CPU at the target's size and blended over it.

use glam::Vec2;
use wgpu::util::DeviceExt;

use super::SHADERS;
use super::overlay::OverlayRaster;
use super::pipeline::{PipelineKit, texture_bind_group, texture_layout};
use crate::scene::{Camera, Scene};

/// The background and overlay pipelines and the text rasteriser.
pub(crate) struct FullscreenRenderer {
    background: wgpu::RenderPipeline,
    overlay: wgpu::RenderPipeline,
    overlay_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    raster: OverlayRaster,
}

impl FullscreenRenderer {
    /// Builds both pipelines.
    pub fn new(kit: &PipelineKit<'_>) -> Self {
        let module = kit.module(SHADERS[2].0, SHADERS[2].1);
        let overlay_layout = texture_layout(kit.device, "overlay");
        let pipeline = |label: &str,
                        layout: &wgpu::PipelineLayout,
                        entry: &str,
                        targets: &[Option<wgpu::ColorTargetState>]| {
            kit.device
                .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
                    layout: Some(layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_fullscreen"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: kit.depth(false, wgpu::CompareFunction::Always),
                    multisample: kit.multisample(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some(entry),
                        compilation_options: Default::default(),
                        targets,
                    }),
                    multiview_mask: None,
                    cache: None,
                })
        };
        let background = pipeline(
            "background",
            &kit.layout(&[]),
            "fs_background",
            &kit.color_target(None),
        );
        let overlay = pipeline(
            "overlay",
            &kit.layout(&[Some(&overlay_layout)]),
            "fs_overlay",
            &kit.blended(),
        );
        let sampler = kit.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("overlay"),
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..Default::default()
        });
        Self {
            background,
            overlay,
            overlay_layout,
            sampler,
            raster: OverlayRaster::new(),
        }
    }

    /// The scene's text rasterised at `size` and bound for drawing; none when it has none.
    pub fn prepare_text(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        camera: &Camera,
        size: (u32, u32),
    ) -> Option<wgpu::BindGroup> {
        if scene.labels.is_empty() && scene.rects.is_empty() && !scene.triad {
            return None;
        }
        let px = Vec2::new(size.0 as f32, size.1 as f32);
        let image = self.raster.rasterise(scene, px, camera);
        let texture = device.create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: Some("overlay"),
                size: wgpu::Extent3d {
                    width: size.0,
                    height: size.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8UnormSrgb,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &image,
        );
        let view = texture.create_view(&Default::default());
        Some(texture_bind_group(
            device,
            &self.overlay_layout,
            &view,
            &self.sampler,
            "overlay",
        ))
    }

    /// Draws the background.
    pub fn draw_background(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.background);
        pass.draw(0..3, 0..1);
    }

    /// Blends prepared text over what is drawn.
    pub fn draw_text(&self, pass: &mut wgpu::RenderPass<'_>, text: &wgpu::BindGroup) {
        pass.set_pipeline(&self.overlay);
        pass.set_bind_group(0, text, &[]);
        pass.draw(0..3, 0..1);
    }
}
