//! The wgpu renderer: a render context, lit meshes, pixel-width lines, a CPU-rasterised text
//! overlay, depth and 4× MSAA, drawing to any `wgpu::TextureView`; and an offscreen target with
//! readback to RGBA and PNG. Knows nothing of egui: the window and the headless snapshots share
//! every line of drawing code.

mod blit;
mod context;
mod meshes;
mod overlay;
mod strokes;
mod target;

pub use blit::Blit;
pub use context::{AdapterChoice, RenderContext, RenderError};
pub use meshes::Detail;
pub use overlay::{FONT, OverlayRaster};
pub use strokes::{Segment2d, StrokeBatch, Strokes};
pub use target::{OffscreenTarget, encode_png, unpad_rows};

use std::collections::HashMap;

use glam::{Vec2, Vec3};
use wgpu::util::DeviceExt;

use crate::scene::{Camera, Scene, Shape};

/// MSAA sample count of snapshots and of a still picture in the app.
pub const SAMPLE_COUNT: u32 = 4;
/// Colour format of the offscreen target (sRGB, so PNG bytes come out as displayed).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The WGSL sources, by file name (validated by a test).
pub const SHADERS: [(&str, &str); 4] = [
    ("mesh.wgsl", include_str!("../../shaders/mesh.wgsl")),
    ("line.wgsl", include_str!("../../shaders/line.wgsl")),
    ("overlay.wgsl", include_str!("../../shaders/overlay.wgsl")),
    ("strokes.wgsl", include_str!("../../shaders/strokes.wgsl")),
];

