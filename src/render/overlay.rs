//! Text and legend rectangles rasterised on the CPU into an RGBA image of the target's size,
//! which the renderer blends over the scene: the legends on a light background, world labels
//! only where no shape hides their anchor, and the axis triad in the bottom-right corner.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use glam::{Vec2, Vec3};

use crate::scene::{Anchor, Camera, Scene, legend_panels, triad_axes, triad_origin, visible_from};

/// The font shipped in `assets/fonts` (DejaVu Sans, Bitstream Vera licence).
pub const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Keeps the parsed font between frames.
pub struct OverlayRaster {
    font: Option<FontRef<'static>>,
}

impl Default for OverlayRaster {
    fn default() -> Self {
        Self::new()
    }
}

impl OverlayRaster {
    /// Parses the built-in font.
    pub fn new() -> Self {
        Self {
            font: FontRef::try_from_slice(FONT).ok(),
        }
    }

    /// Width in pixels of `text` at `size_px`.
    pub fn text_width(&self, text: &str, size_px: f32) -> f32 {
        let Some(font) = &self.font else { return 0.0 };
        let f = font.as_scaled(PxScale::from(size_px));
        let mut w = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let g = f.glyph_id(c);
            if let Some(p) = prev {
                w += f.kern(p, g);
            }
            w += f.h_advance(g);
            prev = Some(g);
        }
        w
    }

    /// Straight-alpha sRGB RGBA bytes of the overlay.
    pub fn rasterise(&mut self, scene: &Scene, size: Vec2, camera: &Camera) -> Vec<u8> {
        let project = |p: Vec3| camera.project(p, size);
        let (w, h) = (size.x as usize, size.y as usize);
        let mut img = vec![0u8; w * h * 4];
        self.legend_backgrounds(&mut img, scene, size);
        for r in &scene.rects {
            let y0 = if r.from_bottom {
                size.y - r.min.y - r.size.y
            } else {
                r.min.y
            };
            fill_rect(&mut img, w, h, r.min.x, y0, r.size.x, r.size.y, r.color);
        }
        let Some(font) = &self.font else { return img };
        for label in &scene.labels {
            let width = self.text_width(&label.text, label.size_px);
            let scaled = font.as_scaled(PxScale::from(label.size_px));
            let ascent = scaled.ascent();
            // Top-left of the text box.
            let origin = match label.anchor {
                Anchor::Screen(p) => Some(p),
                Anchor::ScreenBottom(p) => Some(Vec2::new(p.x, size.y - p.y - label.size_px)),
                Anchor::World(p) => {
                    project(p).map(|c| c - Vec2::new(width / 2.0, label.size_px / 2.0))
                }
            };
            let Some(origin) = origin else { continue };
            if let (Anchor::World(p), Some(margin)) = (label.anchor, label.occlusion_margin_mm)
                && !visible_from(scene, camera.eye, p, margin)
            {
                continue;
            }
            // A soft light halo under dark text (dark under light) keeps it legible over
            // any part of the machine.
            let lum =
                u32::from(label.color[0]) + u32::from(label.color[1]) + u32::from(label.color[2]);
            let halo = if lum < 384 {
                [255, 255, 255, 200]
            } else {
                [20, 20, 20, 200]
            };
            for (offset, color) in [
                (Vec2::new(-1.0, 0.0), halo),
                (Vec2::new(1.0, 0.0), halo),
                (Vec2::new(0.0, -1.0), halo),
                (Vec2::new(0.0, 1.0), halo),
                (Vec2::ZERO, label.color),
            ] {
                let mut x = origin.x + offset.x;
                let baseline = origin.y + offset.y + ascent;
                let mut prev = None;
                for c in label.text.chars() {
                    let id = scaled.glyph_id(c);
                    if let Some(p) = prev {
                        x += scaled.kern(p, id);
                    }
                    let glyph = id
                        .with_scale_and_position(PxScale::from(label.size_px), point(x, baseline));
                    x += scaled.h_advance(id);
                    prev = Some(id);
                    let Some(outline) = font.outline_glyph(glyph) else {
                        continue;
                    };
                    let b = outline.px_bounds();
                    outline.draw(|gx, gy, coverage| {
                        let px = b.min.x as i64 + i64::from(gx);
                        let py = b.min.y as i64 + i64::from(gy);
                        blend(&mut img, w, h, px, py, color, coverage);
                    });
                }
            }
        }
        if scene.triad {
            self.triad(&mut img, size, camera);
        }
        img
    }

    /// A light panel under each screen legend (the title lines at the top left, the legend at
    /// the bottom left), so that the picture behind does not run through the text.
    fn legend_backgrounds(&self, img: &mut [u8], scene: &Scene, size: Vec2) {
        let (w, h) = (size.x as usize, size.y as usize);
        for (lo, hi) in legend_panels(scene, size, &|t, s| self.text_width(t, s)) {
            fill_rect(
                img,
                w,
                h,
                lo.x,
                lo.y,
                hi.x - lo.x,
                hi.y - lo.y,
                [255, 255, 255, 190],
            );
        }
    }

    /// The axis triad in the bottom-right corner, turned with the camera.
    fn triad(&self, img: &mut [u8], size: Vec2, camera: &Camera) {
        let (w, h) = (size.x as usize, size.y as usize);
        let (origin, half) = triad_origin(size);
        fill_rect(
            img,
            w,
            h,
            origin.x - half,
            origin.y - half,
            2.0 * half,
            2.0 * half,
            [255, 255, 255, 150],
        );
        for axis in triad_axes(camera) {
            draw_line(img, w, h, origin, origin + axis.tip, 3.0, axis.color);
            let Some(font) = &self.font else { continue };
            let at = origin + axis.tip * 1.3 - Vec2::new(5.0, 7.0);
            let scaled = font.as_scaled(PxScale::from(14.0));
            let glyph = scaled
                .glyph_id(axis.name.chars().next().unwrap_or('?'))
                .with_scale_and_position(PxScale::from(14.0), point(at.x, at.y + scaled.ascent()));
            if let Some(outline) = font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    let px = b.min.x as i64 + i64::from(gx);
                    let py = b.min.y as i64 + i64::from(gy);
                    blend(img, w, h, px, py, axis.color, coverage);
                });
            }
        }
    }
}

