//! A machine with identified parameters folded in, and back: the calibrated model as a machine
//! file (base joints `Q + ΔQ`, strut offsets `+ ΔL`), and the parameters that make one machine
//! file into another of the same machine.

use nalgebra::Vector3;

use crate::model::machine::{Machine, STRUTS};
use crate::model::params::KinematicParams;

impl Machine {
    /// The machine as hexacal's machine TOML, with `params` folded in: base joints `Q + ΔQ`,
    /// strut offsets `+ ΔL`. What a calibrated controller model is, usable as `--machine`.
    pub fn to_toml_with(&self, params: &KinematicParams, header: &str) -> String {
        use std::fmt::Write as _;
        let mut t = String::new();
        for line in header.lines() {
            let _ = writeln!(t, "# {line}");
        }
        let _ = writeln!(t, "name = {:?}", self.name);
        let _ = writeln!(t, "base_joints_mm = [");
        for i in 0..STRUTS {
            let q = self.base_joints[i] + Vector3::from(params.dq_mm[i]);
            let _ = writeln!(t, "    [{:.9}, {:.9}, {:.9}],", q.x, q.y, q.z);
        }
        let _ = writeln!(t, "]\nplatform_joints_mm = [");
        for p in &self.platform_joints_nose {
            let _ = writeln!(t, "    [{:.9}, {:.9}, {:.9}],", p.x, p.y, p.z);
        }
        let offsets: Vec<String> = (0..STRUTS)
            .map(|i| format!("{:.6}", (self.strut_offsets_mm[i] + params.dl_mm[i]) * 1e3))
            .collect();
        let _ = writeln!(t, "]\nstrut_length_offsets_um = [{}]", offsets.join(", "));
        let h = self.home.to_array();
        let _ = writeln!(
            t,
            "home_pose = [{}, {}, {}, {}, {}, {}]",
            h[0], h[1], h[2], h[3], h[4], h[5]
        );
        let _ = writeln!(
            t,
            "\n[stroke]\nmin_mm = {}\nmax_mm = {}",
            self.stroke.min_mm, self.stroke.max_mm
        );
        let jl = &self.joint_limits;
        let _ = writeln!(
            t,
            "\n[joint_limits]\nbase_max_tilt_deg = {}\nplatform_max_tilt_deg = {}",
            jl.base_max_tilt_deg, jl.platform_max_tilt_deg
        );
        let ws = &self.workspace;
        let _ = writeln!(
            t,
            "\n[workspace]\nradius_mm = {}\nz_min_mm = {}\nz_max_mm = {}\nmax_tilt_deg = {}\nreference_tool_mm = {}",
            ws.radius_mm, ws.z_min_mm, ws.z_max_mm, ws.max_tilt_deg, ws.reference_tool_mm
        );
        if let Some(v) = self.platform_joint_sigma_um {
            let _ = writeln!(t, "\n[uncertainty]\nplatform_joints_um = {v}");
        }
        t
    }

    /// The parameters that make `self` (the nominal machine) into `model`: `ΔQ = Q' − Q`,
    /// `ΔL = offsets' − offsets`. `None` when `model` is not a model of this machine (another
    /// name, other platform joints or limits).
    pub fn params_of(&self, model: &Machine) -> Option<KinematicParams> {
        let same = model.name == self.name
            && model.platform_joints_nose == self.platform_joints_nose
            && model.stroke == self.stroke
            && model.workspace == self.workspace;
        if !same {
            return None;
        }
        let mut p = KinematicParams::zero();
        for i in 0..STRUTS {
            p.dq_mm[i] = (model.base_joints[i] - self.base_joints[i]).into();
            p.dl_mm[i] = model.strut_offsets_mm[i] - self.strut_offsets_mm[i];
        }
        Some(p)
    }
}
