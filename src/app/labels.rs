//! The 3D view's text and legends, drawn over its picture in the window: egui lays out and
//! draws the text in the window's own font, and the renderer's stroke pipeline the light
//! panels under the legends (egui's general shader costs a software rasteriser several times
//! more a pixel).

use glam::Vec2;

use crate::scene::Camera;

/// The scene's text and legend swatches, drawn by egui over the 3D picture, on light panels
/// drawn by `gpu` (by egui where there is none).
pub(super) fn paint_labels(
    ui: &egui::Ui,
    rect: egui::Rect,
    scene: &crate::scene::Scene,
    camera: &Camera,
    gpu: Option<std::sync::Arc<super::curves::CurveGpu>>,
) {
    use crate::scene::Anchor;
    let painter = ui.painter_at(rect);
    let size = Vec2::new(rect.width(), rect.height());
    let colour = |c: [u8; 4]| egui::Color32::from_rgba_unmultiplied(c[0], c[1], c[2], c[3]);
    let font_of = |size_px: f32| egui::FontId::proportional(size_px * 0.85);
    // The legends on a light panel, measured in the window's own font.
    let measure = |text: &str, size_px: f32| {
        ui.fonts_mut(|f| {
            f.layout_no_wrap(text.to_string(), font_of(size_px), egui::Color32::WHITE)
                .size()
                .x
        })
    };
    let mut panels: Vec<(egui::Rect, [u8; 4])> = crate::scene::legend_panels(scene, size, &measure)
        .into_iter()
        .map(|(lo, hi)| {
            let min = rect.min + egui::vec2(lo.x, lo.y);
            (
                egui::Rect::from_min_max(min, rect.min + egui::vec2(hi.x, hi.y)),
                [255, 255, 255, 190],
            )
        })
        .collect();
    let triad = scene.triad.then(|| crate::scene::triad_origin(size));
    if let Some((origin, half)) = triad {
        let o = rect.min + egui::vec2(origin.x, origin.y);
        panels.push((
            egui::Rect::from_center_size(o, egui::vec2(2.0 * half, 2.0 * half)),
            [255, 255, 255, 150],
        ));
    }
    paint_panels(ui, &painter, rect, &panels, gpu.as_ref());
    for r in &scene.rects {
        let y = if r.from_bottom {
            rect.max.y - r.min.y - r.size.y
        } else {
            rect.min.y + r.min.y
        };
        painter.rect_filled(
            egui::Rect::from_min_size(
                egui::pos2(rect.min.x + r.min.x, y),
                egui::vec2(r.size.x, r.size.y),
            ),
            0.0,
            colour(r.color),
        );
    }
    for label in &scene.labels {
        let font = font_of(label.size_px);
        // A label on the machine is hidden where the machine stands in front of it.
        if let (Anchor::World(p), Some(margin)) = (label.anchor, label.occlusion_margin_mm)
            && !crate::scene::visible_from(scene, camera.eye, p, margin)
        {
            continue;
        }
        let (pos, align) = match label.anchor {
            Anchor::World(p) => match camera.project(p, size) {
                Some(q) => (rect.min + egui::vec2(q.x, q.y), egui::Align2::CENTER_CENTER),
                None => continue,
            },
            Anchor::Screen(p) => (rect.min + egui::vec2(p.x, p.y), egui::Align2::LEFT_TOP),
            Anchor::ScreenBottom(p) => (
                egui::pos2(rect.min.x + p.x, rect.max.y - p.y),
                egui::Align2::LEFT_BOTTOM,
            ),
        };
        // Numbers on the machine get a halo against whatever is behind them; the title and
        // legend sit on the plain background and do without (each copy of a text is paid for
        // pixel by pixel on a software rasteriser).
        if matches!(label.anchor, Anchor::World(_)) {
            let lum: u32 = label.color[..3].iter().map(|v| u32::from(*v)).sum();
            let halo = if lum < 384 {
                egui::Color32::from_rgba_unmultiplied(255, 255, 255, 190)
            } else {
                egui::Color32::from_rgba_unmultiplied(20, 20, 20, 190)
            };
            for d in [
                egui::vec2(-1.0, 0.0),
                egui::vec2(1.0, 0.0),
                egui::vec2(0.0, -1.0),
                egui::vec2(0.0, 1.0),
            ] {
                painter.text(pos + d, align, &label.text, font.clone(), halo);
            }
        }
        painter.text(pos, align, &label.text, font, colour(label.color));
    }
    if let Some((origin, _)) = triad {
        let o = rect.min + egui::vec2(origin.x, origin.y);
        for axis in crate::scene::triad_axes(camera) {
            let tip = o + egui::vec2(axis.tip.x, axis.tip.y);
            painter.line_segment([o, tip], egui::Stroke::new(3.0, colour(axis.color)));
            painter.text(
                o + egui::vec2(axis.tip.x, axis.tip.y) * 1.3,
                egui::Align2::CENTER_CENTER,
                axis.name,
                egui::FontId::proportional(13.0),
                colour(axis.color),
            );
        }
    }
}

/// Light panels under the legends, clipped to `clip`: one batch of `gpu`'s rectangles, or
/// egui's where there is no `gpu`.
fn paint_panels(
    ui: &egui::Ui,
    painter: &egui::Painter,
    clip: egui::Rect,
    panels: &[(egui::Rect, [u8; 4])],
    gpu: Option<&std::sync::Arc<super::curves::CurveGpu>>,
) {
    let Some(gpu) = gpu else {
        for (r, [red, green, blue, alpha]) in panels {
            let colour = egui::Color32::from_rgba_unmultiplied(*red, *green, *blue, *alpha);
            painter.rect_filled(*r, 0.0, colour);
        }
        return;
    };
    let ppp = ui.ctx().pixels_per_point();
    let rects: Vec<crate::render::Segment2d> = panels
        .iter()
        .map(|(r, colour)| {
            let (min, max) = (r.min * ppp, r.max * ppp);
            crate::render::Segment2d::rect([min.x, min.y], [max.x, max.y], *colour)
        })
        .collect();
    if let Some(shape) = super::curves::strokes_shape(ui, gpu, clip, &rects) {
        painter.add(shape);
    }
}
