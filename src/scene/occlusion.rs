//! Whether a point is seen from the eye past the scene's shapes: a label anchored in the world
//! is drawn only where its anchor is not behind the machine (the text is rasterised on the CPU
//! after the picture, with no depth buffer to test against). The shapes are unit primitives
//! under affine transforms, so a ray meets each one analytically in its own frame.

use glam::Vec3;

use super::{Scene, Shape};

/// Whether no shape of `scene` lies on the segment from `eye` to `anchor` farther than
/// `margin_mm` before the anchor (a label on a strut is inside the strut: its own tube, within
/// the margin, does not hide it).
pub fn visible_from(scene: &Scene, eye: Vec3, anchor: Vec3, margin_mm: f32) -> bool {
    let length = (anchor - eye).length();
    if length <= margin_mm {
        return true;
    }
    // The segment's parameter runs from 0 at the eye to 1 at the anchor, in every frame.
    let t_max = 1.0 - margin_mm / length;
    scene.meshes.iter().all(|m| {
        let inverse = m.transform.inverse();
        if !inverse.is_finite() {
            return true;
        }
        let o = inverse.transform_point3(eye);
        let d = inverse.transform_vector3(anchor - eye);
        first_hit(m.shape, o, d).is_none_or(|t| t > t_max)
    })
}

/// The smallest t ≥ 0 at which `o + t·d` is on or in the unit `shape`.
fn first_hit(shape: Shape, o: Vec3, d: Vec3) -> Option<f32> {
    match shape {
        Shape::Cube => slab(o, d, Vec3::splat(-0.5), Vec3::splat(0.5)),
        Shape::Sphere => {
            let (t0, t1) = quadratic(d.dot(d), 2.0 * o.dot(d), o.dot(o) - 1.0)?;
            entering(t0, t1)
        }
        Shape::Cylinder => {
            // Inside the infinite cylinder, then clipped to 0 ≤ z ≤ 1.
            let (a, b, c) = (
                d.x * d.x + d.y * d.y,
                2.0 * (o.x * d.x + o.y * d.y),
                o.x * o.x + o.y * o.y - 1.0,
            );
            let (r0, r1) = if a.abs() < 1e-12 {
                if c > 0.0 {
                    return None;
                }
                (f32::NEG_INFINITY, f32::INFINITY)
            } else {
                quadratic(a, b, c)?
            };
            let (z0, z1) = z_range(o.z, d.z)?;
            entering(r0.max(z0), r1.min(z1)).filter(|_| r0.max(z0) <= r1.min(z1))
        }
        Shape::Cone => {
            // x² + y² = (1 − z)² for 0 ≤ z ≤ 1: test the samples of the segment in z against
            // the radius there (a cone is small: an arrow head).
            let (z0, z1) = z_range(o.z, d.z)?;
            // Only the segment itself matters (t ≤ 1 is the anchor).
            let (lo, hi) = (z0.max(0.0), z1.min(1.0));
            if lo > hi {
                return None;
            }
            const STEPS: usize = 32;
            (0..=STEPS)
                .map(|k| lo + (hi - lo) * k as f32 / STEPS as f32)
                .find(|&t| {
                    let p = o + d * t;
                    p.x * p.x + p.y * p.y <= (1.0 - p.z).max(0.0).powi(2)
                })
        }
    }
}

/// The parameter range in which `o_z + t·d_z` lies in [0, 1].
fn z_range(oz: f32, dz: f32) -> Option<(f32, f32)> {
    if dz.abs() < 1e-12 {
        return (0.0..=1.0)
            .contains(&oz)
            .then_some((f32::NEG_INFINITY, f32::INFINITY));
    }
    let (a, b) = ((0.0 - oz) / dz, (1.0 - oz) / dz);
    Some((a.min(b), a.max(b)))
}

/// The entry of an interval [t0, t1] met at t ≥ 0 (0 when the eye is inside it).
fn entering(t0: f32, t1: f32) -> Option<f32> {
    if t1 < 0.0 || t0 > t1 {
        None
    } else {
        Some(t0.max(0.0))
    }
}

fn quadratic(a: f32, b: f32, c: f32) -> Option<(f32, f32)> {
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 || a == 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let (t0, t1) = ((-b - s) / (2.0 * a), (-b + s) / (2.0 * a));
    Some((t0.min(t1), t0.max(t1)))
}

fn slab(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> Option<f32> {
    let (mut t0, mut t1) = (f32::NEG_INFINITY, f32::INFINITY);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
        } else {
            let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    entering(t0, t1)
}

#[cfg(test)]
mod tests {
    use glam::{Mat4, Vec3};

    use super::visible_from;
    use crate::scene::{Material, MeshInstance, Scene, Shape};

    fn scene_with(shape: Shape, transform: Mat4) -> Scene {
        let mut s = Scene::default();
        s.meshes.push(MeshInstance {
            shape,
            transform,
            material: Material {
                color: [0.5; 3],
                roughness: 0.5,
            },
        });
        s
    }

    #[test]
    fn a_shape_between_the_eye_and_the_anchor_hides_it_and_one_beside_does_not() {
        let eye = Vec3::new(0.0, -1000.0, 0.0);
        let anchor = Vec3::ZERO;
        for shape in [Shape::Cube, Shape::Sphere, Shape::Cylinder, Shape::Cone] {
            // A 100 mm shape halfway, on the line of sight.
            let between = scene_with(
                shape,
                Mat4::from_scale_rotation_translation(
                    Vec3::splat(100.0),
                    glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
                    Vec3::new(0.0, -500.0, 0.0),
                ),
            );
            assert!(!visible_from(&between, eye, anchor, 5.0), "{shape:?}");
            // The same shape 400 mm aside.
            let aside = scene_with(
                shape,
                Mat4::from_scale_rotation_translation(
                    Vec3::splat(100.0),
                    glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
                    Vec3::new(400.0, -500.0, 0.0),
                ),
            );
            assert!(visible_from(&aside, eye, anchor, 5.0), "{shape:?}");
            // Behind the anchor.
            let behind = scene_with(
                shape,
                Mat4::from_scale_rotation_translation(
                    Vec3::splat(100.0),
                    glam::Quat::IDENTITY,
                    Vec3::new(0.0, 500.0, 0.0),
                ),
            );
            assert!(visible_from(&behind, eye, anchor, 5.0), "{shape:?}");
        }
    }

    #[test]
    fn a_label_inside_its_own_tube_is_seen_within_the_margin() {
        // A tube of radius 26 along X through the anchor.
        let tube = scene_with(
            Shape::Cylinder,
            Mat4::from_scale_rotation_translation(
                Vec3::new(26.0, 26.0, 400.0),
                glam::Quat::from_rotation_arc(Vec3::Z, Vec3::X),
                Vec3::new(-200.0, 0.0, 0.0),
            ),
        );
        let eye = Vec3::new(0.0, -1000.0, 0.0);
        assert!(visible_from(&tube, eye, Vec3::ZERO, 35.0));
        assert!(!visible_from(&tube, eye, Vec3::ZERO, 5.0));
    }
}
