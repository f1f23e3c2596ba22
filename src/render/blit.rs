//! Draws a finished image (an offscreen target's colour) into a render pass that another
//! part of the program owns: how the window shows the 3D picture. A plain opaque textured
//! triangle, because a software rasteriser runs a UI toolkit's general image shader (with
//! all its branches) at several times the cost per pixel.

use super::pipeline::{texture_bind_group, texture_layout};
use super::{OffscreenTarget, RenderContext, SHADERS};

/// A pipeline that copies an image into a one-sample colour target of one format.
pub struct Blit {
    format: wgpu::TextureFormat,
    /// Whether the shader encodes the decoded sRGB image again (a gamma-space target on an
    /// adapter that cannot view the image's bytes as they are).
    encode: bool,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

impl Blit {
    /// For passes that draw into `format`, with one sample and no depth.
    pub fn new(ctx: &RenderContext, format: wgpu::TextureFormat) -> Self {
        let device = &ctx.device;
        let encode = !format.is_srgb() && !ctx.view_formats;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(SHADERS[2].0),
            source: wgpu::ShaderSource::Wgsl(SHADERS[2].1.into()),
        });
        let layout = texture_layout(device, "blit");
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("blit"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(if encode {
                    "fs_encode_srgb"
                } else {
                    "fs_overlay"
                }),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        // Linear: the moving picture is drawn at a lower resolution and magnified.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("blit"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self {
            format,
            encode,
            pipeline,
            layout,
            sampler,
        }
    }

    /// The bind group that shows `target`'s image: read as sRGB into an sRGB pass (which
    /// encodes it again), as raw bytes into a gamma-space pass, or where the adapter cannot
    /// view them so, decoded and encoded again by the shader.
    pub fn bind(&self, ctx: &RenderContext, target: &OffscreenTarget) -> wgpu::BindGroup {
        let view = match target.display_view() {
            Some(raw) if !self.format.is_srgb() && !self.encode => raw,
            _ => target.color_view(),
        };
        texture_bind_group(&ctx.device, &self.layout, view, &self.sampler, "blit")
    }

    /// Records the copy over the pass's current viewport.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, bind_group: &wgpu::BindGroup) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}