/// A line `width` px wide from `a` to `b`, its edges anti-aliased by distance.
fn draw_line(img: &mut [u8], w: usize, h: usize, a: Vec2, b: Vec2, width: f32, c: [u8; 4]) {
    let lo = a.min(b) - Vec2::splat(width);
    let hi = a.max(b) + Vec2::splat(width);
    let ab = b - a;
    let len2 = ab.length_squared().max(1e-6);
    for y in lo.y.floor() as i64..=hi.y.ceil() as i64 {
        for x in lo.x.floor() as i64..=hi.x.ceil() as i64 {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
            let dist = (p - (a + ab * t)).length();
            let coverage = (width / 2.0 + 0.5 - dist).clamp(0.0, 1.0);
            if coverage > 0.0 {
                blend(img, w, h, x, y, c, coverage);
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn fill_rect(img: &mut [u8], w: usize, h: usize, x: f32, y: f32, sw: f32, sh: f32, c: [u8; 4]) {
    let x0 = x.round().max(0.0) as i64;
    let y0 = y.round().max(0.0) as i64;
    let x1 = ((x + sw).round() as i64).min(w as i64);
    let y1 = ((y + sh).round() as i64).min(h as i64);
    for py in y0..y1 {
        for px in x0..x1 {
            blend(img, w, h, px, py, c, 1.0);
        }
    }
}

/// Source-over in straight alpha (sRGB bytes; good enough for text edges).
fn blend(img: &mut [u8], w: usize, h: usize, x: i64, y: i64, c: [u8; 4], coverage: f32) {
    if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
        return;
    }
    let i = (y as usize * w + x as usize) * 4;
    let sa = f32::from(c[3]) / 255.0 * coverage.clamp(0.0, 1.0);
    let da = f32::from(img[i + 3]) / 255.0;
    let oa = sa + da * (1.0 - sa);
    if oa <= 0.0 {
        return;
    }
    for k in 0..3 {
        let s = f32::from(c[k]);
        let d = f32::from(img[i + k]);
        img[i + k] = ((s * sa + d * da * (1.0 - sa)) / oa).round() as u8;
    }
    img[i + 3] = (oa * 255.0).round() as u8;
}
