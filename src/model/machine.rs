//! The machine description: joints, stroke and joint limits, workspace (file format in docs/file-formats.md).

use std::path::Path;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::input::{InputError, check_finite, load_toml, parse_toml};
use crate::model::pose::Pose;

/// Number of struts of a Stewart platform.
pub const STRUTS: usize = 6;

/// A hexapod: nominal geometry and the limits that decide whether a pose is reachable.
#[derive(Clone, Debug, PartialEq)]
pub struct Machine {
    /// Short name, shown in reports.
    pub name: String,
    /// Base joint centres `Q_i` in machine coordinates, mm.
    pub base_joints: [Vector3<f64>; STRUTS],
    /// Platform joint centres in the spindle-nose frame, mm (z along the spindle, up).
    /// A tool of length ℓ puts its tip ℓ below the nose, so in the tool frame `P_i = P_i^nose + ℓ·z`.
    pub platform_joints_nose: [Vector3<f64>; STRUTS],
    /// Strut length range, mm.
    pub stroke: StrokeLimits,
    /// Largest angle between a strut and its joint's axis, degrees.
    pub joint_limits: JointLimits,
    /// Commandable region of the tool tip.
    pub workspace: Workspace,
    /// Home pose of the reference tool: the cold start of forward kinematics and the pose that
    /// defines each joint's axis.
    pub home: Pose,
    /// Unit axis of each base joint (strut direction at home, base → platform).
    pub base_axes: [Vector3<f64>; STRUTS],
    /// Unit axis of each platform joint in the platform frame (strut direction at home).
    pub platform_axes: [Vector3<f64>; STRUTS],
    /// Strut reference-length offsets of this model, mm: each real strut is its commanded
    /// length plus this (zero for a design machine; a calibrated model exported by hexacal
    /// carries the identified ΔL here). Identified ΔL are on top of them.
    pub strut_offsets_mm: [f64; STRUTS],
    /// σ of each component of the platform joints' errors ΔP that the calibration does not
    /// identify (how well the CMM located them), µm: a term of the identification's
    /// uncertainty budget. `None` when the file does not say.
    pub platform_joint_sigma_um: Option<f64>,
}

/// Strut length range.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrokeLimits {
    /// Shortest strut, mm.
    pub min_mm: f64,
    /// Longest strut, mm.
    pub max_mm: f64,
}

impl StrokeLimits {
    /// Fraction of the stroke in use: 0 at the shortest, 1 at the longest.
    pub fn use_fraction(&self, length_mm: f64) -> f64 {
        (length_mm - self.min_mm) / (self.max_mm - self.min_mm)
    }
}

/// Joint tilt limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimits {
    /// Universal joints on the base, degrees.
    pub base_max_tilt_deg: f64,
    /// Spherical joints on the platform, degrees.
    pub platform_max_tilt_deg: f64,
}

/// The commandable workspace of the tool tip with the reference tool.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Workspace {
    /// Radius of the XY cylinder, mm (φ600 → 300).
    pub radius_mm: f64,
    /// Lowest tool-tip Z of the reference tool, mm.
    pub z_min_mm: f64,
    /// Highest tool-tip Z of the reference tool, mm.
    pub z_max_mm: f64,
    /// Largest |A| and |B|, degrees.
    pub max_tilt_deg: f64,
    /// Length of the reference tool the Z range refers to, mm.
    pub reference_tool_mm: f64,
}

/// Base and platform joints in the frame of one tool: what the kinematics works on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// `Q_i`, machine frame, mm.
    pub base: [Vector3<f64>; STRUTS],
    /// `P_i`, tool frame (tool tip at the origin), mm.
    pub platform: [Vector3<f64>; STRUTS],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MachineFile {
    name: String,
    #[serde(default)]
    description: String,
    base_joints_mm: Vec<[f64; 3]>,
    platform_joints_mm: Vec<[f64; 3]>,
    stroke: StrokeLimits,
    joint_limits: JointLimits,
    workspace: Workspace,
    home_pose: [f64; 6],
    #[serde(default)]
    strut_length_offsets_um: Option<Vec<f64>>,
    #[serde(default)]
    uncertainty: MachineUncertainty,
}

/// The machine file's `[uncertainty]`: what is known of what the calibration does not identify.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct MachineUncertainty {
    /// σ of each component of ΔP, µm.
    platform_joints_um: Option<f64>,
}

