//! A look-at perspective camera with the presets the CLI and the app offer.

use glam::{Mat4, Vec2, Vec3, Vec4};

/// Named viewpoints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraPreset {
    /// From the front right, above.
    Iso,
    /// Straight down onto the jig plate.
    Top,
    /// From −Y, level with the jig.
    Front,
    /// Close on the test circle, from the front right and above.
    Jig,
}

impl CameraPreset {
    /// Parses `iso`, `top` or `front`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "iso" => Some(Self::Iso),
            "top" => Some(Self::Top),
            "front" => Some(Self::Front),
            "jig" => Some(Self::Jig),
            _ => None,
        }
    }
}

/// Where the eye is and what it looks at, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Up direction.
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub fov_y_deg: f32,
}

impl Camera {
    /// A preset framing the machine; `focus` is the test circle's centre (for [`CameraPreset::Jig`]).
    pub fn preset(preset: CameraPreset, focus: Vec3) -> Self {
        match preset {
            CameraPreset::Jig => Self {
                eye: focus + Vec3::new(380.0, -900.0, 760.0),
                target: focus + Vec3::new(0.0, 0.0, 20.0),
                up: Vec3::Z,
                fov_y_deg: 30.0,
            },
            CameraPreset::Iso => Self {
                eye: Vec3::new(1750.0, -3600.0, 1800.0),
                target: Vec3::new(0.0, 0.0, 520.0),
                up: Vec3::Z,
                fov_y_deg: 30.0,
            },
            CameraPreset::Top => Self {
                eye: Vec3::new(0.0, -1.0, 2700.0),
                target: Vec3::new(0.0, 0.0, 0.0),
                up: Vec3::Y,
                fov_y_deg: 30.0,
            },
            CameraPreset::Front => Self {
                eye: Vec3::new(0.0, -4200.0, 650.0),
                target: Vec3::new(0.0, 0.0, 620.0),
                up: Vec3::Z,
                fov_y_deg: 30.0,
            },
        }
    }

    /// Looking from `eye` at `target`, Z up (Y up when looking straight down).
    pub fn look_at(eye: Vec3, target: Vec3) -> Self {
        let d = (target - eye).normalize_or_zero();
        let up = if d.cross(Vec3::Z).length() < 1e-3 {
            Vec3::Y
        } else {
            Vec3::Z
        };
        Self {
            eye,
            target,
            up,
            fov_y_deg: 30.0,
        }
    }

    /// World → clip, for an image of `aspect` = width / height. Depth 0 (near) … 1 (far).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let dist = (self.target - self.eye).length().max(1.0);
        let near = (dist * 0.05).max(1.0);
        let far = dist * 4.0 + 5000.0;
        let proj = Mat4::perspective_rh(self.fov_y_deg.to_radians(), aspect, near, far);
        let view = Mat4::look_at_rh(self.eye, self.target, self.up);
        proj * view
    }

    /// Pixel position (from the top-left) of a world point in an image of `size`, or `None`
    /// behind the eye.
    pub fn project(&self, p: Vec3, size: Vec2) -> Option<Vec2> {
        let clip = self.view_proj(size.x / size.y) * Vec4::new(p.x, p.y, p.z, 1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(Vec2::new(
            (ndc.x * 0.5 + 0.5) * size.x,
            (0.5 - ndc.y * 0.5) * size.y,
        ))
    }

    /// Turns the eye about the target's vertical axis by `angle_deg`.
    pub fn orbit(&self, angle_deg: f32) -> Self {
        let rot = Mat4::from_rotation_z(angle_deg.to_radians());
        let eye = self.target + rot.transform_vector3(self.eye - self.target);
        Self { eye, ..*self }
    }
}
