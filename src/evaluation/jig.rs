//! The jig tests a view shows: a test's circle run on the jig plate with the controller on an
//! iteration's model, its work offset zeroed at the first evaluation position (the rule of
//! Section IV, [`work_offset_mm`]), beside the scheme's calibration trace of that test and the
//! model's prediction of it; and every test's circularity and centre deviation under a model.
//! Views and reports read these; nothing here draws.

use crate::calibration::Identification;
use crate::evaluation::metrics::{TraceMetrics, circle_metrics};
use crate::measurement::ballbar::{SamplingOptions, SimulationError, simulate};
use crate::measurement::plan::{Direction, ResolvedTest, TestPlan};
use crate::measurement::scenario::{Scenario, streams};
use crate::measurement::scheme::Scheme;
use crate::measurement::traces::{Trace, TraceSet};
use crate::model::{KinematicParams, Machine};

/// The setting of an experiment: the machine, the plan and the truth it is measured under.
#[derive(Clone, Copy, Debug)]
pub struct Experiment<'a> {
    /// The machine.
    pub machine: &'a Machine,
    /// The plan (tests, jig, evaluation positions).
    pub plan: &'a TestPlan,
    /// The scenario (the truth and the instruments).
    pub scenario: &'a Scenario,
}

/// Which calibration iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum IterationSel {
    /// A given one, 0 being the prior (clamped to the last).
    Index(usize),
    /// The converged one.
    #[default]
    Last,
}

/// Why a jig view could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JigError {
    /// No such test in the plan.
    #[error("unknown test `{name}`: the plan has {known}")]
    UnknownTest {
        /// Asked for.
        name: String,
        /// What there is.
        known: String,
    },
    /// A view was asked for in no direction.
    #[error("no direction was asked for")]
    NoDirection,
    /// The jig test cannot be run with this model.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The scheme's model is still being computed (a study of some schemes first).
    #[error("{0} is still being computed")]
    Pending(crate::measurement::Scheme),
}

/// The trajectory data of one test under one scheme at one iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceView {
    /// Commanded angles of the jig test, rad.
    pub theta: Vec<f64>,
    /// The jig circular test (fixed ball in its bore) measured with the controller running on
    /// this iteration's model, µm: the paper's Fig. 6 trajectory.
    pub measured_um: Vec<f64>,
    /// Commanded angles of the scheme's calibration trace of this test, rad.
    pub calibration_theta: Vec<f64>,
    /// The scheme's calibration measurement of this test, µm (empty for Default).
    pub calibration_um: Vec<f64>,
    /// The model's prediction of that measurement at this iteration, µm (empty for Default).
    pub predicted_um: Vec<f64>,
    /// Iteration shown.
    pub iteration: usize,
    /// Iterations available after the prior.
    pub iterations: usize,
    /// Parameters at that iteration.
    pub params: KinematicParams,
    /// Work offset applied to the jig test (zeroed at the first evaluation position), mm.
    pub work_offset_mm: [f64; 2],
}

/// The work offset that zeroes the least-squares centre of `reference` (the first evaluation
/// position's traces, measured together), mm: Table III's rule, used wherever a jig test is
/// shown. `None` when the traces hold too few samples for a circle.
pub fn work_offset_mm(reference: &[&Trace], radius_mm: f64) -> Option<[f64; 2]> {
    let m = circle_metrics(reference, radius_mm)?;
    Some(offset_of(&m))
}

/// The work offset that zeroes the centre of a circle with metrics `m`, mm.
pub(crate) fn offset_of(m: &TraceMetrics) -> [f64; 2] {
    [-m.center_offset_um[0] * 1e-3, -m.center_offset_um[1] * 1e-3]
}

