//! The evaluation of Section IV: with the controller running on a scheme's identified model,
//! re-run the jig circular tests (work offset zeroed at the first position), then measure
//! flatness and parallelity of the real machine's motion against the table (Fig. 7).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::evaluation::jig::offset_of;
use crate::evaluation::metrics::{TraceMetrics, circle_metrics, combined_and_single_metrics};
use crate::measurement::ballbar::{
    RealisedCircles, SamplingOptions, SimulationError, measure, simulate,
};
use crate::measurement::plan::{ResolvedTest, TestPlan};
use crate::measurement::scenario::Scenario;
use crate::measurement::scheme::Scheme;
use crate::measurement::traces::TraceSet;
use crate::model::{KinematicParams, KinematicsError, Machine, Pose, StrutModel};

/// Results at one evaluation position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PositionResult {
    /// Test name.
    pub test: String,
    /// Centre deviation with the work offset zeroed at the first position (as Table III), µm.
    pub center_deviation_um: f64,
    /// Centre deviation before the work offset, µm.
    pub center_deviation_raw_um: f64,
    /// Mean radial error, both directions, µm.
    pub mean_radial_um: f64,
    /// Circularity G about the least-squares centre: the larger of the two directions, µm.
    pub circularity_um: f64,
    /// Bi-directional circular deviation G(b) about one least-squares centre, µm.
    pub bidirectional_g_um: f64,
    /// Radial deviation F, largest, µm.
    pub f_max_um: f64,
    /// Radial deviation F, smallest, µm.
    pub f_min_um: f64,
    /// Per-direction metrics (`ccw`, `cw`).
    pub directions: Vec<(String, TraceMetrics)>,
}

/// Flatness of Fig. 7(a).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlatnessResult {
    /// `(x, y, height µm)` relative to the reference point.
    pub heights_um: Vec<[f64; 3]>,
    /// max − min, µm.
    pub flatness_um: f64,
}

/// Parallelity of Fig. 7(b).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParallelityResult {
    /// `(x, Y deviation µm)` along the move.
    pub deviations_um: Vec<[f64; 2]>,
    /// max − min, µm.
    pub parallelity_um: f64,
}

/// The whole evaluation of one scheme.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SchemeEvaluation {
    /// The scheme whose model the controller ran on.
    pub scheme: Scheme,
    /// Work offset set at the first position (added to every command), µm.
    pub work_offset_um: [f64; 2],
    /// Per position, in plan order.
    pub positions: Vec<PositionResult>,
    /// Flatness.
    pub flatness: FlatnessResult,
    /// Parallelity.
    pub parallelity: ParallelityResult,
    /// The evaluation traces (with the work offset), for plots.
    pub traces: TraceSet,
}

impl SchemeEvaluation {
    /// Mean centre deviation over the positions after the first (where the work offset zeroes
    /// it by definition), as the paper quotes it, µm.
    pub fn mean_center_deviation_um(&self) -> f64 {
        mean(self.positions.iter().skip(1).map(|p| p.center_deviation_um))
    }
    /// Mean of the mean radial errors, µm.
    pub fn mean_radial_um(&self) -> f64 {
        mean(self.positions.iter().map(|p| p.mean_radial_um))
    }
    /// Mean circularity, µm.
    pub fn mean_circularity_um(&self) -> f64 {
        mean(self.positions.iter().map(|p| p.circularity_um))
    }
}

