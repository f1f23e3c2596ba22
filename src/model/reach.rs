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
        let limits = &self.joint_limits;
        let base_cos = limits.base_max_tilt_deg.to_radians().cos();
        let platform_cos = limits.platform_max_tilt_deg.to_radians().cos();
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
            let strut = i + 1;
            let platform_axis = pose.rotation * self.platform_axes[i];
            check_tilt(
                "base",
                strut,
                u.dot(&self.base_axes[i]),
                base_cos,
                limits.base_max_tilt_deg,
            )?;
            check_tilt(
                "platform",
                strut,
                u.dot(&platform_axis),
                platform_cos,
                limits.platform_max_tilt_deg,
            )?;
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

/// A joint's tilt against its limit, from the cosine of the tilt. Every sample of every circle
/// is checked: a cosine within the limit's passes without an arc cosine, and the angle itself
/// decides the rest.
fn check_tilt(
    joint: &'static str,
    strut: usize,
    cos_tilt: f64,
    cos_limit: f64,
    limit_deg: f64,
) -> Result<(), KinematicsError> {
    if cos_tilt >= cos_limit {
        return Ok(());
    }
    let angle_deg = cos_tilt.clamp(-1.0, 1.0).acos().to_degrees();
    if angle_deg > limit_deg {
        return Err(KinematicsError::JointLimit {
            joint,
            strut,
            angle_deg,
            limit_deg,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::model::kinematics::KinematicsError;
    use crate::model::{Machine, Pose};

    /// A tilted tool at the edge of the workspace: refused when a limit is set below the
    /// joint's tilt there, reported with that tilt, and reached when the limit is above it.
    #[test]
    fn a_joint_past_its_limit_is_refused_with_its_tilt() {
        let machine = Machine::builtin();
        let g = machine.geometry(machine.workspace.reference_tool_mm);
        let pose = Pose::from_array([200.0, -100.0, 120.0, 15.0, -10.0, 0.0]);
        let lengths = machine
            .check_reachable(&g, &pose)
            .expect("reachable as built");
        assert!(lengths.iter().all(|l| l.is_finite()));
        for joint in ["base", "platform"] {
            let mut strict = machine.clone();
            match joint {
                "base" => strict.joint_limits.base_max_tilt_deg = 0.5,
                _ => strict.joint_limits.platform_max_tilt_deg = 0.5,
            }
            match strict.check_reachable(&g, &pose) {
                Err(KinematicsError::JointLimit {
                    joint: j,
                    angle_deg,
                    limit_deg,
                    ..
                }) => {
                    assert_eq!(j, joint);
                    assert_eq!(limit_deg, 0.5);
                    assert!(angle_deg > 0.5 && angle_deg < 90.0, "{angle_deg}");
                }
                other => panic!("{joint}: expected a joint limit, got {other:?}"),
            }
        }
    }
}
