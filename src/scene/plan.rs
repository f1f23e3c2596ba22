//! A designed plan on the jig in the 3D view: every candidate ball position (bore × holder
//! height) as a small grey ball, and each chosen test as an arrow along its tool axis from its
//! fixed ball, coloured by its Z level.

use glam::Vec3;

use super::{Material, MeshInstance, Scene, Shape, segment_transform, sphere_transform};
use crate::measurement::TestPlan;
use crate::measurement::plan::TestSpec;
use crate::model::Pose;

/// One chosen test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanMark {
    /// Its fixed ball, mm.
    pub ball: Vec3,
    /// Its tool axis (unit, from the ball towards the spindle).
    pub axis: Vec3,
    /// Its Z level.
    pub level: u32,
}

/// What the picture draws of a design.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanOverlay {
    /// The chosen tests.
    pub chosen: Vec<PlanMark>,
    /// Every distinct candidate ball position, mm.
    pub candidates: Vec<Vec3>,
}

/// The overlay of `plan`'s tests among `candidates`.
pub fn overlay_of(plan: &TestPlan, candidates: &[TestSpec]) -> PlanOverlay {
    let mark = |t: &TestSpec| {
        let r = plan.resolve_spec(t)?;
        let c = r.center_mm;
        let pose = Pose::from_xyz_abc_deg(c, [t.a_deg, t.b_deg, 0.0]);
        let z = pose.rotation * nalgebra::Vector3::z();
        Some(PlanMark {
            ball: Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
            axis: Vec3::new(z.x as f32, z.y as f32, z.z as f32),
            level: t.z_level,
        })
    };
    let mut balls: Vec<Vec3> = Vec::new();
    for m in candidates.iter().filter_map(mark) {
        if !balls.iter().any(|b| b.distance(m.ball) < 1e-3) {
            balls.push(m.ball);
        }
    }
    PlanOverlay {
        chosen: plan.tests.iter().filter_map(mark).collect(),
        candidates: balls,
    }
}

/// Linear RGB of Z levels 1, 2, 3.
const LEVELS: [[f32; 3]; 3] = [[0.02, 0.19, 0.58], [0.79, 0.26, 0.01], [0.40, 0.02, 0.30]];

/// Adds the overlay's shapes.
pub fn add_plan(scene: &mut Scene, overlay: &PlanOverlay) {
    let grey = Material {
        color: [0.35, 0.35, 0.37],
        roughness: 0.6,
    };
    for b in &overlay.candidates {
        scene.meshes.push(MeshInstance {
            shape: Shape::Sphere,
            transform: sphere_transform(*b, 7.0),
            material: grey,
        });
    }
    for m in &overlay.chosen {
        let material = Material {
            color: LEVELS[(m.level.max(1) as usize - 1).min(2)],
            roughness: 0.4,
        };
        let shaft_end = m.ball + m.axis * 110.0;
        scene.meshes.push(MeshInstance {
            shape: Shape::Cylinder,
            transform: segment_transform(m.ball, shaft_end, 4.0),
            material,
        });
        scene.meshes.push(MeshInstance {
            shape: Shape::Cone,
            transform: segment_transform(shaft_end, shaft_end + m.axis * 30.0, 11.0),
            material,
        });
        scene.meshes.push(MeshInstance {
            shape: Shape::Sphere,
            transform: sphere_transform(m.ball, 11.0),
            material,
        });
    }
}
