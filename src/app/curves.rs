//! Plot curves drawn by the renderer's stroke pipeline inside egui's pass: an egui_plot item
//! (legend entry, hiding, bounds and hover as for a `Line`) whose pixels come from
//! `render::Strokes` instead of egui's feathered triangle strips, which a software rasteriser
//! shades several times over along every curve, every frame. The 3D view's legend panels are
//! drawn by the same pipeline (egui's general shader costs several times more a pixel).

use std::ops::RangeInclusive;
use std::sync::Arc;

use egui::Color32;
use egui_plot::{PlotBounds, PlotGeometry, PlotItem, PlotItemBase, PlotPoint, PlotTransform};

use crate::render::{RenderContext, Segment2d, StrokeBatch, Strokes};

/// The device and the stroke pipeline for egui's target format.
pub struct CurveGpu {
    device: wgpu::Device,
    strokes: Strokes,
}

impl CurveGpu {
    /// For egui's pass on `ctx`'s device, drawing into `format`.
    pub fn new(ctx: &RenderContext, format: wgpu::TextureFormat) -> Self {
        Self {
            device: ctx.device.clone(),
            strokes: Strokes::new(ctx, format),
        }
    }
}

/// One curve of a plot.
pub struct Curve {
    base: PlotItemBase,
    points: Vec<PlotPoint>,
    bounds: PlotBounds,
    color: Color32,
    width: f32,
    hover: bool,
    gpu: Option<Arc<CurveGpu>>,
}

impl Curve {
    /// A curve through `points`, drawn by `gpu` (by egui where there is none).
    pub fn new(
        name: impl Into<String>,
        points: impl IntoIterator<Item = [f64; 2]>,
        gpu: Option<Arc<CurveGpu>>,
    ) -> Self {
        let points: Vec<PlotPoint> = points.into_iter().map(PlotPoint::from).collect();
        let mut bounds = PlotBounds::NOTHING;
        for p in &points {
            bounds.extend_with(p);
        }
        Self {
            base: PlotItemBase::new(name.into()),
            points,
            bounds,
            color: Color32::GRAY,
            width: 1.0,
            hover: true,
            gpu,
        }
    }

    /// Its colour.
    pub fn color(mut self, color: Color32) -> Self {
        self.color = color;
        self
    }

    /// Its width, points.
    pub fn width(mut self, width: f32) -> Self {
        self.width = width;
        self
    }

    /// Whether hovering it shows the nearest point.
    pub fn allow_hover(mut self, hover: bool) -> Self {
        self.hover = hover;
        self
    }
}

/// `segments` (in window pixels) drawn by `gpu` inside `clip`, as one shape of egui's; none
/// when there are none.
pub fn strokes_shape(
    ui: &egui::Ui,
    gpu: &Arc<CurveGpu>,
    clip: egui::Rect,
    segments: &[Segment2d],
) -> Option<egui::Shape> {
    let window = ui.ctx().viewport_rect().size() * ui.ctx().pixels_per_point();
    let batch = gpu
        .strokes
        .upload(&gpu.device, segments, [window.x, window.y])?;
    let paint = CurvePaint {
        gpu: gpu.clone(),
        batch,
    };
    Some(egui::Shape::Callback(
        eframe::egui_wgpu::Callback::new_paint_callback(clip, paint),
    ))
}

/// The paint callback of one batch of strokes.
struct CurvePaint {
    gpu: Arc<CurveGpu>,
    batch: StrokeBatch,
}

impl eframe::egui_wgpu::CallbackTrait for CurvePaint {
    fn paint(
        &self,
        info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        _resources: &eframe::egui_wgpu::CallbackResources,
    ) {
        // The segments are in window pixels; egui's scissor still clips them to the plot. The
        // viewport is the target's own size (which the window's size in points times the
        // scale may exceed by a rounding, and a viewport must not).
        let [w, h] = info.screen_size_px;
        render_pass.set_viewport(0.0, 0.0, w as f32, h as f32, 0.0, 1.0);
        self.gpu.strokes.draw(render_pass, &self.batch);
    }
}

impl PlotItem for Curve {
    fn shapes(&self, ui: &egui::Ui, transform: &PlotTransform, shapes: &mut Vec<egui::Shape>) {
        // Hovering the legend entry highlights the curve, as egui_plot does for its lines.
        let width = if self.highlighted() {
            self.width * 2.0
        } else {
            self.width
        };
        let screen: Vec<egui::Pos2> = self
            .points
            .iter()
            .map(|p| transform.position_from_point(p))
            .collect();
        let Some(gpu) = &self.gpu else {
            shapes.push(egui::Shape::line(
                screen,
                egui::Stroke::new(width, self.color),
            ));
            return;
        };
        let ppp = ui.ctx().pixels_per_point();
        let color = self.color.to_srgba_unmultiplied();
        let segments: Vec<Segment2d> = screen
            .windows(2)
            .map(|w| Segment2d {
                a: [w[0].x * ppp, w[0].y * ppp],
                b: [w[1].x * ppp, w[1].y * ppp],
                width_px: width * ppp,
                color,
                square_ends: false,
            })
            .collect();
        shapes.extend(strokes_shape(ui, gpu, *transform.frame(), &segments));
    }

    fn initialize(&mut self, _x_range: RangeInclusive<f64>) {}

    fn color(&self) -> Color32 {
        self.color
    }

    fn allow_hover(&self) -> bool {
        self.hover
    }

    fn geometry(&self) -> PlotGeometry<'_> {
        PlotGeometry::Points(&self.points)
    }

    fn bounds(&self) -> PlotBounds {
        self.bounds
    }

    fn base(&self) -> &PlotItemBase {
        &self.base
    }

    fn base_mut(&mut self) -> &mut PlotItemBase {
        &mut self.base
    }
}
