//! The scene renderer: the frame uniform, and the mesh, line and full-screen renderers drawn
//! in one pass into a [`FrameTarget`]: background, meshes, depth-tested lines, lines on top,
//! text.

use glam::Vec2;

use super::fullscreen::FullscreenRenderer;
use super::gpu_types::FrameUniforms;
use super::line_renderer::LineRenderer;
use super::mesh_renderer::MeshRenderer;
use super::meshes::Detail;
use super::pipeline::PipelineKit;
use super::{RenderContext, SAMPLE_COUNT};
use crate::scene::{Camera, Scene};

/// Pipelines and static geometry for one colour format and sample count.
pub struct SceneRenderer {
    format: wgpu::TextureFormat,
    samples: u32,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    meshes: MeshRenderer,
    lines: LineRenderer,
    fullscreen: FullscreenRenderer,
    /// Whether the scene's labels and legend are drawn (a window with its own text draws them
    /// itself and turns this off).
    pub draw_text: bool,
}

/// The views one frame is drawn into.
pub struct FrameTarget<'a> {
    /// Colour attachment (multisampled, or the final image with one sample).
    pub color: &'a wgpu::TextureView,
    /// Where the samples are resolved (the texture that is shown or read back); none when
    /// `color` has one sample and is that texture itself.
    pub resolve: Option<&'a wgpu::TextureView>,
    /// Depth attachment, with as many samples as `color`.
    pub depth: &'a wgpu::TextureView,
    /// Size in pixels.
    pub size: (u32, u32),
}

impl SceneRenderer {
    /// Builds the pipelines for targets of `format` with `SAMPLE_COUNT` samples and full
    /// detail: what snapshots and a still picture use.
    pub fn new(ctx: &RenderContext, format: wgpu::TextureFormat) -> Self {
        Self::with_quality(ctx, format, SAMPLE_COUNT, Detail::Full)
    }

    /// Builds the pipelines for targets of `format` with `samples` samples per pixel and round
    /// shapes of `detail` (1 and coarse: what a moving picture on a software rasteriser can
    /// afford).
    pub fn with_quality(
        ctx: &RenderContext,
        format: wgpu::TextureFormat,
        samples: u32,
        detail: Detail,
    ) -> Self {
        let device = &ctx.device;
        let kit = PipelineKit {
            device,
            format,
            samples,
        };
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        Self {
            format,
            samples,
            frame_buffer,
            frame_bind_group,
            meshes: MeshRenderer::new(&kit, &frame_layout, detail),
            lines: LineRenderer::new(&kit, &frame_layout),
            fullscreen: FullscreenRenderer::new(&kit),
            draw_text: true,
        }
    }

    /// The colour format this renderer draws.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Samples per pixel of its pipelines (and of the targets it draws into).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Records the drawing of `scene` from `camera` into `target` on `encoder`.
    pub fn draw(
        &mut self,
        ctx: &RenderContext,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        camera: &Camera,
        target: &FrameTarget<'_>,
    ) {
        let device = &ctx.device;
        let (w, h) = target.size;
        let size = Vec2::new(w as f32, h as f32);
        let eye = camera.eye;
        let frame = FrameUniforms {
            view_proj: camera.view_proj(size.x / size.y).to_cols_array(),
            eye: [eye.x, eye.y, eye.z, 0.0],
            viewport: [size.x, size.y, 0.0, 0.0],
        };
        ctx.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        let meshes = self.meshes.prepare(device, scene);
        let lines = self.lines.prepare(device, scene);
        // Skipped when the caller draws its own text.
        let text = if self.draw_text {
            self.fullscreen
                .prepare_text(device, &ctx.queue, scene, camera, target.size)
        } else {
            None
        };

        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target.color,
                depth_slice: None,
                resolve_target: target.resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                    // The samples are needed only until they are resolved.
                    store: if target.resolve.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: target.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        self.fullscreen.draw_background(&mut pass);
        self.meshes.draw(&mut pass, &self.frame_bind_group, &meshes);
        self.lines.draw(&mut pass, &self.frame_bind_group, &lines);
        if let Some(text) = &text {
            self.fullscreen.draw_text(&mut pass, text);
        }
    }
}