/// The built-in representative machine (not Okuma's dimensions, which are not public).
pub const BUILTIN_MACHINE_TOML: &str = include_str!("../../assets/machines/pm600-like.toml");

impl Machine {
    /// Loads a machine file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let file: MachineFile = load_toml(path)?;
        Self::from_file(path, file)
    }

    /// Parses machine TOML text; `path` only names the source in errors.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self, InputError> {
        let file: MachineFile = parse_toml(path, text)?;
        Self::from_file(path, file)
    }

    /// The built-in representative machine.
    pub fn builtin() -> Self {
        match Self::from_toml_str(
            Path::new("assets/machines/pm600-like.toml"),
            BUILTIN_MACHINE_TOML,
        ) {
            Ok(m) => m,
            // The asset is compiled in and covered by a test, so this cannot fail at run time.
            Err(e) => unreachable!("built-in machine is invalid: {e}"),
        }
    }

    fn from_file(path: &Path, f: MachineFile) -> Result<Self, InputError> {
        let base = six_points(path, "base_joints_mm", &f.base_joints_mm)?;
        let platform = six_points(path, "platform_joints_mm", &f.platform_joints_mm)?;
        check_finite(path, "stroke", &[f.stroke.min_mm, f.stroke.max_mm])?;
        if !(f.stroke.min_mm > 0.0 && f.stroke.min_mm < f.stroke.max_mm) {
            return Err(InputError::new(
                path,
                format!(
                    "stroke: expected 0 < min_mm < max_mm, found min_mm = {}, max_mm = {}",
                    f.stroke.min_mm, f.stroke.max_mm
                ),
            ));
        }
        let jl = f.joint_limits;
        check_finite(
            path,
            "joint_limits",
            &[jl.base_max_tilt_deg, jl.platform_max_tilt_deg],
        )?;
        for (field, v) in [
            ("joint_limits.base_max_tilt_deg", jl.base_max_tilt_deg),
            (
                "joint_limits.platform_max_tilt_deg",
                jl.platform_max_tilt_deg,
            ),
        ] {
            if !(v > 0.0 && v <= 180.0) {
                return Err(InputError::new(
                    path,
                    format!("{field}: expected 0 < angle ≤ 180, found {v}"),
                ));
            }
        }
        let ws = f.workspace;
        check_finite(
            path,
            "workspace",
            &[
                ws.radius_mm,
                ws.z_min_mm,
                ws.z_max_mm,
                ws.max_tilt_deg,
                ws.reference_tool_mm,
            ],
        )?;
        if !(ws.radius_mm > 0.0 && ws.z_min_mm < ws.z_max_mm && ws.max_tilt_deg >= 0.0) {
            return Err(InputError::new(
                path,
                "workspace: expected radius_mm > 0, z_min_mm < z_max_mm and max_tilt_deg ≥ 0",
            ));
        }
        check_finite(path, "home_pose", &f.home_pose)?;
        let mut strut_offsets_mm = [0.0; STRUTS];
        if let Some(v) = &f.strut_length_offsets_um {
            if v.len() != STRUTS {
                return Err(InputError::new(
                    path,
                    format!(
                        "strut_length_offsets_um: expected {STRUTS} values (one per strut), found {}",
                        v.len()
                    ),
                ));
            }
            check_finite(path, "strut_length_offsets_um", v)?;
            if let Some(x) = v.iter().find(|x| x.abs() > 10_000.0) {
                return Err(InputError::new(
                    path,
                    format!(
                        "strut_length_offsets_um: expected corrections of at most 10 mm (in µm), found {x}"
                    ),
                ));
            }
            for i in 0..STRUTS {
                strut_offsets_mm[i] = v[i] * 1e-3;
            }
        }
        check_distinct(path, "base_joints_mm", &base)?;
        check_distinct(path, "platform_joints_mm", &platform)?;
        let home = Pose::from_array(f.home_pose);
        let _ = f.description;
        let platform_joint_sigma_um = f.uncertainty.platform_joints_um;
        if let Some(v) = platform_joint_sigma_um
            && !(v.is_finite() && (0.0..=10_000.0).contains(&v))
        {
            return Err(InputError::new(
                path,
                format!(
                    "uncertainty.platform_joints_um: expected a σ of 0 to 10000 µm per component, found {v}"
                ),
            ));
        }
        let mut machine = Machine {
            name: f.name,
            base_joints: base,
            platform_joints_nose: platform,
            stroke: f.stroke,
            joint_limits: jl,
            workspace: ws,
            home,
            base_axes: [Vector3::z(); STRUTS],
            platform_axes: [Vector3::z(); STRUTS],
            strut_offsets_mm,
            platform_joint_sigma_um,
        };
        let geometry = machine.geometry(ws.reference_tool_mm);
        for i in 0..STRUTS {
            let d = home.position + home.rotation * geometry.platform[i] - geometry.base[i];
            let Some(axis) = d.try_normalize(1e-9) else {
                return Err(InputError::new(
                    path,
                    format!("home_pose: strut {} has zero length at home", i + 1),
                ));
            };
            machine.base_axes[i] = axis;
            machine.platform_axes[i] = home.rotation.inverse() * axis;
            let length = d.norm();
            if length < machine.stroke.min_mm || length > machine.stroke.max_mm {
                return Err(InputError::new(
                    path,
                    format!(
                        "home_pose: strut {} is {length:.3} mm long at home, outside the stroke {}–{} mm",
                        i + 1,
                        machine.stroke.min_mm,
                        machine.stroke.max_mm
                    ),
                ));
            }
        }
        // An architecture singularity (a platform similar to the base and parallel to it,
        // joints on a line, …) makes forward kinematics fail everywhere: say so here.
        // The twist Jacobian at home, row i `[u_i, (R·P_i) × u_i]` (written out here: the
        // kinematics builds on this module, not the other way round).
        let mut j = nalgebra::Matrix6::<f64>::zeros();
        for i in 0..STRUTS {
            let u = machine.base_axes[i];
            let m = (home.rotation * geometry.platform[i]).cross(&u);
            for k in 0..3 {
                j[(i, k)] = u[k];
                j[(i, k + 3)] = m[k];
            }
        }
        let sv = j.singular_values();
        let (lo, hi) = (sv.min(), sv.max());
        if !(hi > 0.0 && lo / hi > 1e-6) {
            return Err(InputError::new(
                path,
                format!(
                    "base_joints_mm, platform_joints_mm: the machine is singular at its home pose (Jacobian singular values {lo:.1e} to {hi:.1e}): forward kinematics cannot solve it; a platform similar to the base and parallel to it, or joints on one line, do this"
                ),
            ));
        }
        Ok(machine)
    }

    /// Joints in the frame of a tool whose tip is `tool_length_mm` below the spindle nose.
    pub fn geometry(&self, tool_length_mm: f64) -> Geometry {
        let offset = Vector3::new(0.0, 0.0, tool_length_mm);
        Geometry {
            base: self.base_joints,
            platform: self.platform_joints_nose.map(|p| p + offset),
        }
    }
}

