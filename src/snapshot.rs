//! Headless snapshots: a study state to PNG with no window, one image or many, and animated
//! GIFs of the circular motion or of the calibration iterations.

use std::path::{Path, PathBuf};

use crate::measurement::Scheme;
use crate::render::{
    AdapterChoice, OffscreenTarget, RenderContext, RenderError, SceneRenderer, encode_png,
    render_to_image,
};
use crate::scene::{self, Camera, IterationSel, SceneError, ViewState};
use crate::study::Study;

/// Why a snapshot failed.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    /// Rendering.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The state.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Writing a file.
    #[error("{path}: {reason}")]
    Write {
        /// File.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The animation has nothing to show for this state.
    #[error("{0}")]
    Nothing(String),
}

/// A device, the pipelines and a reusable target: render many images without setting up again.
pub struct Snapshotter {
    ctx: RenderContext,
    renderer: SceneRenderer,
    target: Option<OffscreenTarget>,
}

impl Snapshotter {
    /// Sets up rendering on an adapter of `choice`.
    pub fn new(choice: AdapterChoice) -> Result<Self, RenderError> {
        Ok(Self::on(RenderContext::headless(choice)?))
    }

    /// Sets up rendering on the device of `ctx`.
    pub fn on(ctx: RenderContext) -> Self {
        let renderer = SceneRenderer::new(&ctx, crate::render::COLOR_FORMAT);
        Self {
            ctx,
            renderer,
            target: None,
        }
    }

    /// The adapter in use.
    pub fn context(&self) -> &RenderContext {
        &self.ctx
    }

    /// Renders a built scene.
    pub fn render_scene(
        &mut self,
        scene: &scene::Scene,
        camera: &Camera,
        size: (u32, u32),
    ) -> Result<image::RgbaImage, RenderError> {
        render_to_image(
            &self.ctx,
            &mut self.renderer,
            &mut self.target,
            scene,
            camera,
            size,
        )
    }

    /// Builds and renders `view` of `study`.
    pub fn render(
        &mut self,
        study: &Study,
        view: &ViewState,
        camera: &Camera,
        size: (u32, u32),
    ) -> Result<image::RgbaImage, SnapshotError> {
        let scene = scene::build(study, view)?;
        Ok(self.render_scene(&scene, camera, size)?)
    }

    /// Renders and writes one PNG.
    pub fn write_png(
        &mut self,
        study: &Study,
        view: &ViewState,
        camera: &Camera,
        size: (u32, u32),
        path: &Path,
    ) -> Result<(), SnapshotError> {
        let image = self.render(study, view, camera, size)?;
        write_png(&image, path)
    }

    /// Frames of an animation: the machine going round the circle (`frames` positions), or the
    /// calibration iterations from the prior to the last (each held for a few frames).
    pub fn animation_frames(
        &mut self,
        study: &Study,
        view: &ViewState,
        camera: &Camera,
        size: (u32, u32),
        kind: Animation,
        frames: usize,
    ) -> Result<Vec<image::RgbaImage>, SnapshotError> {
        let mut out = Vec::new();
        match kind {
            Animation::Motion => {
                let n = frames.max(2);
                for k in 0..n {
                    let mut v = view.clone();
                    v.angle_deg = view.angle_deg + 360.0 * k as f32 / n as f32;
                    out.push(self.render(study, &v, camera, size)?);
                }
            }
            Animation::Blind => {
                let count = crate::scene::shown_directions(study, view.scheme).len();
                if count == 0 {
                    return Err(SnapshotError::Nothing(format!(
                        "--animate blind: {} identifies nothing, so it has no direction to show; \
                         choose conv-a, conv-b or proposed",
                        view.scheme
                    )));
                }
                let per = (frames / count).max(8);
                for d in 0..count {
                    for k in 0..per {
                        let phase = std::f32::consts::TAU * k as f32 / per as f32;
                        let mut v = view.clone();
                        v.blind = Some(crate::scene::BlindView {
                            direction: d,
                            amount: phase.sin(),
                        });
                        v.angle_deg = view.angle_deg + 360.0 * k as f32 / per as f32;
                        out.push(self.render(study, &v, camera, size)?);
                    }
                }
            }
            Animation::Iterations => {
                let iterations = study
                    .trace_view(view.scheme, &view.test, view.direction, IterationSel::Last)
                    .map_err(SceneError::from)?
                    .iterations;
                for i in 0..=iterations {
                    let mut v = view.clone();
                    v.iteration = IterationSel::Index(i);
                    let image = self.render(study, &v, camera, size)?;
                    // The result is held before the loop starts over: it is what is read.
                    let hold = if i == iterations { LAST_FRAME_HOLD } else { 3 };
                    for _ in 0..hold {
                        out.push(image.clone());
                    }
                }
            }
        }
        Ok(out)
    }
}

/// Frames the last iteration of an iterations animation is held for (three times the others).
pub const LAST_FRAME_HOLD: usize = 9;

/// What an animation shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Animation {
    /// The circular motion.
    Motion,
    /// The calibration iterations.
    Iterations,
    /// The machine moved along each blind direction of the scheme, then along the weakest one
    /// it sees, running round the circle.
    Blind,
}

/// Writes `image` as PNG, creating the folder.
pub fn write_png(image: &image::RgbaImage, path: &Path) -> Result<(), SnapshotError> {
    let fail = |reason: String| SnapshotError::Write {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = encode_png(image).map_err(|e| fail(e.to_string()))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| fail(e.to_string()))?;
    }
    std::fs::write(path, bytes).map_err(|e| fail(e.to_string()))
}

/// Writes `frames` as an endlessly looping GIF, `delay_ms` per frame.
pub fn write_gif(
    frames: Vec<image::RgbaImage>,
    delay_ms: u32,
    path: &Path,
) -> Result<(), SnapshotError> {
    write_gif_timed(frames.into_iter().map(|f| (f, delay_ms)).collect(), path)
}

/// Writes `frames` as an endlessly looping GIF, each held for its own milliseconds.
pub fn write_gif_timed(
    frames: Vec<(image::RgbaImage, u32)>,
    path: &Path,
) -> Result<(), SnapshotError> {
    use image::codecs::gif::{GifEncoder, Repeat};
    let fail = |reason: String| SnapshotError::Write {
        path: path.to_path_buf(),
        reason,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| fail(e.to_string()))?;
    }
    let file = std::fs::File::create(path).map_err(|e| fail(e.to_string()))?;
    let mut encoder = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 20);
    encoder
        .set_repeat(Repeat::Infinite)
        .map_err(|e| fail(e.to_string()))?;
    encoder
        .encode_frames(frames.into_iter().map(|(f, ms)| {
            image::Frame::from_parts(f, 0, 0, image::Delay::from_numer_denom_ms(ms, 1))
        }))
        .map_err(|e| fail(e.to_string()))
}

/// File name of one `--all` image.
pub fn all_file_name(test: &str, scheme: Scheme) -> String {
    format!("{test}-{}.png", scheme.key())
}
