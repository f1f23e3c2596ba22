//! The structs the scene's shaders read, laid out as WGSL lays them out (`#[repr(C)]`, plain
//! old data): uploaded with `bytemuck` as they are, with no float offsets to keep in step.

use bytemuck::{Pod, Zeroable};

/// `mesh.wgsl`'s and `line.wgsl`'s `Frame` uniform.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FrameUniforms {
    /// View-projection, column-major.
    pub view_proj: [f32; 16],
    /// Camera position, mm (w unused).
    pub eye: [f32; 4],
    /// Target size in pixels (z, w unused).
    pub viewport: [f32; 4],
}

/// One mesh instance: a unit shape's transform and its look.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct MeshInstanceGpu {
    /// Unit shape → world, column-major.
    pub transform: [f32; 16],
    /// Linear RGB and roughness.
    pub color_roughness: [f32; 4],
}

/// One line segment, drawn as a screen-space quad.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct SegmentGpu {
    /// Start, mm, and the width in pixels.
    pub a_width: [f32; 4],
    /// End, mm (w unused).
    pub b: [f32; 4],
    /// Linear RGBA.
    pub color: [f32; 4],
}

// The shaders' strides.
const _: () = assert!(std::mem::size_of::<FrameUniforms>() == 96);
const _: () = assert!(std::mem::size_of::<MeshInstanceGpu>() == 80);
const _: () = assert!(std::mem::size_of::<SegmentGpu>() == 48);
