//! Two calibrations of one machine compared parameter by parameter, in units of their combined
//! σ: is this calibration consistent with the last one within its uncertainty?

use serde::Serialize;

use super::{HistoryError, Kind, Record};

/// A change is called significant beyond this many combined σ (a 3σ change of a consistent
/// machine comes by chance about once in 370 parameters).
pub const SIGNIFICANT_SIGMAS: f64 = 3.0;

/// One parameter of two calibrations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Change {
    pub name: String,
    pub before_um: f64,
    pub after_um: f64,
    /// `after - before`, µm.
    pub delta_um: f64,
    /// √(σ_before² + σ_after²), µm: two calibrations' errors are independent.
    pub sigma_um: f64,
    /// `delta / sigma`.
    pub sigmas: f64,
    pub significant: bool,
}

/// The comparison of two calibrations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    pub before: i64,
    pub after: i64,
    pub machine: String,
    pub changes: Vec<Change>,
}

impl Comparison {
    /// The significant changes.
    pub fn significant(&self) -> impl Iterator<Item = &Change> {
        self.changes.iter().filter(|c| c.significant)
    }
}

/// Compares calibration `a` (the earlier) with `b`. Records of two machines, or one that is no
/// calibration, are refused: their parameters are not of one model.
pub fn compare(a: &Record, b: &Record, file: &str) -> Result<Comparison, HistoryError> {
    let refuse = |message: String| HistoryError {
        file: file.to_string(),
        message,
    };
    for r in [a, b] {
        if r.data.kind != Kind::Calibration || r.data.parameters.is_empty() {
            return Err(refuse(format!(
                "record {} is a {}, not a calibration: only calibrations have parameters to compare",
                r.id,
                r.data.kind.as_str()
            )));
        }
    }
    if (a.data.machine.as_str(), a.data.serial.as_str())
        != (b.data.machine.as_str(), b.data.serial.as_str())
    {
        return Err(refuse(format!(
            "record {} is of {} (serial {:?}) and record {} of {} (serial {:?}): only one machine's calibrations compare",
            a.id, a.data.machine, a.data.serial, b.id, b.data.machine, b.data.serial
        )));
    }
    let mut changes = Vec::new();
    for p in &a.data.parameters {
        let Some(q) = b.data.parameters.iter().find(|q| q.name == p.name) else {
            continue;
        };
        let delta = q.value_um - p.value_um;
        let sigma = p.std_um.hypot(q.std_um);
        let sigmas = if sigma > 0.0 { delta / sigma } else { f64::NAN };
        changes.push(Change {
            name: p.name.clone(),
            before_um: p.value_um,
            after_um: q.value_um,
            delta_um: delta,
            sigma_um: sigma,
            sigmas,
            significant: sigmas.abs() > SIGNIFICANT_SIGMAS,
        });
    }
    Ok(Comparison {
        before: a.id,
        after: b.id,
        machine: a.data.machine.clone(),
        changes,
    })
}
