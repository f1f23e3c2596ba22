//! Pixel-width lines: every strip's segments as screen-space quads, in two pipelines, depth
//! tested (hidden by the machine) and on top (the overlays).

use wgpu::util::DeviceExt;

use super::SHADERS;
use super::gpu_types::SegmentGpu;
use super::pipeline::PipelineKit;
use crate::scene::Scene;

/// One frame's segments of one pipeline.
pub(crate) struct LineBatch {
    buffer: wgpu::Buffer,
    count: u32,
}

/// The frame's depth-tested and on-top segments.
pub(crate) struct LineBatches {
    depth: Option<LineBatch>,
    top: Option<LineBatch>,
}

/// The two line pipelines.
pub(crate) struct LineRenderer {
    depth_pipeline: wgpu::RenderPipeline,
    top_pipeline: wgpu::RenderPipeline,
}

impl LineRenderer {
    /// Builds both pipelines (reading the frame uniform at group 0).
    pub fn new(kit: &PipelineKit<'_>, frame_layout: &wgpu::BindGroupLayout) -> Self {
        let module = kit.module(SHADERS[1].0, SHADERS[1].1);
        let layout = kit.layout(&[Some(frame_layout)]);
        let attributes = wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4, 2 => Float32x4];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<SegmentGpu>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &attributes,
        })];
        let blended = kit.blended();
        let pipeline = |label: &str, on_top: bool| {
            kit.device
                .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
                    layout: Some(&layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_main"),
                        compilation_options: Default::default(),
                        buffers: &buffers,
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: if on_top {
                        kit.depth(false, wgpu::CompareFunction::Always)
                    } else {
                        kit.depth(true, wgpu::CompareFunction::LessEqual)
                    },
                    multisample: kit.multisample(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some("fs_main"),
                        compilation_options: Default::default(),
                        targets: &blended,
                    }),
                    multiview_mask: None,
                    cache: None,
                })
        };
        Self {
            depth_pipeline: pipeline("lines (depth tested)", false),
            top_pipeline: pipeline("lines (on top)", true),
        }
    }

    /// The scene's segments, split by pipeline.
    pub fn prepare(&self, device: &wgpu::Device, scene: &Scene) -> LineBatches {
        let batch = |on_top: bool| -> Option<LineBatch> {
            let data: Vec<SegmentGpu> = scene
                .lines
                .iter()
                .filter(|l| l.on_top == on_top)
                .flat_map(|l| {
                    l.points.windows(2).map(move |p| SegmentGpu {
                        a_width: [p[0].x, p[0].y, p[0].z, l.width_px],
                        b: [p[1].x, p[1].y, p[1].z, 0.0],
                        color: l.color,
                    })
                })
                .collect();
            (!data.is_empty()).then(|| LineBatch {
                buffer: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("line segments"),
                    contents: bytemuck::cast_slice(&data),
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                count: data.len() as u32,
            })
        };
        LineBatches {
            depth: batch(false),
            top: batch(true),
        }
    }

    /// Draws the depth-tested segments, then those on top.
    pub fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        frame: &wgpu::BindGroup,
        batches: &LineBatches,
    ) {
        for (pipeline, batch) in [
            (&self.depth_pipeline, &batches.depth),
            (&self.top_pipeline, &batches.top),
        ] {
            if let Some(b) = batch {
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, frame, &[]);
                pass.set_vertex_buffer(0, b.buffer.slice(..));
                pass.draw(0..6, 0..b.count);
            }
        }
    }
}
