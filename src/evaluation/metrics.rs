//! Circular-test metrics of Table III and ISO 230-4 from ball-bar traces: centre deviation,
//! mean radial error, circularity about the least-squares centre (G), radial deviation F, and
//! the bi-directional values when CW and CCW traces exist.

use serde::{Deserialize, Serialize};

use crate::measurement::circle::fit_circle;
use crate::measurement::traces::Trace;

/// Metrics of one trace (one direction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceMetrics {
    /// Least-squares centre minus the fixed ball, in the test plane, µm.
    pub center_offset_um: [f64; 2],
    /// Its length, µm.
    pub center_deviation_um: f64,
    /// Mean of (measured radius − R̂), µm.
    pub mean_radial_um: f64,
    /// Circular deviation G: max − min radius about the least-squares centre, µm.
    pub circularity_um: f64,
    /// Radial deviation F: largest (measured − R̂), µm.
    pub f_max_um: f64,
    /// Radial deviation F: smallest (measured − R̂), µm.
    pub f_min_um: f64,
}

/// Trace points in the test plane relative to the fixed ball, mm.
fn points(trace: &Trace, radius_mm: f64) -> Vec<[f64; 2]> {
    trace
        .angles_deg
        .iter()
        .zip(&trace.deviation_um)
        .map(|(a, d)| {
            let r = radius_mm + d * 1e-3;
            let t = a.to_radians();
            [r * t.cos(), r * t.sin()]
        })
        .collect()
}

/// Metrics of a set of traces taken together (one trace: uni-directional; CW + CCW:
/// bi-directional, about one common least-squares centre). `None` for fewer than 3 samples.
pub fn circle_metrics(traces: &[&Trace], radius_mm: f64) -> Option<TraceMetrics> {
    let pts: Vec<[f64; 2]> = traces.iter().flat_map(|t| points(t, radius_mm)).collect();
    let devs: Vec<f64> = traces
        .iter()
        .flat_map(|t| t.deviation_um.iter().copied())
        .collect();
    let fit = fit_circle(&pts)?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &pts {
        let r = (p[0] - fit.center[0]).hypot(p[1] - fit.center[1]);
        lo = lo.min(r);
        hi = hi.max(r);
    }
    let mean = devs.iter().sum::<f64>() / devs.len() as f64;
    let offset = [fit.center[0] * 1e3, fit.center[1] * 1e3];
    Some(TraceMetrics {
        center_offset_um: offset,
        center_deviation_um: offset[0].hypot(offset[1]),
        mean_radial_um: mean,
        circularity_um: (hi - lo) * 1e3,
        f_max_um: devs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        f_min_um: devs.iter().copied().fold(f64::INFINITY, f64::min),
    })
}
