//! A study's jig views: [`crate::evaluation::jig`] bound to the study's machine, plan, scenario
//! and each scheme's calibration, so that views, plots and reports ask the study by scheme.

use crate::calibration::Identification;
use crate::evaluation::TraceMetrics;
use crate::evaluation::jig::{Experiment, IterationSel, JigError, TraceView};
use crate::measurement::plan::Direction;
use crate::measurement::{Scheme, TraceSet};
use crate::model::KinematicParams;
use crate::study::{SchemeResult, Study};

impl Study {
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
        let calibration = self.result(scheme).and_then(SchemeResult::calibration);
        self.experiment()
            .trace_views(calibration, test, directions, iteration)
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
