//! Unit shapes as indexed triangle lists of `[position, normal]` vertices.

use crate::scene::Shape;

/// How finely round shapes are divided.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detail {
    /// Snapshots and a still picture: 40 segments round a cylinder, 24 round a sphere (the
    /// balls and joints are small on screen).
    Full,
    /// A moving picture at reduced resolution: 16 and 12. Every triangle costs a software
    /// rasteriser its set-up, on one thread, before any pixel is drawn.
    Coarse,
}

impl Detail {
    /// Segments round a cylinder or cone, and round a sphere.
    fn segments(self) -> (usize, usize) {
        match self {
            Detail::Full => (40, 24),
            Detail::Coarse => (16, 12),
        }
    }
}

/// Vertices (6 floats each) and counter-clockwise triangle indices of `shape`.
pub fn build(shape: Shape, detail: Detail) -> (Vec<f32>, Vec<u32>) {
    let (segments, sphere_segments) = detail.segments();
    let mut v: Vec<f32> = Vec::new();
    let mut idx: Vec<u32> = Vec::new();
    let vert = |v: &mut Vec<f32>, p: [f32; 3], n: [f32; 3]| -> u32 {
        let i = (v.len() / 6) as u32;
        v.extend_from_slice(&p);
        v.extend_from_slice(&n);
        i
    };
    let ring_of = |k: usize, segments: usize| {
        let a = std::f32::consts::TAU * k as f32 / segments as f32;
        (a.cos(), a.sin())
    };
    let ring = |k: usize| ring_of(k, segments);
    match shape {
        Shape::Cube => {
            let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
                ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
                ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
                ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
                ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
                ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
                ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
            ];
            for (n, a, b) in faces {
                let corner = |s: f32, t: f32| {
                    std::array::from_fn(|k| 0.5 * n[k] + 0.5 * s * a[k] + 0.5 * t * b[k])
                };
                let i0 = vert(&mut v, corner(-1.0, -1.0), n);
                let i1 = vert(&mut v, corner(1.0, -1.0), n);
                let i2 = vert(&mut v, corner(1.0, 1.0), n);
                let i3 = vert(&mut v, corner(-1.0, 1.0), n);
                idx.extend_from_slice(&[i0, i1, i2, i0, i2, i3]);
            }
        }
        Shape::Cylinder | Shape::Cone => {
            let cone = shape == Shape::Cone;
            // Side: a cone's normals lean outwards by its half-angle (45° for the unit cone).
            let (nr, nz) = if cone {
                (
                    std::f32::consts::FRAC_1_SQRT_2,
                    std::f32::consts::FRAC_1_SQRT_2,
                )
            } else {
                (1.0, 0.0)
            };
            let top_r = if cone { 0.0 } else { 1.0 };
            let start = (v.len() / 6) as u32;
            for k in 0..=segments {
                let (c, s) = ring(k);
                vert(&mut v, [c, s, 0.0], [c * nr, s * nr, nz]);
                vert(&mut v, [c * top_r, s * top_r, 1.0], [c * nr, s * nr, nz]);
            }
            for k in 0..segments as u32 {
                let a = start + 2 * k;
                idx.extend_from_slice(&[a, a + 2, a + 1, a + 1, a + 2, a + 3]);
            }
            // Caps.
            for (z, n, flip) in [(0.0f32, -1.0f32, true), (1.0, 1.0, false)] {
                if cone && z > 0.5 {
                    continue;
                }
                let centre = vert(&mut v, [0.0, 0.0, z], [0.0, 0.0, n]);
                let first = (v.len() / 6) as u32;
                for k in 0..=segments {
                    let (c, s) = ring(k);
                    vert(&mut v, [c, s, z], [0.0, 0.0, n]);
                }
                for k in 0..segments as u32 {
                    let (a, b) = (first + k, first + k + 1);
                    if flip {
                        idx.extend_from_slice(&[centre, b, a]);
                    } else {
                        idx.extend_from_slice(&[centre, a, b]);
                    }
                }
            }
        }
        Shape::Sphere => {
            let rings = sphere_segments / 2;
            for r in 0..=rings {
                let phi = std::f32::consts::PI * r as f32 / rings as f32;
                for k in 0..=sphere_segments {
                    let (c, s) = ring_of(k, sphere_segments);
                    let p = [phi.sin() * c, phi.sin() * s, phi.cos()];
                    vert(&mut v, p, p);
                }
            }
            let row = (sphere_segments + 1) as u32;
            for r in 0..rings as u32 {
                for k in 0..sphere_segments as u32 {
                    let a = r * row + k;
                    let b = a + row;
                    idx.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
                }
            }
        }
    }
    (v, idx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle must face outwards (back faces are culled).
    #[test]
    fn triangles_wind_outwards() {
        for (shape, detail) in [Shape::Cube, Shape::Cylinder, Shape::Cone, Shape::Sphere]
            .into_iter()
            .flat_map(|s| [(s, Detail::Full), (s, Detail::Coarse)])
        {
            let (v, idx) = build(shape, detail);
            let p = |i: u32| {
                let o = i as usize * 6;
                glam::Vec3::new(v[o], v[o + 1], v[o + 2])
            };
            let centre = match shape {
                Shape::Cylinder => glam::Vec3::new(0.0, 0.0, 0.5),
                Shape::Cone => glam::Vec3::new(0.0, 0.0, 0.3),
                _ => glam::Vec3::ZERO,
            };
            for t in idx.chunks(3) {
                let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
                let n = (b - a).cross(c - a);
                // Pole triangles are degenerate (two vertices meet); f32 rounding gives them any sign.
                if n.length() < 1e-6 {
                    continue;
                }
                let mid = (a + b + c) / 3.0;
                assert!(
                    n.dot(mid - centre) > 0.0,
                    "{shape:?}: inward triangle at {mid}"
                );
            }
        }
    }
}
