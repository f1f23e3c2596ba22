//! A study's jig views: [`crate::evaluation::jig`] bound to the study's machine, plan, scenario
//! and each scheme's calibration, so that views, plots and reports ask the study by scheme.

use crate::calibration::Identification;
use crate::evaluation::TraceMetrics;
use crate::evaluation::jig::{Experiment, IterationSel, JigError, TraceView};
use crate::evaluation::metrics::circle_metrics;
use crate::measurement::plan::Direction;
use crate::measurement::{Scheme, TraceSet};
use crate::model::KinematicParams;
use crate::study::{SchemeResult, Study};

impl Study {
    /// An error for a scheme of [`Study::pending`] (but the uncalibrated machine, whose jig
    /// views need no result: its model is the nominal one).
    fn check_computed(&self, scheme: Scheme) -> Result<(), JigError> {
        match scheme != Scheme::Default && self.pending().contains(&scheme) {
            true => Err(JigError::Pending(scheme)),
            false => Ok(()),
        }
    }

    /// The machine, plan and scenario of the study.
    pub fn experiment(&self) -> Experiment<'_> {
        Experiment {
            machine: &self.machine,
            plan: &self.plan,
            scenario: &self.scenario,
        }
    }

    /// The jig views of `test` under `scheme` in each of `directions` at `iteration`
    /// ([`Experiment::trace_views`]). Default is the uncalibrated machine.
    pub fn trace_views(
        &self,
        scheme: Scheme,
        test: &str,
        directions: &[Direction],
        iteration: IterationSel,
    ) -> Result<Vec<TraceView>, JigError> {
        // A scheme not computed yet is not the uncalibrated machine.
        self.check_computed(scheme)?;
        let calibration = self.result(scheme).and_then(SchemeResult::calibration);
        let mut views = self
            .experiment()
            .trace_views(calibration, test, directions, iteration)?;
        // Measured jig data: the jig test with an iteration's model is the measurement less
        // that model's prediction of it, and the uncalibrated machine is the measurement itself.
        if let Some(m) = self.measured.as_ref().filter(|m| m.table_from_measurement) {
            for (view, direction) in views.iter_mut().zip(directions) {
                if scheme == m.scheme && !view.calibration_um.is_empty() {
                    view.theta = view.calibration_theta.clone();
                    view.measured_um = view
                        .calibration_um
                        .iter()
                        .zip(&view.predicted_um)
                        .map(|(c, p)| c - p)
                        .collect();
                    view.work_offset_mm = [0.0, 0.0];
                } else if scheme == Scheme::Default
                    && let Some(t) = self
                        .result(m.scheme)
                        .and_then(|r| r.traces.as_ref())
                        .and_then(|set| {
                            set.traces
                                .iter()
                                .find(|t| t.test == test && t.direction == *direction)
                        })
                {
                    view.theta = t.angles_deg.iter().map(|a| a.to_radians()).collect();
                    view.measured_um = t.deviation_um.clone();
                    view.work_offset_mm = [0.0, 0.0];
                }
            }
        }
        Ok(views)
    }

    /// [`Study::trace_views`] in one direction.
    pub fn trace_view(
        &self,
        scheme: Scheme,
        test: &str,
        direction: Direction,
        iteration: IterationSel,
    ) -> Result<TraceView, JigError> {
        let views = self.trace_views(scheme, test, &[direction], iteration)?;
        views.into_iter().next().ok_or(JigError::NoDirection)
    }

    /// Every test's jig metrics (CCW) with the controller on `scheme`'s final model
    /// ([`Experiment::test_metrics`]).
    pub fn test_metrics(
        &self,
        scheme: Scheme,
    ) -> Result<Vec<(String, Option<TraceMetrics>)>, JigError> {
        self.check_computed(scheme)?;
        if let Some(m) = self.measured.as_ref().filter(|m| m.table_from_measurement) {
            let set = if scheme == m.scheme {
                Some(&m.residual)
            } else if scheme == Scheme::Default {
                self.result(m.scheme).and_then(|r| r.traces.as_ref())
            } else {
                None
            };
            if let Some(set) = set {
                return Ok(measured_metrics(self, set));
            }
        }
        let params = self
            .result(scheme)
            .map_or(KinematicParams::zero(), |r| r.model);
        self.experiment().test_metrics(&params)
    }
}

impl SchemeResult {
    /// The scheme's calibration traces and identification (none for Default).
    pub fn calibration(&self) -> Option<(&TraceSet, &Identification)> {
        Some((self.traces.as_ref()?, self.identification.as_ref()?))
    }
}

/// Every test's metrics (CCW) from measured traces, the centre zeroed on the first evaluation
/// position's, as the jig views of a simulated study are.
fn measured_metrics(study: &Study, set: &TraceSet) -> Vec<(String, Option<TraceMetrics>)> {
    let ccw = |name: &str| {
        set.traces
            .iter()
            .find(|t| t.test == name && t.direction == Direction::Ccw)
    };
    let metrics = |name: &str| ccw(name).and_then(|t| circle_metrics(&[t], set.radius_mm));
    let zero = study
        .plan
        .evaluation
        .positions
        .first()
        .and_then(|n| metrics(n))
        .map_or([0.0, 0.0], |m| m.center_offset_um);
    study
        .plan
        .test_names()
        .into_iter()
        .map(|name| {
            let m = metrics(&name).map(|mut m| {
                m.center_offset_um = [
                    m.center_offset_um[0] - zero[0],
                    m.center_offset_um[1] - zero[1],
                ];
                m.center_deviation_um = m.center_offset_um[0].hypot(m.center_offset_um[1]);
                m
            });
            (name, m)
        })
        .collect()
}
