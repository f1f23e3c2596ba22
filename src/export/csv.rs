//! The identified model as CSV: one row per strut, its ΔL and ΔQ (µm) and its base joint in
//! the identified model (mm), after `#` lines with the provenance.

use super::{ExportInput, header_lines};
use crate::model::STRUTS;

/// The CSV text.
pub fn write(input: &ExportInput<'_>) -> String {
    let m = input.machine;
    let p = input.params;
    let mut t = String::new();
    for line in header_lines(input, "the identified parameters") {
        t.push_str(&format!("# {line}\n"));
    }
    t.push_str("strut,dL_um,dQ_x_um,dQ_y_um,dQ_z_um,base_x_mm,base_y_mm,base_z_mm\n");
    for i in 0..STRUTS {
        let q = m.base_joints[i] + nalgebra::Vector3::from(p.dq_mm[i]);
        t.push_str(&format!(
            "{},{:.6},{:.6},{:.6},{:.6},{:.9},{:.9},{:.9}\n",
            i + 1,
            p.dl_mm[i] * 1e3,
            p.dq_mm[i][0] * 1e3,
            p.dq_mm[i][1] * 1e3,
            p.dq_mm[i][2] * 1e3,
            q.x,
            q.y,
            q.z
        ));
    }
    t
}
