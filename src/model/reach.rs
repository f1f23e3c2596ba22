//! Whether a pose is reachable: stroke and joint-tilt limits, and the commandable workspace.

use crate::model::kinematics::{KinematicsError, strut_vectors};
use crate::model::machine::{Geometry, Machine, STRUTS};
use crate::model::pose::Pose;

impl Machine {
    /// Checks stroke and joint-tilt limits of a pose of a tool in `geometry`, returning the
    /// strut lengths when it is reachable.
    pub fn check_reachable(
        &self,
        geometry: &Geometry,
        pose: &Pose,
    ) -> Result<[f64; STRUTS], KinematicsError> {
        let t = pose.to_array();
        if t.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::NotFinite("pose"));
        }
        let d = strut_vectors(geometry, pose);
        let mut lengths = [0.0; STRUTS];
        // Every sample of every circle is checked: a tilt whose cosine is within the limit's
        // passes without an arc cosine, and the angle itself decides the rest, as before.
        let base_cos = self.joint_limits.base_max_tilt_deg.to_radians().cos();
        let platform_cos = self.joint_limits.platform_max_tilt_deg.to_radians().cos();
        let tilt_deg = |c: f64| c.clamp(-1.0, 1.0).acos().to_degrees();
        for i in 0..STRUTS {
            let l = d[i].norm();
            lengths[i] = l;
            if l < self.stroke.min_mm || l > self.stroke.max_mm {
                return Err(KinematicsError::OutOfStroke {
                    strut: i + 1,
                    length_mm: l,
                    min_mm: self.stroke.min_mm,
                    max_mm: self.stroke.max_mm,
                });
            }
            let u = d[i] / l;
            let base_cos_tilt = u.dot(&self.base_axes[i]);
            if base_cos_tilt < base_cos
                && tilt_deg(base_cos_tilt) > self.joint_limits.base_max_tilt_deg
            {
                return Err(KinematicsError::JointLimit {
                    joint: "base",
                    strut: i + 1,
                    angle_deg: tilt_deg(base_cos_tilt),
                    limit_deg: self.joint_limits.base_max_tilt_deg,
                });
            }
            let platform_axis = pose.rotation * self.platform_axes[i];
            let plat_cos_tilt = u.dot(&platform_axis);
            if plat_cos_tilt < platform_cos
                && tilt_deg(plat_cos_tilt) > self.joint_limits.platform_max_tilt_deg
            {
                return Err(KinematicsError::JointLimit {
                    joint: "platform",
                    strut: i + 1,
                    angle_deg: tilt_deg(plat_cos_tilt),
                    limit_deg: self.joint_limits.platform_max_tilt_deg,
                });
            }
        }
        Ok(lengths)
    }

    /// Checks that a tool-tip pose lies in the commandable workspace (radius, Z range for the
    /// tool's length, tilt).
    pub fn check_workspace(&self, pose: &Pose, tool_length_mm: f64) -> Result<(), KinematicsError> {
        let ws = &self.workspace;
        let t = pose.to_array();
        if t.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::NotFinite("pose"));
        }
        let r = t[0].hypot(t[1]);
        // The Z range belongs to the reference tool; a longer tool reaches lower by its extra length.
        let dz = tool_length_mm - ws.reference_tool_mm;
        let (zmin, zmax) = (ws.z_min_mm - dz, ws.z_max_mm - dz);
        let tol = 1e-6;
        if r > ws.radius_mm + tol {
            return Err(KinematicsError::OutsideWorkspace(format!(
                "tool tip {r:.3} mm from the axis, beyond the {} mm radius",
                ws.radius_mm
            )));
        }
        if t[2] < zmin - tol || t[2] > zmax + tol {
            return Err(KinematicsError::OutsideWorkspace(format!(
                "tool tip Z = {:.3} mm outside {zmin}–{zmax} mm for a {tool_length_mm} mm tool",
                t[2]
            )));
        }
        for (name, v) in [("A", t[3]), ("B", t[4])] {
            if v.abs() > ws.max_tilt_deg + tol {
                return Err(KinematicsError::OutsideWorkspace(format!(
                    "{name} = {v:.3}° beyond ±{}°",
                    ws.max_tilt_deg
                )));
            }
        }
        Ok(())
    }
}
