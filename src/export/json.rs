//! The identified model as JSON: the parameters (µm), the joints of the identified model (mm)
//! and the provenance.

use serde_json::json;

use super::ExportInput;
use crate::model::STRUTS;

/// The JSON text.
pub fn write(input: &ExportInput<'_>) -> String {
    let m = input.machine;
    let p = input.params;
    let g = p.apply_to(&m.geometry(0.0));
    let v = json!({
        "format": "hexacal-export/1",
        "hexacal": env!("CARGO_PKG_VERSION"),
        "machine": m.name,
        "source": input.provenance.source,
        "identified": input.provenance.created,
        "exported": crate::input::utc_date_today(),
        "inputs": input.provenance.inputs.iter().map(|f| json!({"file": f.file, "sha256": f.sha256})).collect::<Vec<_>>(),
        "dL_um": p.dl_mm.iter().map(|v| v * 1e3).collect::<Vec<_>>(),
        "dQ_um": p.dq_mm.iter().map(|q| q.map(|v| v * 1e3)).collect::<Vec<_>>(),
        "base_joints_mm": (0..STRUTS).map(|i| [g.base[i].x, g.base[i].y, g.base[i].z]).collect::<Vec<_>>(),
        "platform_joints_nose_mm": (0..STRUTS).map(|i| [g.platform[i].x, g.platform[i].y, g.platform[i].z]).collect::<Vec<_>>(),
        "strut_length_offsets_um": (0..STRUTS).map(|i| (m.strut_offsets_mm[i] + p.dl_mm[i]) * 1e3).collect::<Vec<_>>(),
    });
    format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
}
