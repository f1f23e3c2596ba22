//! The workspace accuracy map in the 3D view: a flat tile at each grid position of the map, on
//! the planes through the Z range, coloured by the worst over the plan's tools and orientations
//! there, from pale yellow (zero) to dark red (the top of the map's scale, its largest value
//! rounded up), by the zeroed tip error of the scheme's model or the ±1σ for measured data; its
//! scale and the values' span in the legend.

use glam::{Mat4, Quat, Vec2, Vec3};

use super::{Anchor, Label, Material, MeshInstance, Scene, Shape, ViewState};
use crate::study::Study;

/// Tile side, mm (the grid is 75 mm apart on the built-in machine).
const TILE_MM: f32 = 46.0;

/// Adds the tiles and their legend line.
pub fn add_workspace(scene: &mut Scene, study: &Study, view: &ViewState) {
    let Some(map) = crate::report::json::workspace_of(study, view.scheme) else {
        return;
    };
    let measured = study.measured.is_some();
    let (Some((low, top)), Some(scale)) =
        (map.shown_range_um(measured), map.colour_scale_um(measured))
    else {
        return;
    };
    // A tile per grid position: the largest over the plan's tools and orientations there.
    for (xyz, v) in map.worst_per_position(measured) {
        let c = Vec3::new(xyz[0] as f32, xyz[1] as f32, xyz[2] as f32);
        scene.meshes.push(MeshInstance {
            shape: Shape::Cube,
            transform: Mat4::from_scale_rotation_translation(
                Vec3::new(TILE_MM, TILE_MM, 3.0),
                Quat::IDENTITY,
                c,
            ),
            material: Material {
                color: heat_srgb((v / scale) as f32).map(|c| c.powf(2.2)),
                roughness: 0.9,
            },
        });
    }
    if view.layers.labels {
        scene.labels.push(Label {
            text: format!(
                "workspace {} (work offset zeroed, worst over tools and A/B): 0 µm (pale) → {} µm (dark red); the tiles span {:.1}–{:.1} µm",
                if measured { "±1σ" } else { "tip error" },
                scale,
                low,
                top
            ),
            anchor: Anchor::Screen(Vec2::new(16.0, 100.0)),
            size_px: 15.0,
            color: [70, 74, 80, 255],
            occlusion_margin_mm: None,
        });
    }
}

/// The colour of `t` (0 → pale yellow, 0.5 → orange, 1 → dark red) on a map's scale from
/// zero, sRGB 0–1: one hue rising, as a magnitude reads (a map from blue to red reads as a
/// sign). The workspace tiles and the Workspace tab share it.
pub fn heat_srgb(t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f32, b: f32, u: f32| a + (b - a) * u;
    let (from, to, u) = if t < 0.5 {
        ([0.99, 0.92, 0.55], [0.95, 0.55, 0.15], t * 2.0)
    } else {
        ([0.95, 0.55, 0.15], [0.55, 0.04, 0.08], (t - 0.5) * 2.0)
    };
    [
        lerp(from[0], to[0], u),
        lerp(from[1], to[1], u),
        lerp(from[2], to[2], u),
    ]
}
