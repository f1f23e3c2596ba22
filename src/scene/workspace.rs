//! The workspace accuracy map in the 3D view: a flat tile at each grid position of the map, on
//! the planes through the Z range, coloured by the worst over the plan's tools and orientations
//! there, from blue (the smallest zeroed tip error of the scheme's model) to red (the largest),
//! or by the ±1σ for measured data; its range in the legend.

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
    let Some((low, top)) = map.shown_range_um(measured) else {
        return;
    };
    let span = (top - low).max(1e-6);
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
                color: heat_srgb(((v - low) / span) as f32).map(|c| c.powf(2.2)),
                roughness: 0.9,
            },
        });
    }
    if view.layers.labels {
        scene.labels.push(Label {
            text: format!(
                "workspace {} (work offset zeroed, worst over tools and A/B): {:.1} µm (blue) → {:.1} µm (red)",
                if measured { "±1σ" } else { "tip error" },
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

/// The colour of `t` (0 → blue, 0.5 → yellow, 1 → red) on a map's scale, sRGB 0–1: the
/// workspace tiles and the Workspace tab share it.
pub fn heat_srgb(t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f32, b: f32, u: f32| a + (b - a) * u;
    if t < 0.5 {
        let u = t * 2.0;
        [
            lerp(0.16, 0.94, u),
            lerp(0.35, 0.82, u),
            lerp(0.86, 0.16, u),
        ]
    } else {
        let u = (t - 0.5) * 2.0;
        [
            lerp(0.94, 0.82, u),
            lerp(0.82, 0.16, u),
            lerp(0.16, 0.12, u),
        ]
    }
}
