//! A problem given another measurement of the same traces: a what-if edit or a Monte Carlo run
//! measures the same circles on the same machine again, and only the deviations differ. The
//! prepared traces are kept, and so is what the first pass predicted from them (see
//! [`crate::calibration::solver::Start`]).

use std::sync::atomic::{AtomicU64, Ordering};

use crate::calibration::prepared::measured_of;
use crate::calibration::problem::Problem;
use crate::measurement::traces::{Trace, TraceSet};
use crate::model::{KinematicParams, Machine};

/// Numbers the problems prepared in this process, so that a start made on one is known to
/// belong to it and to the problems remeasured from it.
static PREPARED: AtomicU64 = AtomicU64::new(0);

/// What a problem was prepared from, less the measured values.
#[derive(Clone, Debug)]
pub(crate) struct Source {
    /// Shared by the problems remeasured from one preparation.
    pub(crate) id: u64,
    machine: Machine,
    controller: KinematicParams,
    /// The traces without their deviations.
    traces: Vec<Trace>,
}

impl Source {
    /// Of a problem prepared from `set` on `machine`.
    pub(crate) fn of(machine: &Machine, set: &TraceSet) -> Self {
        Self {
            id: PREPARED.fetch_add(1, Ordering::Relaxed),
            machine: machine.clone(),
            controller: set.controller,
            traces: set
                .traces
                .iter()
                .map(|t| Trace {
                    deviation_um: Vec::new(),
                    ..t.clone()
                })
                .collect(),
        }
    }
}

/// Whether two traces are the same trace measured again: every field but the deviations, and
/// as many of those. (Destructured, so that a new field of a trace must be thought of here.)
fn same_trace(a: &Trace, b: &Trace) -> bool {
    let Trace {
        test,
        direction,
        holder,
        tool_length_mm,
        center_mm,
        orientation_deg,
        fixed_ball_mm,
        angles_deg,
        deviation_um: _,
    } = a;
    *test == b.test
        && *direction == b.direction
        && *holder == b.holder
        && *tool_length_mm == b.tool_length_mm
        && *center_mm == b.center_mm
        && *orientation_deg == b.orientation_deg
        && *fixed_ball_mm == b.fixed_ball_mm
        && *angles_deg == b.angles_deg
        && b.deviation_um.len() == b.angles_deg.len()
}

impl Problem {
    /// This problem with `set`'s measurement, where `set` measured the same traces (every
    /// field but the deviations) with the same scheme, radius and controller on the same
    /// machine; `None` where anything else differs. The prepared traces and their grouping are
    /// kept, and a start made on this problem serves the new one.
    pub fn remeasured(&self, machine: &Machine, set: &TraceSet) -> Option<Self> {
        let s = &self.source;
        let same = set.scheme == self.scheme
            && set.radius_mm == self.radius_mm
            && set.controller == s.controller
            && *machine == s.machine
            && set.traces.len() == s.traces.len()
            && s.traces
                .iter()
                .zip(&set.traces)
                .all(|(a, b)| same_trace(a, b));
        if !same {
            return None;
        }
        let measured = self
            .traces
            .iter()
            .zip(&set.traces)
            .map(|(p, t)| measured_of(set.scheme, &p.unit, &t.deviation_um, set.radius_mm))
            .collect();
        Some(Self {
            measured,
            ..self.clone()
        })
    }

    /// The number of the preparation this problem comes from.
    pub(crate) fn preparation(&self) -> u64 {
        self.source.id
    }
}
