//! The machine as shapes: table with T-slots, jig plate and bores, ball holder and balls, the
//! base frame with its universal joints, the telescoping struts, the platform with its spherical
//! joints, and the spindle with tool holder.

use glam::{Mat4, Quat, Vec3};

use super::{
    Anchor, Label, LineStrip, Material, MeshInstance, Scene, SceneError, Shape, StripKind,
    StrutColouring, ViewState, segment_transform, sphere_transform, stroke_colour, v3,
};
use crate::measurement::ResolvedTest;
use crate::model::{KinematicParams, STRUTS, StrutModel};
use crate::study::Study;

const STEEL: Material = Material {
    color: [0.62, 0.64, 0.67],
    roughness: 0.35,
};
const DARK_STEEL: Material = Material {
    color: [0.18, 0.19, 0.21],
    roughness: 0.5,
};
const FRAME: Material = Material {
    color: [0.80, 0.80, 0.76],
    roughness: 0.6,
};
const TABLE: Material = Material {
    color: [0.30, 0.31, 0.33],
    roughness: 0.7,
};
const CHROME: Material = Material {
    color: [0.85, 0.86, 0.88],
    roughness: 0.15,
};
const BALL: Material = Material {
    color: [0.92, 0.92, 0.95],
    roughness: 0.08,
};
const HIGHLIGHT: Material = Material {
    color: [0.95, 0.45, 0.05],
    roughness: 0.5,
};
const ACCENT: Material = Material {
    color: [0.05, 0.30, 0.55],
    roughness: 0.45,
};

/// Ball radius as drawn (a 1/2" ball, slightly enlarged to read at machine scale), mm.
pub const BALL_RADIUS_MM: f32 = 9.0;
/// Outer tube length of a strut, mm: the inner rod's visible part is the rest.
pub const OUTER_TUBE_MM: f32 = 480.0;

fn push(scene: &mut Scene, shape: Shape, transform: Mat4, material: Material) {
    scene.meshes.push(MeshInstance {
        shape,
        transform,
        material,
    });
}

fn cube(scene: &mut Scene, center: Vec3, size: Vec3, material: Material) {
    push(
        scene,
        Shape::Cube,
        Mat4::from_scale_rotation_translation(size, Quat::IDENTITY, center),
        material,
    );
}

