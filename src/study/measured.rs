//! A study of measured data. There is no truth, so the study shows what it can: the measured
//! traces and the model's prediction of them at each iteration (the scheme's own result, with
//! its identification, rank, blind directions, σ and correlations), the fit residual per test,
//! the leave-one-test-out validation, and the jig tests and Table III *predicted* under the
//! identified model: the other schemes are simulated on a machine that is exactly the
//! identified model; for a jig measurement (Proposed) taken with the design model in the
//! controller, Default's Table III is the measurement itself and Proposed's is what the model
//! leaves unexplained (the fit residual, which a compensated machine would read).

use serde::Serialize;

use crate::calibration::residual::{identification_residual, residual_traces};
use crate::calibration::{Problem, Validation, identify_keeping_last_pass, validate};
use crate::evaluation::PositionResult;
use crate::measurement::{Scenario, Scheme, TestPlan, TraceSet};
use crate::model::{KinematicParams, Machine};
use crate::study::progress::{ProgressFn, report};
use crate::study::{Study, StudyError, StudyOptions};

/// Where each stage of a measured study starts, as a fraction of the whole: the import, the
/// identification, the validation and the evaluation (from their times on the built-in
/// study's 15 raw captures: about 1.0, 1.3, 0.5 and 0.5 s).
pub const STAGES: [f32; 4] = [0.0, 0.3, 0.7, 0.85];

/// What a measured study knows beyond a simulated one.
#[derive(Clone, Debug, Serialize)]
pub struct Measured {
    /// Where the traces came from, in words.
    pub source: String,
    /// The scheme the traces were measured by.
    pub scheme: Scheme,
    /// RMS of the fit residual per test at the last iteration, µm.
    pub residual_rms_um: Vec<(String, f64)>,
    /// Leave-one-test-out validation.
    pub validation: Validation,
    /// Whether Default's and the scheme's Table III come from the measurement (a jig
    /// measurement with the design model) rather than from the prediction.
    pub table_from_measurement: bool,
    /// The measurement with the final model's prediction taken away: what the compensated
    /// machine should read.
    #[serde(skip)]
    pub residual: TraceSet,
}

impl Study {
    /// The study of `set`, measured on `machine` following `plan`; `source` says where it came
    /// from.
    pub fn from_measured(
        machine: Machine,
        plan: TestPlan,
        set: TraceSet,
        source: String,
        options: &StudyOptions,
        progress: ProgressFn<'_>,
    ) -> Result<Self, StudyError> {
        let scheme = set.scheme;
        let fail = |reason| StudyError::Calibration { scheme, reason };
        report(
            progress,
            format!("identifying from {} samples", set.sample_count()),
            STAGES[1],
        );
        let problem = Problem::new(&machine, &set).map_err(fail)?;
        let solver = super::solver_for(&options.solver, &plan, &machine);
        let (id, last) = identify_keeping_last_pass(&problem, &machine, &solver).map_err(fail)?;
        report(
            progress,
            "validating: each test predicted by the others",
            STAGES[2],
        );
        let validation = validate(&problem, &machine, &id, last, &solver);
        drop(problem);
        report(
            progress,
            "evaluating the model: jig tests, Table III",
            STAGES[3],
        );
        let residual = match identification_residual(&set, &id) {
            Some(r) => r,
            None => residual_traces(&machine, &set, &id.params).map_err(fail)?,
        };
        // Per test, both directions together.
        let mut residual_rms_um: Vec<(String, f64)> = Vec::new();
        for t in &residual.traces {
            if residual_rms_um.iter().any(|(name, _)| *name == t.test) {
                continue;
            }
            let devs: Vec<f64> = residual
                .traces
                .iter()
                .filter(|u| u.test == t.test)
                .flat_map(|u| u.deviation_um.iter().copied())
                .collect();
            let sq: f64 = devs.iter().map(|d| d * d).sum();
            residual_rms_um.push((t.test.clone(), (sq / devs.len().max(1) as f64).sqrt()));
        }
        let scenario = Scenario::noise_free(&format!("predicted from {source}"), id.params);
        let mut study = Study::run(machine, plan, scenario, options, &|_| {})?;
        let from_measurement =
            scheme == Scheme::Proposed && set.controller == KinematicParams::zero();
        for r in &mut study.results {
            if r.scheme == scheme {
                r.traces = Some(set.clone());
                r.identification = Some(id.clone());
                r.model = id.params;
                // What the simulated identification prepared is not this one's.
                r.reuse = None;
            }
        }
        study.measured = Some(Measured {
            source,
            scheme,
            residual_rms_um,
            validation,
            table_from_measurement: from_measurement,
            residual,
        });
        if from_measurement {
            // Default's and the scheme's Table III are the measurement's own figures, as every
            // view of a test shows them.
            for s in [Scheme::Default, scheme] {
                let figures = study
                    .test_figures(s, crate::evaluation::IterationSel::Last)
                    .map_err(|e| StudyError::Jig {
                        scheme: s,
                        reason: e,
                    })?;
                let positions: Vec<PositionResult> = study
                    .plan
                    .evaluation
                    .positions
                    .iter()
                    .filter_map(|p| {
                        figures
                            .iter()
                            .find(|(name, _)| name == p)
                            .and_then(|(_, f)| f.clone())
                    })
                    .collect();
                if let Some(r) = study.results.iter_mut().find(|r| r.scheme == s) {
                    r.evaluation.positions = positions;
                }
            }
        }
        Ok(study)
    }
}
