//! Anti-aliased 2D strokes in window pixels, recorded into a render pass that another part of
//! the program owns (the plot curves of the window). Each segment is one instanced quad with
//! its coverage computed per pixel: a software rasteriser draws a curve this way at a fraction
//! of the cost of a UI toolkit's feathered triangle strips and general shader.

use wgpu::util::DeviceExt;

use super::{RenderContext, SHADERS};

/// Floats per segment: a.xy b.xy, colour, width + window size + square ends.
const STROKE_FLOATS: usize = 12;

/// One straight piece of a stroke.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment2d {
    /// Start, pixels from the window's top left.
    pub a: [f32; 2],
    /// End, pixels.
    pub b: [f32; 2],
    /// Width, pixels.
    pub width_px: f32,
    /// sRGB colour with straight (not premultiplied) alpha.
    pub color: [u8; 4],
    /// Square ends at `a` and `b` (a rectangle) instead of round ones past them.
    pub square_ends: bool,
}

impl Segment2d {
    /// The rectangle from `min` to `max`, pixels.
    pub fn rect(min: [f32; 2], max: [f32; 2], color: [u8; 4]) -> Self {
        let y = (min[1] + max[1]) * 0.5;
        Self {
            a: [min[0], y],
            b: [max[0], y],
            width_px: max[1] - min[1],
            color,
            square_ends: true,
        }
    }
}

/// Segments uploaded for one draw.
pub struct StrokeBatch {
    buffer: wgpu::Buffer,
    count: u32,
}

/// The pipeline for one target format (one sample, no depth, premultiplied alpha blending).
pub struct Strokes {
    format: wgpu::TextureFormat,
    pipeline: wgpu::RenderPipeline,
}

impl Strokes {
    /// For passes that draw into `format`.
    pub fn new(ctx: &RenderContext, format: wgpu::TextureFormat) -> Self {
        let device = &ctx.device;
        let (name, source) = SHADERS[3];
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(name),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("strokes"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4, 2 => Float32x4];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("strokes"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: (STROKE_FLOATS * 4) as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self { format, pipeline }
    }

    /// The colour as the shader wants it: premultiplied, linear for an sRGB target and as
    /// stored for a gamma-space one.
    fn shader_color(&self, c: [u8; 4]) -> [f32; 4] {
        let a = f32::from(c[3]) / 255.0;
        let channel = |v: u8| {
            let v = f32::from(v) / 255.0;
            let v = if self.format.is_srgb() {
                srgb_to_linear(v)
            } else {
                v
            };
            v * a
        };
        [channel(c[0]), channel(c[1]), channel(c[2]), a]
    }

    /// Uploads `segments` for a window of `window_px` pixels; none when there are none.
    pub fn upload(
        &self,
        device: &wgpu::Device,
        segments: &[Segment2d],
        window_px: [f32; 2],
    ) -> Option<StrokeBatch> {
        if segments.is_empty() {
            return None;
        }
        let data: Vec<f32> = segments
            .iter()
            .flat_map(|s| {
                let c = self.shader_color(s.color);
                [
                    s.a[0],
                    s.a[1],
                    s.b[0],
                    s.b[1],
                    c[0],
                    c[1],
                    c[2],
                    c[3],
                    s.width_px,
                    window_px[0],
                    window_px[1],
                    if s.square_ends { 1.0 } else { 0.0 },
                ]
            })
            .collect();
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("stroke segments"),
            contents: bytemuck::cast_slice(&data),
            usage: wgpu::BufferUsages::VERTEX,
        });
        Some(StrokeBatch {
            buffer,
            count: segments.len() as u32,
        })
    }

    /// Records the batch; the pass's viewport must cover the whole window.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, batch: &StrokeBatch) {
        pass.set_pipeline(&self.pipeline);
        pass.set_vertex_buffer(0, batch.buffer.slice(..));
        pass.draw(0..6, 0..batch.count);
    }
}

/// The sRGB transfer function's inverse.
fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}
