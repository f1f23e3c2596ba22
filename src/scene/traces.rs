//! The trajectories a view shows: the scheme's calibration trace and the model's prediction at
//! an iteration, and the jig test run with the controller on that iteration's model.

use super::{IterationSel, SceneError, unknown_test};
use crate::evaluation::circle_metrics;
use crate::measurement::plan::Direction;
use crate::measurement::scenario::streams;
use crate::measurement::{ResolvedTest, SamplingOptions, Scheme, simulate};
use crate::model::KinematicParams;
use crate::study::{SchemeResult, Study};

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

/// The trajectories of `test`/`direction` under `scheme` at `iteration`. Default is the
/// uncalibrated machine (no model, nothing identified).
pub fn trace_view(
    study: &Study,
    scheme: Scheme,
    test: &str,
    direction: Direction,
    iteration: IterationSel,
) -> Result<TraceView, SceneError> {
    let mut views = trace_views(study, scheme, test, &[direction], iteration)?;
    views.pop().ok_or(SceneError::MissingScheme(scheme))
}

/// [`trace_view`] for each of `directions`, with the reference run that sets the work offset
/// shared by all of them.
pub fn trace_views(
    study: &Study,
    scheme: Scheme,
    test: &str,
    directions: &[Direction],
    iteration: IterationSel,
) -> Result<Vec<TraceView>, SceneError> {
    let resolved = study
        .plan
        .resolve(test)
        .ok_or_else(|| unknown_test(study, test))?;
    let result = study
        .result(scheme)
        .ok_or(SceneError::MissingScheme(scheme))?;
    let mut views: Vec<TraceView> = directions
        .iter()
        .map(|&direction| calibration_view(result, test, direction, iteration))
        .collect();
    let params = views.first().map_or(KinematicParams::zero(), |v| v.params);
    let offsets = work_offsets_mm(study, &params, directions)?;
    for ((view, &direction), offset) in views.iter_mut().zip(directions).zip(offsets) {
        let mut t = resolved.clone();
        t.work_offset_mm = offset;
        view.work_offset_mm = offset;
        let set = jig_run(study, &params, &t, &[direction])?;
        if let Some(trace) = set.traces.first() {
            view.theta = trace.angles_deg.iter().map(|a| a.to_radians()).collect();
            view.measured_um = trace.deviation_um.clone();
        }
    }
    Ok(views)
}

/// Circularity and centre deviation of every test's jig circle (CCW) with the controller on
/// `scheme`'s final model, in plan order; `None` for a test that cannot be run or measured.
/// The tests are run side by side, with one reference run for the work offset.
pub fn test_metrics(
    study: &Study,
    scheme: Scheme,
) -> Result<Vec<(String, Option<crate::evaluation::TraceMetrics>)>, SceneError> {
    use rayon::prelude::*;
    let result = study
        .result(scheme)
        .ok_or(SceneError::MissingScheme(scheme))?;
    let params = result
        .identification
        .as_ref()
        .and_then(|id| id.history.last())
        .map_or(KinematicParams::zero(), |r| r.params);
    let offset = work_offsets_mm(study, &params, &[Direction::Ccw])?
        .pop()
        .unwrap_or([0.0, 0.0]);
    let tests = study.plan.resolved_tests();
    Ok(tests
        .par_iter()
        .map(|t| {
            let mut t = t.clone();
            t.work_offset_mm = offset;
            let metrics = jig_run(study, &params, &t, &[Direction::Ccw])
                .ok()
                .and_then(|set| {
                    let trace = set.traces.first()?;
                    circle_metrics(&[trace], study.plan.radius_mm)
                });
            (t.name.clone(), metrics)
        })
        .collect())
}

/// The calibration side of a view: the scheme's measurement of the test and the model's
/// prediction at the iteration (nothing for Default), and that iteration's parameters.
fn calibration_view(
    result: &SchemeResult,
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
    if let (Some(set), Some(id)) = (&result.traces, &result.identification) {
        view.iterations = id.iterations();
        view.iteration = match iteration {
            IterationSel::Last => view.iterations,
            IterationSel::Index(i) => i.min(view.iterations),
        };
        let record = &id.history[view.iteration];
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
    }
    view
}

/// The jig test `t` in each of `directions` with the controller on `params`, measured as
/// Section IV measures it (the machine is solved along the circle once for all of them).
fn jig_run(
    study: &Study,
    params: &KinematicParams,
    t: &ResolvedTest,
    directions: &[Direction],
) -> Result<crate::measurement::TraceSet, SceneError> {
    let sampling = SamplingOptions {
        samples_per_circle: study.plan.samples_per_circle,
        directions: directions.to_vec(),
    };
    simulate(
        &study.machine,
        &study.plan,
        std::slice::from_ref(t),
        &study.scenario,
        Scheme::Proposed,
        params,
        &sampling,
        streams::EVALUATE,
    )
    .map_err(|e| SceneError::Simulation(e.to_string()))
}

/// Per direction, the work offset that zeroes the centre of the plan's first evaluation
/// position run in that direction (Table III zeroes it there, as Section IV's evaluation
/// does), mm; none without one.
fn work_offsets_mm(
    study: &Study,
    params: &KinematicParams,
    directions: &[Direction],
) -> Result<Vec<[f64; 2]>, SceneError> {
    let Some(first) = study
        .plan
        .evaluation
        .positions
        .first()
        .and_then(|n| study.plan.resolve(n))
    else {
        return Ok(vec![[0.0, 0.0]; directions.len()]);
    };
    let reference = jig_run(study, params, &first, directions)?;
    Ok(directions
        .iter()
        .map(|d| {
            reference
                .traces
                .iter()
                .find(|t| t.direction == *d)
                .and_then(|t| circle_metrics(&[t], study.plan.radius_mm))
                .map_or([0.0, 0.0], |m| {
                    [-m.center_offset_um[0] * 1e-3, -m.center_offset_um[1] * 1e-3]
                })
        })
        .collect())
}
