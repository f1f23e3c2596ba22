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
    metrics_of(&pts, traces.iter().map(|t| t.deviation_um.as_slice()))
}

/// [`circle_metrics`] of the traces together and of each one alone, with each trace's points
/// computed once. `None` when the traces together have fewer than 3 samples.
pub fn combined_and_single_metrics(
    traces: &[&Trace],
    radius_mm: f64,
) -> Option<(TraceMetrics, Vec<Option<TraceMetrics>>)> {
    let per_trace: Vec<Vec<[f64; 2]>> = traces.iter().map(|t| points(t, radius_mm)).collect();
    let all: Vec<[f64; 2]> = per_trace.iter().flatten().copied().collect();
    let combined = metrics_of(&all, traces.iter().map(|t| t.deviation_um.as_slice()))?;
    let single = per_trace
        .iter()
        .zip(traces)
        .map(|(pts, t)| metrics_of(pts, std::iter::once(t.deviation_um.as_slice())))
        .collect();
    Some((combined, single))
}

/// Metrics of `pts` (the points of the traces whose deviations are `devs`).
fn metrics_of<'a>(
    pts: &[[f64; 2]],
    devs: impl Iterator<Item = &'a [f64]> + Clone,
) -> Option<TraceMetrics> {
    let fit = fit_circle(pts)?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in pts {
        let (dx, dy) = (p[0] - fit.center[0], p[1] - fit.center[1]);
        // Plain square root: the coordinates are millimetres, far from over- or underflow.
        let r = (dx * dx + dy * dy).sqrt();
        lo = lo.min(r);
        hi = hi.max(r);
    }
    let count: usize = devs.clone().map(<[f64]>::len).sum();
    let mean = devs.clone().flatten().sum::<f64>() / count as f64;
    let offset = [fit.center[0] * 1e3, fit.center[1] * 1e3];
    Some(TraceMetrics {
        center_offset_um: offset,
        center_deviation_um: offset[0].hypot(offset[1]),
        mean_radial_um: mean,
        circularity_um: (hi - lo) * 1e3,
        f_max_um: devs
            .clone()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        f_min_um: devs.flatten().copied().fold(f64::INFINITY, f64::min),
    })
}
