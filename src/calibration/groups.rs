//! Which traces of a problem visit the same poses, so that a pass solves them once.

use std::sync::Arc;

use crate::calibration::prepared::PreparedTrace;
use crate::model::STRUTS;

/// Traces that visit the same poses of one test (the CCW and CW runs of a circle sample the
/// same angles). The model's prediction depends on the pose alone, so it is solved once, for
/// the first trace, and its deviations and rows serve the others.
#[derive(Clone, Debug)]
pub(crate) struct TraceGroup {
    /// The trace whose poses are solved.
    pub(crate) primary: usize,
    /// Each other trace, with the primary's sample index for each of its samples.
    pub(crate) twins: Vec<(usize, Arc<[usize]>)>,
}

/// Commanded lengths closer than this are the same command, mm (far below the 0.1 µm a
/// ball bar resolves, far above the rounding of two ways of computing one pose).
const SAME_COMMAND_MM: f64 = 1e-9;

/// Groups the traces that visit the same poses (see [`TraceGroup`]).
pub(crate) fn group_traces(traces: &[PreparedTrace]) -> Vec<TraceGroup> {
    let mut groups: Vec<TraceGroup> = Vec::new();
    'next: for (i, t) in traces.iter().enumerate() {
        for g in &mut groups {
            if let Some(map) = sample_map(&traces[g.primary], t) {
                g.twins.push((i, map.into()));
                continue 'next;
            }
        }
        groups.push(TraceGroup {
            primary: i,
            twins: Vec::new(),
        });
    }
    groups
}

/// For each sample of `t`, the sample of `primary` with the same command, when the two traces
/// belong to one test (leave-one-test-out drops a test's groups whole), share its geometry and
/// ball, and every sample has its match.
fn sample_map(primary: &PreparedTrace, t: &PreparedTrace) -> Option<Vec<usize>> {
    let same_test = primary.test == t.test
        && primary.nominal == t.nominal
        && primary.fixed_ball == t.fixed_ball
        && primary.centre_commanded == t.centre_commanded
        && primary.theta.len() == t.theta.len();
    if !same_test {
        return None;
    }
    let tau = std::f64::consts::TAU;
    let mut order: Vec<(f64, usize)> = primary
        .theta
        .iter()
        .enumerate()
        .map(|(j, th)| (th.rem_euclid(tau), j))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let same = |a: &[f64; STRUTS], b: &[f64; STRUTS]| {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= SAME_COMMAND_MM)
    };
    t.theta
        .iter()
        .zip(&t.commanded)
        .map(|(th, cmd)| {
            let a = th.rem_euclid(tau);
            let k = order.partition_point(|(o, _)| *o < a);
            // The nearest angle either side, also across 0 / 2π.
            [
                k.checked_sub(1),
                Some(k % order.len().max(1)),
                Some(0),
                order.len().checked_sub(1),
            ]
            .into_iter()
            .flatten()
            .filter_map(|c| order.get(c).map(|o| o.1))
            .find(|&j| same(&primary.commanded[j], cmd))
        })
        .collect()
}
