//! Where the screen overlays go, for every renderer of them (the headless rasteriser and the
//! window's text painter): the light panels under the legends and the axis triad in the
//! bottom-right corner, turned with the camera.

use glam::{Vec2, Vec3};

use super::{Anchor, Camera, Scene};

/// Padding of a legend panel round its text, px.
const PANEL_PAD: f32 = 6.0;

/// The panels under the title lines (top left) and the legend (bottom left): `(top-left,
/// bottom-right)` in px from the picture's top-left corner. `text_width` measures a label.
pub fn legend_panels(
    scene: &Scene,
    size: Vec2,
    text_width: &dyn Fn(&str, f32) -> f32,
) -> Vec<(Vec2, Vec2)> {
    let mut boxes: [Option<(Vec2, Vec2)>; 2] = [None, None];
    let mut extend = |k: usize, lo: Vec2, hi: Vec2| {
        let b = boxes[k].get_or_insert((lo, hi));
        b.0 = b.0.min(lo);
        b.1 = b.1.max(hi);
    };
    for label in &scene.labels {
        let width = text_width(&label.text, label.size_px);
        let height = label.size_px * 1.25;
        match label.anchor {
            Anchor::Screen(p) => extend(0, p, p + Vec2::new(width, height)),
            Anchor::ScreenBottom(p) => {
                let top = size.y - p.y - label.size_px;
                extend(1, Vec2::new(p.x, top), Vec2::new(p.x + width, top + height));
            }
            Anchor::World(_) => {}
        }
    }
    for r in scene.rects.iter().filter(|r| r.from_bottom) {
        let top = size.y - r.min.y - r.size.y;
        extend(
            1,
            Vec2::new(r.min.x, top),
            Vec2::new(r.min.x + r.size.x, top + r.size.y),
        );
    }
    boxes
        .into_iter()
        .flatten()
        .map(|(lo, hi)| (lo - Vec2::splat(PANEL_PAD), hi + Vec2::splat(PANEL_PAD)))
        .collect()
}

/// One axis of the triad on screen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriadAxis {
    /// Its name.
    pub name: &'static str,
    /// sRGB colour.
    pub color: [u8; 4],
    /// The axis tip relative to the triad's origin, px (y down).
    pub tip: Vec2,
}

/// The triad's origin for a picture of `size`, px, and the half size of its panel.
pub fn triad_origin(size: Vec2) -> (Vec2, f32) {
    (Vec2::new(size.x - 64.0, size.y - 60.0), 52.0)
}

/// The world axes as `camera` sees them, the one pointing most away first (drawn first).
pub fn triad_axes(camera: &Camera) -> [TriadAxis; 3] {
    let forward = (camera.target - camera.eye).normalize_or_zero();
    let right = forward.cross(camera.up).normalize_or_zero();
    let up = right.cross(forward);
    let mut axes = [
        (Vec3::X, [200, 30, 30, 255], "X"),
        (Vec3::Y, [30, 140, 40, 255], "Y"),
        (Vec3::Z, [30, 60, 210, 255], "Z"),
    ];
    axes.sort_by(|a, b| b.0.dot(forward).total_cmp(&a.0.dot(forward)));
    axes.map(|(axis, color, name)| TriadAxis {
        name,
        color,
        tip: Vec2::new(axis.dot(right), -axis.dot(up)) * 36.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_the_front_z_points_up_x_right_and_y_away() {
        let camera = Camera {
            eye: Vec3::new(0.0, -1000.0, 0.0),
            target: Vec3::ZERO,
            up: Vec3::Z,
            fov_y_deg: 30.0,
        };
        let axes = triad_axes(&camera);
        // Y points straight away: drawn first, a dot.
        assert_eq!(axes[0].name, "Y");
        assert!(axes[0].tip.length() < 1e-3);
        let x = axes.iter().find(|a| a.name == "X").map(|a| a.tip);
        let z = axes.iter().find(|a| a.name == "Z").map(|a| a.tip);
        assert_eq!(x, Some(Vec2::new(36.0, 0.0)));
        assert_eq!(z, Some(Vec2::new(0.0, -36.0)));
    }
}
