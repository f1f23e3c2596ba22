//! The demo's story as frames for a web page or a slide (`snapshot --animate demo`): each step
//! the 3D view with its caption beside the polar plot at the test's one scale, as the app's
//! demo shows it, drawn headless on one device, with how long each is held.

use std::sync::Arc;

use super::plot_image::{PlotError, PlotKind, PlotPainter, PlotRequest};
use crate::render::{AdapterChoice, RenderContext};
use crate::report::demo::story;
use crate::scene::{Camera, CameraPreset, ViewState, test_focus};
use crate::snapshot::Snapshotter;
use crate::study::Study;

/// The share of a frame's width the 3D view takes (the app's demo gives the plot 40 %).
const VIEW_SHARE: f32 = 0.6;

/// The story's frames at `size` (pixels), each with its hold in milliseconds.
pub fn demo_frames(
    study: Arc<Study>,
    size: (u32, u32),
    adapter: AdapterChoice,
) -> Result<Vec<(image::RgbaImage, u32)>, PlotError> {
    let steps = story(&study);
    if steps.is_empty() {
        return Err(PlotError::Request(
            "the study has no jig test to tell the demo's story with".into(),
        ));
    }
    let (w, h) = size;
    let view_w = ((w as f32 * VIEW_SHARE).round() as u32).max(64);
    let plot_w = w.saturating_sub(view_w).max(64);
    let gpu = RenderContext::headless(adapter)?;
    let mut shots = Snapshotter::on(gpu.clone());
    let mut plots = PlotPainter::on(gpu, study.clone());
    let mut frames = Vec::with_capacity(steps.len());
    for step in &steps {
        let view = ViewState {
            test: step.test.clone(),
            scheme: step.scheme,
            iteration: step.iteration,
            caption: Some(step.caption.clone()),
            ..ViewState::default()
        };
        let camera = Camera::preset(CameraPreset::Iso, test_focus(&study.plan, &step.test));
        let picture = shots
            .render(&study, &view, &camera, (view_w, h))
            .map_err(|e| PlotError::Request(e.to_string()))?;
        let plot = plots.render(&PlotRequest {
            kind: PlotKind::Polar,
            test: Some(step.test.clone()),
            scheme: step.scheme,
            iteration: step.iteration,
            size: (plot_w, h),
            dark: false,
            division_um: None,
            one_scale: true,
        })?;
        let mut frame =
            image::RgbaImage::from_pixel(view_w + plot_w, h, image::Rgba([248, 248, 248, 255]));
        image::imageops::replace(&mut frame, &picture, 0, 0);
        image::imageops::replace(&mut frame, &plot, i64::from(view_w), 0);
        frames.push((frame, (step.hold_s * 1000.0).round() as u32));
    }
    Ok(frames)
}
