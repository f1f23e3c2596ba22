//! A study's jig views: [`crate::evaluation::jig`] bound to the study's machine, plan, scenario
//! and each scheme's calibration, so that views, plots and reports ask the study by scheme.

use crate::calibration::Identification;
use crate::evaluation::jig::{Experiment, IterationSel, JigError, TraceView, calibration_view};
use crate::measurement::plan::Direction;
use crate::measurement::{Scheme, TraceSet};
use crate::study::{SchemeResult, Study};

impl Study {
    /// An error for a scheme of [`Study::pending`] (but the uncalibrated machine, whose jig
    /// views need no result: its model is the nominal one).
    pub(super) fn check_computed(&self, scheme: Scheme) -> Result<(), JigError> {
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

    /// The jig views of `test` under `scheme` in each of `directions` at `iteration`: the
    /// calibration side from the scheme's identification, the jig test from
    /// [`Study::jig_set`] (so every view of a test shows the traces its figures come from).
    /// Default is the uncalibrated machine.
    pub fn trace_views(
        &self,
        scheme: Scheme,
        test: &str,
        directions: &[Direction],
        iteration: IterationSel,
    ) -> Result<Vec<TraceView>, JigError> {
        // A scheme not computed yet is not the uncalibrated machine.
        self.check_computed(scheme)?;
        if self.plan.resolve(test).is_none() {
            return Err(self.experiment().unknown_test(test));
        }
        let calibration = self.result(scheme).and_then(SchemeResult::calibration);
        let jig = self.jig_set(scheme, iteration)?;
        Ok(directions
            .iter()
            .map(|&direction| {
                let mut view = calibration_view(calibration, test, direction, iteration);
                view.work_offset_mm = jig.work_offset_mm;
                if let Some(t) = jig
                    .set
                    .traces
                    .iter()
                    .find(|t| t.test == test && t.direction == direction)
                {
                    view.theta = t.angles_deg.iter().map(|a| a.to_radians()).collect();
                    view.measured_um = t.deviation_um.clone();
                }
                view
            })
            .collect())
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
}

impl SchemeResult {
    /// The scheme's calibration traces and identification (none for Default).
    pub fn calibration(&self) -> Option<(&TraceSet, &Identification)> {
        Some((self.traces.as_ref()?, self.identification.as_ref()?))
    }
}
