//! One study: a machine, a test plan and an error scenario, with the measurement, identification
//! and evaluation of every scheme — the whole Section IV experiment, and what the app shows.

pub mod bundle;
pub mod design;
mod figures;
mod inputs;
mod measured;
pub mod montecarlo;
pub mod progress;
mod views;

pub use figures::JigSet;
pub use inputs::{
    LoadError, StudyInputs, compute_schemes_after, compute_schemes_reporting, compute_study,
    compute_study_after,
};
pub use measured::Measured;

use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use crate::calibration::{
    CalibrationError, ErrorSources, Identification, Problem, SolverOptions, Start, identify_reusing,
};
use crate::evaluation::{SchemeEvaluation, evaluate_scheme};
use crate::measurement::ballbar::{
    RealisedCircles, SamplingOptions, SimulationError, check_test_reachable, measure,
    realise_circles,
};
use crate::measurement::plan::ResolvedTest;
use crate::measurement::scenario::streams;
use crate::measurement::{Scenario, Scheme, TestPlan, TraceSet};
use crate::model::{KinematicParams, Machine};

/// Why a study could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// A test or evaluation move cannot be run.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The identification failed.
    #[error("{scheme}: {reason}")]
    Calibration {
        /// Scheme.
        scheme: Scheme,
        /// Why.
        reason: CalibrationError,
    },
    /// A scheme's jig tests could not be made.
    #[error("{scheme}: {reason}")]
    Jig {
        /// Scheme.
        scheme: Scheme,
        /// Why.
        reason: crate::evaluation::JigError,
    },
}

/// One scheme's measurement, identification and evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct SchemeResult {
    /// The scheme.
    pub scheme: Scheme,
    /// Traces measured for the calibration (none for Default).
    pub traces: Option<TraceSet>,
    /// Identification (none for Default).
    pub identification: Option<Identification>,
    /// The model the controller runs on afterwards.
    pub model: KinematicParams,
    /// Section IV evaluation with that model.
    pub evaluation: SchemeEvaluation,
    /// What the identification leaves for the next study of the same traces.
    #[serde(skip)]
    pub(crate) reuse: Option<Arc<Reuse>>,
}

/// A scheme's prepared problem and the start of its identification: a study that measures the
/// same traces again (a what-if edit of the truth or the noise, a Monte Carlo run) prepares
/// nothing and solves one pass fewer (see [`Start`]).
pub(crate) struct Reuse {
    problem: Problem,
    start: Arc<Start>,
}

impl std::fmt::Debug for Reuse {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The prepared traces are thousands of samples: not for a log line.
        f.write_str("Reuse")
    }
}

/// `solver` with the uncertainty budget's inputs that `plan` and `machine` state: a study's
/// identification always takes them from its own files.
pub fn solver_for(solver: &SolverOptions, plan: &TestPlan, machine: &Machine) -> SolverOptions {
    SolverOptions {
        sources: ErrorSources::of(plan, machine),
        ..solver.clone()
    }
}

/// Settings of a study run.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// Sampling of the calibration tests.
    pub sampling: SamplingOptions,
    /// Sampling of the evaluation tests.
    pub evaluation_sampling: SamplingOptions,
    /// Identification settings.
    pub solver: SolverOptions,
}

impl StudyOptions {
    /// The plan's standard sampling for both.
    pub fn standard(plan: &TestPlan) -> Self {
        Self {
            sampling: SamplingOptions::standard(plan),
            evaluation_sampling: SamplingOptions::standard(plan),
            solver: SolverOptions::default(),
        }
    }
}

/// A computed study.
#[derive(Clone, Debug, Serialize)]
pub struct Study {
    /// The machine.
    #[serde(skip)]
    pub machine: Machine,
    /// The plan.
    pub plan: TestPlan,
    /// The scenario (the truth).
    pub scenario: Scenario,
    /// Default, Conv-A, Conv-B, Proposed.
    pub results: Vec<SchemeResult>,
    /// For a study of measured data: what was measured and what is known of the fit (`None`
    /// for a simulated study, whose scenario is the truth).
    pub measured: Option<Measured>,
    /// The samples per circle at which every test of the plan was found reachable on the
    /// machine: a study after it on the same machine and plan need not check again.
    #[serde(skip)]
    reachable_at: usize,
    /// What the schemes not computed yet need; `None` once every scheme is.
    #[serde(skip)]
    rest: Option<Arc<Rest>>,
    /// The jig sets made from it (see [`Study::jig_set`]).
    #[serde(skip)]
    jig_cache: figures::JigCache,
}