impl Experiment<'_> {
    /// The error for a test the plan does not have.
    pub(crate) fn unknown_test(&self, name: &str) -> JigError {
        JigError::UnknownTest {
            name: name.to_string(),
            known: self.plan.test_names().join(", "),
        }
    }

    /// The jig test `t` in each of `directions` with the controller on `params`, measured as
    /// Section IV measures it (the machine is solved along the circle once for all of them).
    pub fn jig_run(
        &self,
        params: &KinematicParams,
        t: &ResolvedTest,
        directions: &[Direction],
    ) -> Result<TraceSet, SimulationError> {
        let sampling = SamplingOptions {
            samples_per_circle: self.plan.samples_per_circle,
            directions: directions.to_vec(),
        };
        simulate(
            self.machine,
            self.plan,
            std::slice::from_ref(t),
            self.scenario,
            Scheme::Proposed,
            params,
            &sampling,
            streams::EVALUATE,
        )
    }

    /// Every test's jig circle in the plan's directions with the controller on `params`: the
    /// evaluation positions first, in their order, then the plan's other tests, drawn from
    /// `stream` as Section IV's re-measurement draws them (so that the positions' traces are
    /// Table III's own), with the work offset zeroed by Table III's rule (the first position's
    /// centre, both directions together, measured first without an offset). With the tests in
    /// that order.
    pub fn jig_set(
        &self,
        params: &KinematicParams,
        stream: u64,
    ) -> Result<(TraceSet, Vec<ResolvedTest>, [f64; 2]), JigError> {
        let sampling = SamplingOptions::standard(self.plan);
        let mut tests: Vec<ResolvedTest> = self
            .plan
            .evaluation
            .positions
            .iter()
            .filter_map(|n| self.plan.resolve(n))
            .collect();
        for t in self.plan.resolved_tests() {
            if !tests.iter().any(|u| u.name == t.name) {
                tests.push(t);
            }
        }
        let run = |tests: &[ResolvedTest]| {
            simulate(
                self.machine,
                self.plan,
                tests,
                self.scenario,
                Scheme::Proposed,
                params,
                &sampling,
                stream,
            )
        };
        let offset = match self.plan.evaluation.positions.is_empty() {
            true => [0.0, 0.0],
            false => {
                let raw = run(&tests[..1])?;
                let traces: Vec<&Trace> = raw.traces.iter().collect();
                work_offset_mm(&traces, self.plan.radius_mm).unwrap_or([0.0, 0.0])
            }
        };
        for t in &mut tests {
            t.work_offset_mm = offset;
        }
        Ok((run(&tests)?, tests, offset))
    }
}

/// The calibration side of a view: the scheme's measurement of the test and the model's
/// prediction at the iteration (nothing for the uncalibrated machine), and that iteration's
/// parameters.
pub(crate) fn calibration_view(
    calibration: Option<(&TraceSet, &Identification)>,
    test: &str,
    direction: Direction,
    iteration: IterationSel,
) -> TraceView {
    let mut view = TraceView {
        theta: Vec::new(),
        measured_um: Vec::new(),
        calibration_theta: Vec::new(),
        calibration_um: Vec::new(),
        predicted_um: Vec::new(),
        iteration: 0,
        iterations: 0,
        params: KinematicParams::zero(),
        work_offset_mm: [0.0, 0.0],
    };
    let Some((set, id)) = calibration else {
        return view;
    };
    view.iterations = id.iterations();
    view.iteration = match iteration {
        IterationSel::Last => view.iterations,
        IterationSel::Index(i) => i.min(view.iterations),
    };
    let Some(record) = id.history.get(view.iteration) else {
        return view;
    };
    view.params = record.params;
    if let Some(index) = set
        .traces
        .iter()
        .position(|t| t.test == test && t.direction == direction)
    {
        let trace = &set.traces[index];
        view.calibration_theta = trace.angles_deg.iter().map(|a| a.to_radians()).collect();
        match record.traces.as_ref().and_then(|f| f.get(index)) {
            Some(fit) => {
                view.calibration_um = fit.measured_um.iter().map(|v| f64::from(*v)).collect();
                view.predicted_um = fit.predicted_um.iter().map(|v| f64::from(*v)).collect();
            }
            None => view.calibration_um = trace.deviation_um.clone(),
        }
    }
    view
}
