//! Tool pose `T = [X, Y, Z, A, B, C]` and the rotation convention `R = Rz(C) · Ry(B) · Rx(A)`.
//!
//! Interfaces speak mm and degrees; inside, a pose is a position vector and a rotation matrix
//! in f64, so that the forward-kinematics update can stay multiplicative.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// Position (mm) of the tool tip in machine coordinates and orientation of the tool frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Tool tip in machine coordinates, mm.
    pub position: Vector3<f64>,
    /// Tool frame → machine frame.
    pub rotation: Rotation3<f64>,
}

/// The six numbers of a pose as they cross an interface: mm and degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseXyzAbc {
    /// X, Y, Z of the tool tip, mm.
    pub xyz_mm: [f64; 3],
    /// A, B, C: rotations about X, Y, Z, degrees, composed as `Rz(C)·Ry(B)·Rx(A)`.
    pub abc_deg: [f64; 3],
}

impl Pose {
    /// The pose at `xyz_mm` with orientation `R = Rz(C)·Ry(B)·Rx(A)`, angles in degrees.
    pub fn from_xyz_abc_deg(xyz_mm: [f64; 3], abc_deg: [f64; 3]) -> Self {
        Self {
            position: Vector3::from(xyz_mm),
            rotation: rotation_abc_deg(abc_deg),
        }
    }

    /// The six numbers `[X, Y, Z, A, B, C]` (mm, degrees).
    pub fn from_array(t: [f64; 6]) -> Self {
        Self::from_xyz_abc_deg([t[0], t[1], t[2]], [t[3], t[4], t[5]])
    }

    /// `[X, Y, Z, A, B, C]` in mm and degrees; B is taken in [−90°, 90°].
    pub fn to_array(&self) -> [f64; 6] {
        let [a, b, c] = abc_deg_of(&self.rotation);
        [self.position.x, self.position.y, self.position.z, a, b, c]
    }

    /// The interface form of this pose.
    pub fn to_xyz_abc(&self) -> PoseXyzAbc {
        let t = self.to_array();
        PoseXyzAbc {
            xyz_mm: [t[0], t[1], t[2]],
            abc_deg: [t[3], t[4], t[5]],
        }
    }

    /// Applies a small world-frame twist: `p ← p + v`, `R ← cay(ω)·R` (≈ `exp(ω)·R`).
    pub fn apply_twist(&mut self, v: &Vector3<f64>, omega: &Vector3<f64>) {
        self.position += v;
        // The Cayley rotation `(I − Ω/2)⁻¹(I + Ω/2)`: exactly orthogonal, equal to exp(Ω) up
        // to third order (all Newton needs), and free of trigonometry.
        let a = omega * 0.5;
        let k = Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0);
        let step = Matrix3::identity() + (k + k * k) * (2.0 / (1.0 + a.norm_squared()));
        self.rotation = Rotation3::from_matrix_unchecked(step * self.rotation.matrix());
    }

    /// Position error (mm) and rotation error angle (rad) between two poses. The angle comes
    /// from `‖R₁ − R₂‖_F / √2`, which (unlike `acos` of the trace) stays exact for tiny angles.
    pub fn distance_to(&self, other: &Pose) -> (f64, f64) {
        let dp = (self.position - other.position).norm();
        let dr =
            (self.rotation.matrix() - other.rotation.matrix()).norm() / std::f64::consts::SQRT_2;
        (dp, dr)
    }
}

/// `Rz(C)·Ry(B)·Rx(A)` for angles in degrees.
pub fn rotation_abc_deg(abc_deg: [f64; 3]) -> Rotation3<f64> {
    let [a, b, c] = abc_deg.map(f64::to_radians);
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), a);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), b);
    let rz = Rotation3::from_axis_angle(&Unit::new_unchecked(Vector3::z()), c);
    rz * ry * rx
}

/// Inverse of [`rotation_abc_deg`]: `[A, B, C]` in degrees.
pub fn abc_deg_of(r: &Rotation3<f64>) -> [f64; 3] {
    let m: &Matrix3<f64> = r.matrix();
    // For R = Rz(C)·Ry(B)·Rx(A): r20 = −sin B, r21 = cos B sin A, r22 = cos B cos A,
    // r10 = sin C cos B, r00 = cos C cos B.
    let b = (-m[(2, 0)]).atan2((m[(2, 1)].powi(2) + m[(2, 2)].powi(2)).sqrt());
    let a = m[(2, 1)].atan2(m[(2, 2)]);
    let c = m[(1, 0)].atan2(m[(0, 0)]);
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convention_is_rz_ry_rx() {
        // A pure A rotation turns +Y toward +Z.
        let r = rotation_abc_deg([90.0, 0.0, 0.0]);
        let y = r * Vector3::y();
        assert!((y - Vector3::z()).norm() < 1e-12);
        // Composition order: Rz applied last.
        let r = rotation_abc_deg([10.0, 20.0, 30.0]);
        let manual = rotation_abc_deg([0.0, 0.0, 30.0])
            * rotation_abc_deg([0.0, 20.0, 0.0])
            * rotation_abc_deg([10.0, 0.0, 0.0]);
        assert!((r.matrix() - manual.matrix()).norm() < 1e-14);
    }

    #[test]
    fn angles_round_trip() {
        for abc in [[10.0, -15.0, 3.0], [-25.0, 25.0, -40.0], [0.0, 0.0, 0.0]] {
            let back = abc_deg_of(&rotation_abc_deg(abc));
            for k in 0..3 {
                assert!((back[k] - abc[k]).abs() < 1e-10, "{abc:?} -> {back:?}");
            }
        }
    }
}