/// What a study of some schemes keeps for the others (see [`Study::run_schemes_after`]).
struct Rest {
    /// The schemes, in [`Scheme::ALL`] order.
    schemes: Vec<Scheme>,
    /// The plan's tests, and the machine realised along them for the calibrations.
    tests: Vec<ResolvedTest>,
    realised: RealisedCircles,
    options: StudyOptions,
    /// What the study before prepared for these schemes.
    carried: Vec<(Scheme, Arc<Reuse>)>,
}

impl Rest {
    /// What the study before prepared for `scheme`.
    fn carried_for(&self, scheme: Scheme) -> Option<&Arc<Reuse>> {
        self.carried
            .iter()
            .find(|(s, _)| *s == scheme)
            .map(|(_, r)| r)
    }
}

impl std::fmt::Debug for Rest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The realisation is thousands of poses: not for a log line.
        f.debug_struct("Rest")
            .field("schemes", &self.schemes)
            .finish_non_exhaustive()
    }
}

impl Study {
    /// Runs everything. `progress` is told each finished stage.
    pub fn run(
        machine: Machine,
        plan: TestPlan,
        scenario: Scenario,
        options: &StudyOptions,
        progress: &(dyn Fn(&str) + Sync),
    ) -> Result<Self, StudyError> {
        Self::run_after(machine, plan, scenario, options, progress, None)
    }

    /// [`Self::run`], taking over from `previous` what its schemes prepared where they measure
    /// the same traces again: the same study, bit for bit, sooner.
    pub fn run_after(
        machine: Machine,
        plan: TestPlan,
        scenario: Scenario,
        options: &StudyOptions,
        progress: &(dyn Fn(&str) + Sync),
        previous: Option<&Study>,
    ) -> Result<Self, StudyError> {
        Self::run_schemes_after(
            machine,
            plan,
            scenario,
            options,
            progress,
            previous,
            &Scheme::ALL,
        )
    }

    /// [`Self::run_after`] for `schemes` only (the others are [`Self::pending`] until
    /// [`Self::complete`]): what a view that shows those schemes waits for. Each scheme is
    /// computed independently of the others, so its result is the full study's, bit for bit.
    pub fn run_schemes_after(
        machine: Machine,
        plan: TestPlan,
        scenario: Scenario,
        options: &StudyOptions,
        progress: &(dyn Fn(&str) + Sync),
        previous: Option<&Study>,
        schemes: &[Scheme],
    ) -> Result<Self, StudyError> {
        let tests = plan.resolved_tests();
        let samples = options.sampling.samples_per_circle.min(720);
        // Reachability depends on the machine, the plan and the sampling alone, none of which
        // a what-if edit of the truth changes.
        let checked = previous
            .is_some_and(|p| p.reachable_at == samples && p.machine == machine && p.plan == plan);
        if !checked {
            // In plan order, so that the first unreachable test is the one reported.
            let reachable: Vec<Result<(), SimulationError>> = tests
                .par_iter()
                .map(|t| check_test_reachable(&machine, t, plan.radius_mm, samples))
                .collect();
            for r in reachable {
                r?;
            }
        }
        // Every calibration scheme measures the same circles with the controller on the
        // nominal model: the machine is solved along them once.
        let realised = realise_circles(
            &machine,
            &plan,
            &tests,
            &scenario,
            &KinematicParams::zero(),
            &options.sampling,
        )?;
        let (now, later): (Vec<Scheme>, Vec<Scheme>) =
            Scheme::ALL.into_iter().partition(|s| schemes.contains(s));
        let carried = previous
            .map(|p| {
                Scheme::ALL
                    .into_iter()
                    .filter_map(|s| Some((s, p.reuse_of(s)?)))
                    .collect()
            })
            .unwrap_or_default();
        let mut rest = Rest {
            schemes: now,
            tests,
            realised,
            options: options.clone(),
            carried,
        };
        let mut study = Self {
            machine,
            plan,
            scenario,
            results: Vec::new(),
            measured: None,
            reachable_at: samples,
            rest: None,
            jig_cache: Default::default(),
        };
        // Nothing cancels these: every scheme asked for is computed.
        study.results = study
            .compute(&rest, progress, &|| false)?
            .into_iter()
            .flatten()
            .collect();
        if !later.is_empty() {
            rest.carried.retain(|(s, _)| later.contains(s));
            rest.schemes = later;
            study.rest = Some(Arc::new(rest));
        }
        Ok(study)
    }

    /// The schemes not computed yet (see [`Self::run_schemes_after`]), in [`Scheme::ALL`]
    /// order; none for a study run whole.
    pub fn pending(&self) -> &[Scheme] {
        self.rest.as_ref().map_or(&[], |r| &r.schemes)
    }

    /// Whether every scheme is computed.
    pub fn is_complete(&self) -> bool {
        self.rest.is_none()
    }