fn mean(it: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = it.collect();
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Table III's figures of each of `tests` measured in `set` (both directions together for the
/// centre, the larger direction's circularity), in their order: the one function every view of
/// a test's figures uses.
pub fn position_results(set: &TraceSet, tests: &[ResolvedTest]) -> Vec<PositionResult> {
    // Positions side by side (in order in the result): the fits are a fair part of the work.
    tests
        .par_iter()
        .filter_map(|t| {
            let traces: Vec<_> = set.traces.iter().filter(|tr| tr.test == t.name).collect();
            let (all, single) = combined_and_single_metrics(&traces, set.radius_mm)?;
            let dirs: Vec<(String, TraceMetrics)> = traces
                .iter()
                .zip(single)
                .filter_map(|(tr, m)| Some((tr.direction.as_str().to_string(), m?)))
                .collect();
            let circ = dirs
                .iter()
                .map(|(_, m)| m.circularity_um)
                .fold(0.0, f64::max);
            Some(PositionResult {
                test: t.name.clone(),
                center_deviation_um: all.center_deviation_um,
                center_deviation_raw_um: all.center_deviation_um,
                mean_radial_um: all.mean_radial_um,
                circularity_um: circ,
                bidirectional_g_um: all.circularity_um,
                f_max_um: all.f_max_um,
                f_min_um: all.f_min_um,
                directions: dirs,
            })
        })
        .collect()
}

/// Both directions' metrics together at each position measured in `set`, in plan order (the
/// positions [`position_results`] gives, without the per-direction fits the first pass has no
/// use for).
fn centre_metrics(set: &TraceSet, tests: &[ResolvedTest]) -> Vec<TraceMetrics> {
    tests
        .par_iter()
        .filter_map(|t| {
            let traces: Vec<_> = set.traces.iter().filter(|tr| tr.test == t.name).collect();
            circle_metrics(&traces, set.radius_mm)
        })
        .collect()
}

/// Runs the evaluation with the controller on `model` parameters. `calibration` is the tests a
/// calibration solved the machine along and their realisation: where that realisation was made
/// with the same controller and sampling (the uncalibrated machine's), the first pass measures
/// its positions from it instead of solving them again.
// Each argument is an independent input of the experiment; bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_scheme(
    machine: &Machine,
    plan: &TestPlan,
    scenario: &Scenario,
    scheme: Scheme,
    model: &KinematicParams,
    sampling: &SamplingOptions,
    stream: u64,
    calibration: Option<(&[ResolvedTest], &RealisedCircles)>,
) -> Result<SchemeEvaluation, SimulationError> {
    let mut tests: Vec<ResolvedTest> = plan
        .evaluation
        .positions
        .iter()
        .filter_map(|n| plan.resolve(n))
        .collect();
    // First pass without a work offset: the raw centre deviations, and the offset at the first position.
    let solved = calibration.and_then(|(realised_tests, realised)| {
        realised.subset(realised_tests, &tests, model, sampling.samples_per_circle)
    });
    // Both passes are the jig re-measured: the same random stream gives the same set-up draws.
    let run = |tests: &[ResolvedTest]| {
        simulate(
            machine,
            plan,
            tests,
            scenario,
            Scheme::Proposed,
            model,
            sampling,
            stream,
        )
    };
    let raw = match solved {
        Some(realised) => measure(
            machine,
            plan,
            &tests,
            scenario,
            Scheme::Proposed,
            &sampling.directions,
            &realised,
            stream,
        ),
        None => run(&tests)?,
    };
    let raw_results = centre_metrics(&raw, &tests);
    // Table III's rule (both directions of the first position together), as every jig view.
    let offset_mm = raw_results.first().map_or([0.0, 0.0], offset_of);
    for t in &mut tests {
        t.work_offset_mm = offset_mm;
    }
    // Second pass: as Table III, after zeroing the work offset at the first position.
    let set = run(&tests)?;
    let mut positions = position_results(&set, &tests);
    for (p, raw_m) in positions.iter_mut().zip(&raw_results) {
        p.center_deviation_raw_um = raw_m.center_deviation_um;
    }
    let flatness = flatness(machine, plan, scenario, model)?;
    let parallelity = parallelity(machine, plan, scenario, model)?;
    Ok(SchemeEvaluation {
        scheme,
        work_offset_um: [offset_mm[0] * 1e3, offset_mm[1] * 1e3],
        positions,
        flatness,
        parallelity,
        traces: set,
    })
}

/// Actual tool-tip position when the controller (on `model`) commands `pose`.
fn actual_tip(
    machine: &Machine,
    scenario: &Scenario,
    model: &KinematicParams,
    tool_length_mm: f64,
    pose: &Pose,
    what: &str,
) -> Result<nalgebra::Vector3<f64>, SimulationError> {
    let fail = |reason: KinematicsError| SimulationError {
        test: what.to_string(),
        angle_deg: None,
        reason,
    };
    machine
        .check_reachable(&machine.geometry(tool_length_mm), pose)
        .map_err(fail)?;
    let ctrl = StrutModel::new(machine, tool_length_mm, model);
    let real = StrutModel::real(
        machine,
        tool_length_mm,
        &scenario.truth,
        &scenario.platform_errors,
    );
    Ok(real
        .realise(&ctrl.command(pose), pose)
        .map_err(fail)?
        .pose
        .position)
}

/// Flatness: tool-tip height at each point relative to the reference point; max − min.
pub fn flatness(
    machine: &Machine,
    plan: &TestPlan,
    scenario: &Scenario,
    model: &KinematicParams,
) -> Result<FlatnessResult, SimulationError> {
    let f = &plan.evaluation.flatness;
    let height = |xy: [f64; 2]| -> Result<f64, SimulationError> {
        let pose = Pose::from_xyz_abc_deg([xy[0], xy[1], f.z_mm], [0.0; 3]);
        let what = format!("flatness point ({}, {})", xy[0], xy[1]);
        Ok(actual_tip(machine, scenario, model, f.tool_length_mm, &pose, &what)?.z - f.z_mm)
    };
    let reference = height(f.reference_xy_mm)?;
    let mut heights_um = Vec::new();
    for xy in &f.points_xy_mm {
        heights_um.push([xy[0], xy[1], (height(*xy)? - reference) * 1e3]);
    }
    let (lo, hi) = min_max(heights_um.iter().map(|h| h[2]));
    Ok(FlatnessResult {
        heights_um,
        flatness_um: hi - lo,
    })
}

/// Parallelity: Y deviation of the tool tip along a straight +X move; max − min.
pub fn parallelity(
    machine: &Machine,
    plan: &TestPlan,
    scenario: &Scenario,
    model: &KinematicParams,
) -> Result<ParallelityResult, SimulationError> {
    let p = &plan.evaluation.parallelity;
    let steps = (p.length_mm / p.step_mm).round() as usize;
    let mut deviations_um = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let x = p.start_xy_mm[0] + p.length_mm * k as f64 / steps.max(1) as f64;
        let pose = Pose::from_xyz_abc_deg([x, p.start_xy_mm[1], p.z_mm], [0.0; 3]);
        let what = format!("parallelity move at X = {x}");
        let tip = actual_tip(machine, scenario, model, p.tool_length_mm, &pose, &what)?;
        deviations_um.push([x, (tip.y - p.start_xy_mm[1]) * 1e3]);
    }
    let (lo, hi) = min_max(deviations_um.iter().map(|d| d[1]));
    Ok(ParallelityResult {
        deviations_um,
        parallelity_um: hi - lo,
    })
}

fn min_max(it: impl Iterator<Item = f64>) -> (f64, f64) {
    it.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}