/// Refuses two joints of one kind closer than a millimetre, and joints on one line.
fn check_distinct(path: &Path, field: &str, p: &[Vector3<f64>; STRUTS]) -> Result<(), InputError> {
    for i in 0..STRUTS {
        for j in i + 1..STRUTS {
            if (p[i] - p[j]).norm() < 1.0 {
                return Err(InputError::new(
                    path,
                    format!(
                        "{field}[{i}] and {field}[{j}]: the joints are {:.3} mm apart; expected distinct joints (at least 1 mm apart)",
                        (p[i] - p[j]).norm()
                    ),
                ));
            }
        }
    }
    let spread = (1..STRUTS)
        .flat_map(|i| (1..STRUTS).map(move |j| (i, j)))
        .map(|(i, j)| (p[i] - p[0]).cross(&(p[j] - p[0])).norm())
        .fold(0.0, f64::max);
    if spread < 1.0 {
        return Err(InputError::new(
            path,
            format!(
                "{field}: the six joints lie on one line; expected them spread round the base or platform"
            ),
        ));
    }
    Ok(())
}

fn six_points(
    path: &Path,
    field: &str,
    v: &[[f64; 3]],
) -> Result<[Vector3<f64>; STRUTS], InputError> {
    if v.len() != STRUTS {
        return Err(InputError::new(
            path,
            format!(
                "{field}: expected {STRUTS} joints (one per strut), found {}",
                v.len()
            ),
        ));
    }
    let mut out = [Vector3::zeros(); STRUTS];
    for (i, p) in v.iter().enumerate() {
        check_finite(path, &format!("{field}[{i}]"), p)?;
        out[i] = Vector3::from(*p);
    }
    Ok(out)
}