    /// This study with its [`Self::pending`] schemes computed: the study [`Self::run_after`]
    /// gives, bit for bit. `None` when `cancelled` said so between two of a scheme's steps
    /// (a newer study is wanted instead).
    pub fn complete(
        &self,
        progress: &(dyn Fn(&str) + Sync),
        cancelled: &(dyn Fn() -> bool + Sync),
    ) -> Result<Option<Self>, StudyError> {
        let Some(rest) = &self.rest else {
            return Ok(Some(self.clone()));
        };
        let Some(more) = self
            .compute(rest, progress, cancelled)?
            .into_iter()
            .collect::<Option<Vec<_>>>()
        else {
            return Ok(None);
        };
        let mut done = self.clone();
        done.results.extend(more);
        done.results.sort_by_key(|r| r.scheme.index());
        done.rest = None;
        Ok(Some(done))
    }

    /// What the identification of `scheme` left for the next study of its traces: this
    /// study's own, or the one it carried over from the study before it.
    fn reuse_of(&self, scheme: Scheme) -> Option<Arc<Reuse>> {
        match self.result(scheme) {
            Some(r) => r.reuse.clone(),
            None => self
                .rest
                .as_ref()
                .and_then(|rest| rest.carried_for(scheme))
                .cloned(),
        }
    }

    /// The schemes of `rest`, side by side (each one parallel inside too), in their order;
    /// `None` for each one cancelled.
    fn compute(
        &self,
        rest: &Rest,
        progress: &(dyn Fn(&str) + Sync),
        cancelled: &(dyn Fn() -> bool + Sync),
    ) -> Result<Vec<Option<SchemeResult>>, StudyError> {
        rest.schemes
            .par_iter()
            .map(|s| self.run_scheme(*s, rest, progress, cancelled))
            .collect()
    }

    /// One scheme's measurement, identification and evaluation; `None` when cancelled.
    fn run_scheme(
        &self,
        scheme: Scheme,
        rest: &Rest,
        progress: &(dyn Fn(&str) + Sync),
        cancelled: &(dyn Fn() -> bool + Sync),
    ) -> Result<Option<SchemeResult>, StudyError> {
        if cancelled() {
            return Ok(None);
        }
        let (machine, plan, scenario, options) =
            (&self.machine, &self.plan, &self.scenario, &rest.options);
        // Each scheme draws from its own streams, numbered by its place in Scheme::ALL.
        let k = scheme.index() as u64;
        let (traces, identification, model, reuse) = if scheme == Scheme::Default {
            (None, None, KinematicParams::zero(), None)
        } else {
            let set = measure(
                machine,
                plan,
                &rest.tests,
                scenario,
                scheme,
                &options.sampling.directions,
                &rest.realised,
                streams::MEASURE + k,
            );
            progress(&format!(
                "{}: measured {} samples",
                scheme.label(),
                set.sample_count()
            ));
            if cancelled() {
                return Ok(None);
            }
            let fail = |reason| StudyError::Calibration { scheme, reason };
            let earlier = rest.carried_for(scheme).map(|r| r.as_ref());
            let problem = match earlier.and_then(|r| r.problem.remeasured(machine, &set)) {
                Some(p) => p,
                None => Problem::new(machine, &set).map_err(fail)?,
            };
            let solver = solver_for(&options.solver, plan, machine);
            let earlier = earlier
                .map(|r| &r.start)
                .filter(|s| s.serves(&problem, &solver));
            let (id, start) =
                identify_reusing(&problem, machine, &solver, earlier).map_err(fail)?;
            progress(&format!(
                "{}: identified in {} iterations, rank {}{}",
                scheme.label(),
                id.iterations(),
                id.observability.rank,
                if earlier.is_some() {
                    " (from the previous study's first pass)"
                } else {
                    ""
                }
            ));
            if cancelled() {
                return Ok(None);
            }
            let model = id.params;
            let reuse = Arc::new(Reuse { problem, start });
            (Some(set), Some(id), model, Some(reuse))
        };
        let evaluation = evaluate_scheme(
            machine,
            plan,
            scenario,
            scheme,
            &model,
            &options.evaluation_sampling,
            streams::EVALUATE + k,
            Some((&rest.tests, &rest.realised)),
        )?;
        progress(&format!("{}: evaluated", scheme.label()));
        Ok(Some(SchemeResult {
            scheme,
            traces,
            identification,
            model,
            evaluation,
            reuse,
        }))
    }

    /// The result of one scheme.
    pub fn result(&self, scheme: Scheme) -> Option<&SchemeResult> {
        self.results.iter().find(|r| r.scheme == scheme)
    }
}
