//! A study of measured data. There is no truth, so the study shows what it can: the measured
//! traces and the model's prediction of them at each iteration (the scheme's own result, with
//! its identification, rank, blind directions, σ and correlations), the fit residual per test,
//! the leave-one-test-out validation, and the jig tests and Table III *predicted* under the
//! identified model: the other schemes are simulated on a machine that is exactly the
//! identified model; for a jig measurement (Proposed) taken with the design model in the
//! controller, Default's Table III is the measurement itself and Proposed's is what the model
//! leaves unexplained (the fit residual, which a compensated machine would read).

use serde::Serialize;

use crate::calibration::residual::residual_traces;
use crate::calibration::{Problem, Validation, identify_validated};
use crate::evaluation::PositionResult;
use crate::evaluation::metrics::circle_metrics;
use crate::measurement::{Scenario, Scheme, TestPlan, TraceSet};
use crate::model::{KinematicParams, Machine};
use crate::study::{Study, StudyError, StudyOptions};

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

/// Table III positions of a jig trace set, centre deviation zeroed at the first position.
fn positions(set: &TraceSet, plan: &TestPlan) -> Vec<PositionResult> {
    // Per position: both directions' circle together (its centre), and each alone.
    let fitted: Vec<(PositionResult, [f64; 2])> = plan
        .evaluation
        .positions
        .iter()
        .filter_map(|name| {
            let traces: Vec<_> = set.traces.iter().filter(|t| &t.test == name).collect();
            let all = circle_metrics(&traces, set.radius_mm)?;
            let dirs: Vec<(String, crate::evaluation::TraceMetrics)> = traces
                .iter()
                .filter_map(|t| {
                    Some((
                        t.direction.as_str().to_string(),
                        circle_metrics(&[t], set.radius_mm)?,
                    ))
                })
                .collect();
            let circularity_um = dirs
                .iter()
                .map(|(_, m)| m.circularity_um)
                .fold(0.0, f64::max);
            let position = PositionResult {
                test: name.clone(),
                center_deviation_um: all.center_deviation_um,
                center_deviation_raw_um: all.center_deviation_um,
                mean_radial_um: all.mean_radial_um,
                circularity_um,
                bidirectional_g_um: all.circularity_um,
                f_max_um: all.f_max_um,
                f_min_um: all.f_min_um,
                directions: dirs,
            };
            Some((position, all.center_offset_um))
        })
        .collect();
    // Table III's rule: the work offset zeroes the first position's centre.
    let zero = plan
        .evaluation
        .positions
        .first()
        .and_then(|first| fitted.iter().find(|(p, _)| &p.test == first))
        .map(|(_, c)| *c);
    fitted
        .into_iter()
        .map(|(mut p, c)| {
            if let Some(z) = zero {
                p.center_deviation_um = (c[0] - z[0]).hypot(c[1] - z[1]);
            }
            p
        })
        .collect()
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
    ) -> Result<Self, StudyError> {
        let scheme = set.scheme;
        let fail = |reason| StudyError::Calibration { scheme, reason };
        let problem = Problem::new(&machine, &set).map_err(fail)?;
        let solver = super::solver_for(&options.solver, &plan, &machine);
        let (id, validation) = identify_validated(&problem, &machine, &solver).map_err(fail)?;
        let residual = residual_traces(&machine, &set, &id.params).map_err(fail)?;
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
                if from_measurement {
                    r.evaluation.positions = positions(&residual, &study.plan);
                }
            }
            if r.scheme == Scheme::Default && from_measurement {
                r.evaluation.positions = positions(&set, &study.plan);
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
        Ok(study)
    }
}
