//! LinuxCNC's genhexkins. Its conventions, from its source: six struts numbered from 0; the
//! pose is the control point's position in the world (machine) frame and A, B, C with
//! `R = Rz(C)·Ry(B)·Rx(A)` (posemath's RPY: roll about X, pitch about Y, yaw about Z), as
//! hexacal's; `genhexkins.base.N.*` are the base joints in the world frame;
//! `genhexkins.platform.N.*` the platform joints in the frame of the control point; a joint
//! position is the strut's length `|p + R·a − b|`. So the platform joints are written in the
//! frame of the tool's tip (the moving ball's centre in a ball-bar test: the spindle-nose
//! joints plus the tool length along z), with the tool offset pin left at 0, and the base
//! joints as identified, `Q + ΔQ`. A strut that is `ΔL` longer than its joint position says is
//! corrected where the joint's position is set, at homing: each joint's `HOME_OFFSET` (and
//! `HOME`, to stay where it is) grows by `ΔL`, in INI form. Units: mm, as the INI's
//! `LINEAR_UNITS = mm` must then say.

use super::{ExportInput, header_lines};
use crate::model::kinematics::inverse;
use crate::model::{STRUTS, StrutModel};

/// The HAL lines and the INI sections.
pub fn write(input: &ExportInput<'_>) -> String {
    let m = input.machine;
    let g = input.params.apply_to(&m.geometry(input.tool_length_mm));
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
    // The INI part. At the home switch a strut has its physical length, which the design's
    // HOME_OFFSET (the strut's length at the home pose by the machine file's geometry) takes it
    // to be; it is ΔL longer, so the joint's position is set ΔL higher there.
    let offsets = home_offsets_mm(input);
    let design = inverse(&input.machine.geometry(input.tool_length_mm), &m.home);
    let h = m.home.to_array();
    t.push_str("#\n# INI: in each [JOINT_N] of the configuration, the strut reference-length corrections ΔL as\n");
    t.push_str(&format!(
        "# the joints' home offsets: HOME_OFFSET = the strut's design length at [TRAJ] HOME = {} {} {} {} {} {}, plus ΔL\n",
        h[0], h[1], h[2], h[3], h[4], h[5]
    ));
    let model = StrutModel::new(m, input.tool_length_mm, input.params);
    for i in 0..STRUTS {
        t.push_str(&format!(
            "# [JOINT_{i}]  design {:.6} mm, ΔL {:+.6} mm\n# HOME_OFFSET = {:.6}\n# HOME = {:.6}\n",
            design[i], model.dl_mm[i], offsets[i], offsets[i]
        ));
    }
    t
}

/// The home offsets the export gives, per joint, mm: the design length at the home pose plus
/// the strut's ΔL (the machine's own offsets and the identified ones).
pub fn home_offsets_mm(input: &ExportInput<'_>) -> [f64; STRUTS] {
    let model = StrutModel::new(input.machine, input.tool_length_mm, input.params);
    let design = inverse(
        &input.machine.geometry(input.tool_length_mm),
        &input.machine.home,
    );
    std::array::from_fn(|i| design[i] + model.dl_mm[i])
}
