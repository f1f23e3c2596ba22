//! LinuxCNC's genhexkins. Its conventions, from its source: six struts numbered from 0; the
//! pose is the control point's position in the world (machine) frame and A, B, C with
//! `R = Rz(C)·Ry(B)·Rx(A)` (posemath's RPY: roll about X, pitch about Y, yaw about Z), as
//! hexacal's; `genhexkins.base.N.*` are the base joints in the world frame;
//! `genhexkins.platform.N.*` the platform joints in the frame of the control point; a joint
//! position is the strut's length `|p + R·a − b|`. So the platform joints are written in the
//! frame of the tool's tip (the moving ball's centre in a ball-bar test: the spindle-nose
//! joints plus the tool length along z), with the tool offset pin left at 0, and the base
//! joints as identified, `Q + ΔQ`.
//!
//! Homing is physical: a joint's `HOME_OFFSET` is the strut's length at its home switch, which
//! no tool changes. By the machine file that length is the design length at the home pose of
//! the *reference* tool; the strut is `ΔL` longer than that, so each joint's `HOME_OFFSET` (and
//! `HOME`, to stay where it is) is the reference tool's design length plus `ΔL`. What a tool
//! changes is where the control point is when the struts sit there: `[TRAJ] HOME`, the tip's
//! pose at home by the identified model. Units: mm, as the INI's `LINEAR_UNITS = mm` must then
//! say.

use super::{ExportError, ExportInput, header_lines};
use crate::model::kinematics::{ForwardOptions, forward, inverse};
use crate::model::{Pose, STRUTS, StrutModel};

/// What homing needs: each joint's `HOME_OFFSET` (mm) and the control point's pose there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homing {
    /// Per joint: the strut's physical length at its home switch, mm.
    pub home_offsets_mm: [f64; STRUTS],
    /// The identified model's control point (the tip of the exported tool) with the struts at
    /// those lengths: `[TRAJ] HOME`.
    pub home_pose: Pose,
}

/// The HAL lines and the INI sections.
pub fn write(input: &ExportInput<'_>) -> Result<String, ExportError> {
    let m = input.machine;
    let g = input.params.apply_to(&m.geometry(input.tool_length_mm));
    let homing = homing(input)?;
    let mut t = String::new();
    for line in header_lines(input, "genhexkins geometry of the identified model") {
        t.push_str(&format!("# {line}\n"));
    }
    t.push_str(&format!(
        "# units mm ([TRAJ] LINEAR_UNITS = mm); control point: the tip of the {} mm tool (leave genhexkins.tool-offset at 0)\n",
        input.tool_length_mm
    ));
    t.push_str("# base joints: machine frame, Q + ΔQ; platform joints: tool-tip frame\n");
    for i in 0..STRUTS {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            t.push_str(&format!(
                "setp genhexkins.base.{i}.{axis} {:.6}\n",
                g.base[i][k]
            ));
        }
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            t.push_str(&format!(
                "setp genhexkins.platform.{i}.{axis} {:.6}\n",
                g.platform[i][k]
            ));
        }
    }
    // A machine in mm needs more room than genhexkins' default before it gives up.
    t.push_str("setp genhexkins.max-error 100000\n");
    let reference = m.workspace.reference_tool_mm;
    let design = inverse(&m.geometry(reference), &m.home);
    let h = m.home.to_array();
    let home = homing.home_pose.to_array();
    let model = StrutModel::new(m, input.tool_length_mm, input.params);
    t.push_str("#\n# INI. The home offsets are the struts' physical lengths at their home switches, the same\n");
    t.push_str(&format!(
        "# for every tool: the design length at the home pose of the {reference} mm reference tool ({} {} {} {} {} {}), plus ΔL.\n",
        h[0], h[1], h[2], h[3], h[4], h[5]
    ));
    t.push_str(&format!(
        "# The tool moves the control point there: in [TRAJ], the tip of the {} mm tool at home by the identified model\n",
        input.tool_length_mm
    ));
    t.push_str(&format!(
        "# [TRAJ] HOME = {:.6} {:.6} {:.6} {:.6} {:.6} {:.6}\n",
        home[0], home[1], home[2], home[3], home[4], home[5]
    ));
    for i in 0..STRUTS {
        t.push_str(&format!(
            "# [JOINT_{i}]  design {:.6} mm, ΔL {:+.6} mm\n# HOME_OFFSET = {:.6}\n# HOME = {:.6}\n",
            design[i], model.dl_mm[i], homing.home_offsets_mm[i], homing.home_offsets_mm[i]
        ));
    }
    Ok(t)
}

/// The home offsets and the home pose the export gives: the reference tool's design length at
/// the home pose plus each strut's ΔL (the machine's own offsets and the identified ones),
/// whatever the tool; and the exported tool's tip there by the identified model.
pub fn homing(input: &ExportInput<'_>) -> Result<Homing, ExportError> {
    let m = input.machine;
    let design = inverse(&m.geometry(m.workspace.reference_tool_mm), &m.home);
    let model = StrutModel::new(m, input.tool_length_mm, input.params);
    let home_offsets_mm: [f64; STRUTS] = std::array::from_fn(|i| design[i] + model.dl_mm[i]);
    // The nominal tip of this tool at home: the reference tool's, moved along the tool axis.
    let extra = input.tool_length_mm - m.workspace.reference_tool_mm;
    let start = Pose {
        position: m.home.position - m.home.rotation * nalgebra::Vector3::z() * extra,
        rotation: m.home.rotation,
    };
    let solved = forward(
        &model.geometry,
        &home_offsets_mm,
        &start,
        &ForwardOptions::default(),
    )
    .map_err(|e| ExportError::Home(e.to_string()))?;
    Ok(Homing {
        home_offsets_mm,
        home_pose: solved.pose,
    })
}