/// Floats per mesh instance: a 4×4 transform and colour + roughness.
const MESH_INSTANCE_FLOATS: usize = 20;
/// Floats per line segment: a.xyz + width, b.xyz + pad, colour.
const SEGMENT_FLOATS: usize = 12;

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// Pipelines and static geometry for one colour format.
pub struct SceneRenderer {
    format: wgpu::TextureFormat,
    samples: u32,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    mesh_pipeline: wgpu::RenderPipeline,
    line_depth_pipeline: wgpu::RenderPipeline,
    line_top_pipeline: wgpu::RenderPipeline,
    background_pipeline: wgpu::RenderPipeline,
    overlay_pipeline: wgpu::RenderPipeline,
    overlay_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    meshes: HashMap<Shape, GpuMesh>,
    overlay: OverlayRaster,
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
        let module = |name: &str, src: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let mesh_module = module(SHADERS[0].0, SHADERS[0].1);
        let line_module = module(SHADERS[1].0, SHADERS[1].1);
        let overlay_module = module(SHADERS[2].0, SHADERS[2].1);

        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: 96,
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
        let overlay_layout = texture_layout(device, "overlay");
        let layout_with = |layouts: &[Option<&wgpu::BindGroupLayout>]| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: layouts,
                immediate_size: 0,
            })
        };
        let frame_pl = layout_with(&[Some(&frame_layout)]);
        let overlay_pl = layout_with(&[Some(&overlay_layout)]);
        let empty_pl = layout_with(&[]);

        let multisample = wgpu::MultisampleState {
            count: samples,
            mask: !0,
            alpha_to_coverage_enabled: false,
        };
        let depth = |write: bool, compare: wgpu::CompareFunction| {
            Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(write),
                depth_compare: Some(compare),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            })
        };
        let color_target = |blend: Option<wgpu::BlendState>| {
            [Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })]
        };
        let opaque = color_target(None);
        let blended = color_target(Some(wgpu::BlendState::ALPHA_BLENDING));

        let mesh_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let instance_attributes = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
        ];
        let mesh_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &mesh_attributes,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: (MESH_INSTANCE_FLOATS * 4) as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attributes,
            }),
        ];
        let mesh_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("mesh"),
            layout: Some(&frame_pl),
            vertex: wgpu::VertexState {
                module: &mesh_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &mesh_buffers,
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: depth(true, wgpu::CompareFunction::Less),
            multisample,
            fragment: Some(wgpu::FragmentState {
                module: &mesh_module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &opaque,
            }),
            multiview_mask: None,
            cache: None,
        });
        let segment_attributes =
            wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4, 2 => Float32x4];
        let segment_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: (SEGMENT_FLOATS * 4) as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &segment_attributes,
        })];
        let line_pipeline = |label: &str, on_top: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&frame_pl),
                vertex: wgpu::VertexState {
                    module: &line_module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &segment_buffers,
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: if on_top {
                    depth(false, wgpu::CompareFunction::Always)
                } else {
                    depth(true, wgpu::CompareFunction::LessEqual)
                },
                multisample,
                fragment: Some(wgpu::FragmentState {
                    module: &line_module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &blended,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let line_depth_pipeline = line_pipeline("lines (depth tested)", false);
        let line_top_pipeline = line_pipeline("lines (on top)", true);
        let fullscreen = |label: &str,
                          layout: &wgpu::PipelineLayout,
                          entry: &str,
                          targets: &[Option<wgpu::ColorTargetState>]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &overlay_module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: depth(false, wgpu::CompareFunction::Always),
                multisample,
                fragment: Some(wgpu::FragmentState {
                    module: &overlay_module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let background_pipeline = fullscreen("background", &empty_pl, "fs_background", &opaque);
        let overlay_pipeline = fullscreen("overlay", &overlay_pl, "fs_overlay", &blended);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("overlay"),
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..Default::default()
        });
        let meshes = [Shape::Cylinder, Shape::Sphere, Shape::Cube, Shape::Cone]
            .into_iter()
            .map(|shape| {
                let (v, i) = meshes::build(shape, detail);
                let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("mesh vertices"),
                    contents: bytemuck::cast_slice(&v),
                    usage: wgpu::BufferUsages::VERTEX,
                });
                let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("mesh indices"),
                    contents: bytemuck::cast_slice(&i),
                    usage: wgpu::BufferUsages::INDEX,
                });
                (
                    shape,
                    GpuMesh {
                        vertices,
                        indices,
                        index_count: i.len() as u32,
                    },
                )
            })
            .collect();
        Self {
            format,
            samples,
            frame_buffer,
            frame_bind_group,
            mesh_pipeline,
            line_depth_pipeline,
            line_top_pipeline,
            background_pipeline,
            overlay_pipeline,
            overlay_layout,
            sampler,
            meshes,
            overlay: OverlayRaster::new(),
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
        let view_proj = camera.view_proj(size.x / size.y);
        let mut frame = [0.0f32; 24];
        frame[..16].copy_from_slice(&view_proj.to_cols_array());
        frame[16..19].copy_from_slice(&camera.eye.to_array());
        frame[20] = size.x;
        frame[21] = size.y;
        ctx.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::cast_slice(&frame));

        // Instances grouped by shape, in a fixed order so that frames are reproducible.
        let mut batches: Vec<(Shape, wgpu::Buffer, u32)> = Vec::new();
        for shape in [Shape::Cube, Shape::Cylinder, Shape::Cone, Shape::Sphere] {
            let data: Vec<f32> = scene
                .meshes
                .iter()
                .filter(|m| m.shape == shape)
                .flat_map(|m| {
                    let mut v = [0.0f32; MESH_INSTANCE_FLOATS];
                    v[..16].copy_from_slice(&m.transform.to_cols_array());
                    v[16..19].copy_from_slice(&m.material.color);
                    v[19] = m.material.roughness;
                    v
                })
                .collect();
            if data.is_empty() {
                continue;
            }
            let count = (data.len() / MESH_INSTANCE_FLOATS) as u32;
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh instances"),
                contents: bytemuck::cast_slice(&data),
                usage: wgpu::BufferUsages::VERTEX,
            });
            batches.push((shape, buffer, count));
        }
        let segments = |on_top: bool| -> Option<(wgpu::Buffer, u32)> {
            let data: Vec<f32> = scene
                .lines
                .iter()
                .filter(|l| l.on_top == on_top)
                .flat_map(|l| {
                    l.points.windows(2).map(move |p| {
                        let mut v = [0.0f32; SEGMENT_FLOATS];
                        v[..3].copy_from_slice(&p[0].to_array());
                        v[3] = l.width_px;
                        v[4..7].copy_from_slice(&p[1].to_array());
                        v[8..12].copy_from_slice(&l.color);
                        v
                    })
                })
                .flatten()
                .collect();
            (!data.is_empty()).then(|| {
                let count = (data.len() / SEGMENT_FLOATS) as u32;
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("line segments"),
                    contents: bytemuck::cast_slice(&data),
                    usage: wgpu::BufferUsages::VERTEX,
                });
                (buffer, count)
            })
        };
        let depth_lines = segments(false);
        let top_lines = segments(true);

        // Text and legend: rasterised on the CPU at the target's size, blended last; skipped
        // when there is none or the caller draws its own.
        let project = |p: Vec3| camera.project(p, size);
        let has_text = !scene.labels.is_empty() || !scene.rects.is_empty();
        let overlay_bind_group = (self.draw_text && has_text).then(|| {
            let overlay_image = self.overlay.rasterise(scene, size, &project);
            let overlay_texture = device.create_texture_with_data(
                &ctx.queue,
                &wgpu::TextureDescriptor {
                    label: Some("overlay"),
                    size: wgpu::Extent3d {
                        width: w,
                        height: h,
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
                &overlay_image,
            );
            let overlay_view = overlay_texture.create_view(&Default::default());
            texture_bind_group(
                device,
                &self.overlay_layout,
                &overlay_view,
                &self.sampler,
                "overlay",
            )
        });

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
        pass.set_pipeline(&self.background_pipeline);
        pass.draw(0..3, 0..1);
        pass.set_pipeline(&self.mesh_pipeline);
        pass.set_bind_group(0, &self.frame_bind_group, &[]);
        for (shape, instances, count) in &batches {
            let Some(mesh) = self.meshes.get(shape) else {
                continue;
            };
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, instances.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..*count);
        }
        for (pipeline, lines) in [
            (&self.line_depth_pipeline, &depth_lines),
            (&self.line_top_pipeline, &top_lines),
        ] {
            if let Some((buffer, count)) = lines {
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &self.frame_bind_group, &[]);
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..6, 0..*count);
            }
        }
        if let Some(bind_group) = &overlay_bind_group {
            pass.set_pipeline(&self.overlay_pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}

/// The layout of one filtered 2D texture and its sampler, for the fragment stage.
fn texture_layout(device: &wgpu::Device, label: &str) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

/// Binds `view` and `sampler` for a `texture_layout`.
fn texture_bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    view: &wgpu::TextureView,
    sampler: &wgpu::Sampler,
    label: &str,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
        ],
    })
}

/// Renders `scene` from `camera` into a fresh `width`×`height` image: what `hexacal snapshot`
/// and the image tests use.
pub fn render_to_image(
    ctx: &RenderContext,
    renderer: &mut SceneRenderer,
    target: &mut Option<OffscreenTarget>,
    scene: &Scene,
    camera: &Camera,
    size: (u32, u32),
) -> Result<image::RgbaImage, RenderError> {
    let reuse = target
        .as_ref()
        .is_some_and(|t| t.size() == size && t.samples() == renderer.samples());
    if !reuse {
        *target = Some(OffscreenTarget::with_samples(
            ctx,
            size,
            renderer.format(),
            renderer.samples(),
        )?);
    }
    let Some(t) = target.as_ref() else {
        return Err(RenderError::Readback("no target".into()));
    };
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("snapshot"),
        });
    renderer.draw(ctx, &mut encoder, scene, camera, &t.frame_target());
    t.copy_to_readback(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    t.read_rgba(ctx)
}
