//! Lit, instanced meshes: the machine, the jig and the balls. One pipeline; the unit shapes'
//! vertex and index buffers made once; per frame, one instance buffer per shape.

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use super::SHADERS;
use super::gpu_types::MeshInstanceGpu;
use super::meshes::{self, Detail};
use super::pipeline::PipelineKit;
use crate::scene::{Scene, Shape};

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// One frame's instances of one shape.
pub(crate) struct MeshBatch {
    shape: Shape,
    instances: wgpu::Buffer,
    count: u32,
}

/// The mesh pipeline and the unit shapes.
pub(crate) struct MeshRenderer {
    pipeline: wgpu::RenderPipeline,
    meshes: HashMap<Shape, GpuMesh>,
}

impl MeshRenderer {
    /// Builds the pipeline (reading the frame uniform at group 0) and the shapes at `detail`.
    pub fn new(
        kit: &PipelineKit<'_>,
        frame_layout: &wgpu::BindGroupLayout,
        detail: Detail,
    ) -> Self {
        let module = kit.module(SHADERS[0].0, SHADERS[0].1);
        let layout = kit.layout(&[Some(frame_layout)]);
        let mesh_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let instance_attributes = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
        ];
        let buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &mesh_attributes,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<MeshInstanceGpu>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attributes,
            }),
        ];
        let opaque = kit.color_target(None);
        let pipeline = kit
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("mesh"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: kit.depth(true, wgpu::CompareFunction::Less),
                multisample: kit.multisample(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &opaque,
                }),
                multiview_mask: None,
                cache: None,
            });
        let meshes = [Shape::Cylinder, Shape::Sphere, Shape::Cube, Shape::Cone]
            .into_iter()
            .map(|shape| {
                let (v, i) = meshes::build(shape, detail);
                let vertices = kit
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("mesh vertices"),
                        contents: bytemuck::cast_slice(&v),
                        usage: wgpu::BufferUsages::VERTEX,
                    });
                let indices = kit
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("mesh indices"),
                        contents: bytemuck::cast_slice(&i),
                        usage: wgpu::BufferUsages::INDEX,
                    });
                let mesh = GpuMesh {
                    vertices,
                    indices,
                    index_count: i.len() as u32,
                };
                (shape, mesh)
            })
            .collect();
        Self { pipeline, meshes }
    }

    /// The scene's instances grouped by shape, in a fixed order so that frames are
    /// reproducible.
    pub fn prepare(&self, device: &wgpu::Device, scene: &Scene) -> Vec<MeshBatch> {
        let mut batches = Vec::new();
        for shape in [Shape::Cube, Shape::Cylinder, Shape::Cone, Shape::Sphere] {
            let data: Vec<MeshInstanceGpu> = scene
                .meshes
                .iter()
                .filter(|m| m.shape == shape)
                .map(|m| {
                    let c = m.material.color;
                    MeshInstanceGpu {
                        transform: m.transform.to_cols_array(),
                        color_roughness: [c[0], c[1], c[2], m.material.roughness],
                    }
                })
                .collect();
            if data.is_empty() {
                continue;
            }
            let instances = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh instances"),
                contents: bytemuck::cast_slice(&data),
                usage: wgpu::BufferUsages::VERTEX,
            });
            batches.push(MeshBatch {
                shape,
                instances,
                count: data.len() as u32,
            });
        }
        batches
    }

    /// Draws `batches` with the frame uniform bound at group 0.
    pub fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        frame: &wgpu::BindGroup,
        batches: &[MeshBatch],
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame, &[]);
        for b in batches {
            let Some(mesh) = self.meshes.get(&b.shape) else {
                continue;
            };
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, b.instances.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..b.count);
        }
    }
}