pub(super) fn add_machine(
    scene: &mut Scene,
    study: &Study,
    test: &ResolvedTest,
    params: &KinematicParams,
    view: &ViewState,
) -> Result<(), SceneError> {
    let machine = &study.machine;
    let plan = &study.plan;
    let jig = &plan.jig;
    let plate_half = (jig.size_mm / 2.0) as f32;
    let plate_t = jig.thickness_mm as f32;
    let base_z = machine.base_joints.iter().map(|q| q.z).fold(0.0, f64::max) as f32;

    // The real machine at this point of the circle: the controller (with this iteration's
    // model) commands the struts, the true machine realises them.
    let theta = f64::from(view.angle_deg).to_radians();
    let commanded = test.pose_at(plan.radius_mm, theta);
    let controller = StrutModel::new(machine, test.tool_length_mm, params);
    // Shown along a blind direction, the machine is the truth moved along it (magnified).
    let truth = match super::blind::shown_shift(study, view) {
        Some(shift) => KinematicParams::from_vector(&(study.scenario.truth.to_vector() + shift)),
        None => study.scenario.truth,
    };
    let real = StrutModel::real(
        machine,
        test.tool_length_mm,
        &truth,
        &study.scenario.platform_errors,
    );
    let lengths = controller.command(&commanded);
    let solution = real
        .realise(&lengths, &commanded)
        .map_err(|e| SceneError::Pose {
            test: test.name.clone(),
            angle_deg: view.angle_deg,
            reason: e.to_string(),
        })?;
    let pose = solution.pose;
    let tip = v3(&pose.position);
    let r = pose.rotation.matrix();
    let rot = Quat::from_mat3(&glam::Mat3::from_cols(
        v3(&r.column(0).into_owned()),
        v3(&r.column(1).into_owned()),
        v3(&r.column(2).into_owned()),
    ));
    let tool_axis = rot * Vec3::Z;
    let nose = tip + tool_axis * test.tool_length_mm as f32;

    if view.layers.jig {
        // Table: a slab with T-slots along X.
        let table_top = -plate_t;
        cube(
            scene,
            Vec3::new(0.0, 0.0, table_top - 60.0),
            Vec3::new(1500.0, 1100.0, 120.0),
            TABLE,
        );
        for k in -3..=3 {
            let y = k as f32 * 150.0;
            cube(
                scene,
                Vec3::new(0.0, y, table_top - 8.0),
                Vec3::new(1502.0, 22.0, 17.0),
                DARK_STEEL,
            );
        }
        // Jig plate and its bores, numbered.
        cube(
            scene,
            Vec3::new(0.0, 0.0, -plate_t / 2.0),
            Vec3::new(2.0 * plate_half, 2.0 * plate_half, plate_t),
            STEEL,
        );
        for bore in &jig.bores {
            let c = Vec3::new(bore.xy_mm[0] as f32, bore.xy_mm[1] as f32, 0.0);
            if bore.number == test.bore {
                // The selected test's bore: an orange ring around it.
                push(
                    scene,
                    Shape::Cylinder,
                    Mat4::from_scale_rotation_translation(
                        Vec3::new(24.0, 24.0, 0.8),
                        Quat::IDENTITY,
                        c - Vec3::Z * 0.5,
                    ),
                    HIGHLIGHT,
                );
            }
            push(
                scene,
                Shape::Cylinder,
                Mat4::from_scale_rotation_translation(
                    Vec3::new(13.0, 13.0, 1.2),
                    Quat::IDENTITY,
                    c - Vec3::Z * 1.0,
                ),
                DARK_STEEL,
            );
            if view.layers.labels {
                scene.labels.push(Label {
                    text: bore.number.to_string(),
                    anchor: Anchor::World(c + Vec3::new(32.0, -32.0, 2.0)),
                    size_px: 15.0,
                    color: [30, 30, 30, 255],
                    occlusion_margin_mm: Some(5.0),
                });
            }
        }
        // Holder in the test's bore, carrying the fixed ball (along a blind direction of a
        // conventional scheme, the ball is set under the spindle: it moves with the machine).
        let b = if view.blind.is_some() {
            super::blind::fixed_ball(test, view.scheme, &controller, &real)
        } else {
            test.center_mm
        };
        let ball = Vec3::new(b[0] as f32, b[1] as f32, b[2] as f32);
        push(
            scene,
            Shape::Cylinder,
            segment_transform(Vec3::new(ball.x, ball.y, -0.5), ball - Vec3::Z * 30.0, 12.0),
            ACCENT,
        );
        push(
            scene,
            Shape::Cone,
            segment_transform(ball - Vec3::Z * 31.0, ball - Vec3::Z * 4.0, 12.0),
            CHROME,
        );
        push(
            scene,
            Shape::Sphere,
            sphere_transform(ball, BALL_RADIUS_MM),
            BALL,
        );
        push(
            scene,
            Shape::Sphere,
            sphere_transform(tip, BALL_RADIUS_MM),
            BALL,
        );
        if view.layers.ballbar {
            push(
                scene,
                Shape::Cylinder,
                segment_transform(ball, tip, 3.5),
                Material {
                    color: [0.12, 0.12, 0.13],
                    roughness: 0.3,
                },
            );
            scene.lines.push(LineStrip {
                points: vec![ball, tip],
                color: [0.1, 0.1, 0.1, 1.0],
                width_px: 1.0,
                on_top: false,
                kind: StripKind::BallBar,
            });
        }
    }

    if view.layers.machine {
        let g = real.geometry;
        // Base frame: a ring of beams through the base joints, on four columns.
        let q: Vec<Vec3> = g.base.iter().map(v3).collect();
        let ring_z = base_z + 70.0;
        for i in 0..STRUTS {
            let a = q[i].truncate().extend(ring_z);
            let b = q[(i + 1) % STRUTS].truncate().extend(ring_z);
            let mid = (a + b) / 2.0;
            let d = b - a;
            let angle = d.y.atan2(d.x);
            push(
                scene,
                Shape::Cube,
                Mat4::from_scale_rotation_translation(
                    Vec3::new(d.length() + 60.0, 70.0, 70.0),
                    Quat::from_rotation_z(angle),
                    mid,
                ),
                FRAME,
            );
        }
        for (x, y) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
            let foot = Vec3::new(x * 620.0, y * 470.0, -plate_t - 120.0);
            let top = Vec3::new(x * 420.0, y * 340.0, ring_z);
            push(
                scene,
                Shape::Cube,
                Mat4::from_scale_rotation_translation(
                    Vec3::new(70.0, 70.0, (top - foot).length()),
                    Quat::from_rotation_arc(Vec3::Z, (top - foot).normalize()),
                    (top + foot) / 2.0,
                ),
                FRAME,
            );
        }
        // Struts: universal joint, outer tube, inner rod, spherical joint.
        let platform: Vec<Vec3> = g
            .platform
            .iter()
            .map(|p| v3(&(pose.position + pose.rotation * p)))
            .collect();
        for i in 0..STRUTS {
            let (a, b) = (q[i], platform[i]);
            let len = (b - a).length();
            let dir = (b - a) / len;
            let use_ = machine.stroke.use_fraction(f64::from(len)) as f32;
            let colour = match view.colouring {
                StrutColouring::StrokeUse => stroke_colour(use_),
                StrutColouring::LengthError => {
                    let e = (params.dl_mm[i].abs() * 1e3 / 200.0).min(1.0) as f32;
                    [0.55 + 0.40 * e, 0.55 - 0.15 * e, 0.58 - 0.48 * e]
                }
            };
            push(
                scene,
                Shape::Cube,
                Mat4::from_scale_rotation_translation(
                    Vec3::new(60.0, 60.0, 45.0),
                    Quat::from_rotation_arc(Vec3::Z, dir),
                    a,
                ),
                DARK_STEEL,
            );
            let outer_end = a + dir * OUTER_TUBE_MM.min(len - 40.0);
            push(
                scene,
                Shape::Cylinder,
                segment_transform(a + dir * 20.0, outer_end, 26.0),
                Material {
                    color: colour,
                    roughness: 0.4,
                },
            );
            push(
                scene,
                Shape::Cylinder,
                segment_transform(outer_end - dir * 30.0, b, 15.0),
                CHROME,
            );
            push(scene, Shape::Sphere, sphere_transform(b, 24.0), DARK_STEEL);
            if view.layers.labels {
                scene.labels.push(Label {
                    text: format!("{}", i + 1),
                    anchor: Anchor::World(a + dir * (OUTER_TUBE_MM * 0.55) + Vec3::Z * 5.0),
                    size_px: 14.0,
                    color: [255, 255, 255, 255],
                    // Inside its own outer tube (radius 26 mm).
                    occlusion_margin_mm: Some(35.0),
                });
            }
            scene.facts.strut_ends.push((a, b));
            scene.facts.strut_lengths.push(len);
            scene.facts.stroke_use.push(use_);
            scene.facts.strut_colors.push(colour);
        }
        // Platform: a hexagonal plate through the spherical joints, then the spindle.
        let plate_center = platform.iter().copied().sum::<Vec3>() / STRUTS as f32;
        push(
            scene,
            Shape::Cylinder,
            Mat4::from_scale_rotation_translation(
                Vec3::new(235.0, 235.0, 28.0),
                rot,
                plate_center - tool_axis * 14.0,
            ),
            FRAME,
        );
        push(
            scene,
            Shape::Cylinder,
            segment_transform(
                nose + tool_axis * 10.0,
                plate_center + tool_axis * 120.0,
                75.0,
            ),
            ACCENT,
        );
        push(
            scene,
            Shape::Cylinder,
            segment_transform(nose, nose + tool_axis * 12.0, 60.0),
            DARK_STEEL,
        );
        // Tool holder taper and the moving-ball stylus.
        push(
            scene,
            Shape::Cone,
            segment_transform(nose, nose - tool_axis * 45.0, 32.0),
            CHROME,
        );
        push(
            scene,
            Shape::Cylinder,
            segment_transform(nose - tool_axis * 40.0, tip, 6.0),
            CHROME,
        );
    }
    scene.bounds = (
        Vec3::new(-750.0, -550.0, -plate_t - 120.0),
        Vec3::new(750.0, 550.0, base_z + 110.0),
    );
    Ok(())
}
