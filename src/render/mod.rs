//! The wgpu renderer: a render context, lit meshes, pixel-width lines, a CPU-rasterised text
//! overlay, depth and 4× MSAA, drawing to any `wgpu::TextureView`; and an offscreen target with
//! readback to RGBA and PNG. Knows nothing of egui: the window and the headless snapshots share
//! every line of drawing code. One file per renderer (meshes, lines, the full-screen
//! background and text, 2D strokes, the blit), composed by [`SceneRenderer`]; the structs the
//! shaders read are in `gpu_types`, what the pipelines share in `pipeline`.

mod blit;
mod context;
mod fullscreen;
mod gpu_types;
mod line_renderer;
mod mesh_renderer;
mod meshes;
mod overlay;
mod pipeline;
mod scene_renderer;
mod strokes;
mod target;

pub use blit::Blit;
pub use context::{AdapterChoice, RenderContext, RenderError};
pub use meshes::Detail;
pub use overlay::{FONT, OverlayRaster};
pub use scene_renderer::{FrameTarget, SceneRenderer};
pub use strokes::{Segment2d, StrokeBatch, Strokes};
pub use target::{OffscreenTarget, encode_png, encode_png_compact, unpad_rows};

use crate::scene::{Camera, Scene};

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
