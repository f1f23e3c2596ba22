//! Ball-bar simulation of each measurement procedure: the controller commands strut lengths
//! from its model, the real machine (true ΔL, ΔQ, ΔP) moves, and the bar reads the distance
//! between the balls, with set-up errors, jig repeatability, noise and resolution.

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::measurement::plan::{Direction, ResolvedTest, TestPlan};
use crate::measurement::rng::Rng;
use crate::measurement::scenario::Scenario;
use crate::measurement::scheme::Scheme;
use crate::measurement::traces::{Trace, TraceSet};
use crate::model::{KinematicParams, KinematicsError, Machine, Pose, StrutModel};

/// A test that cannot be run as planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("test {test}{}: {reason}", angle_deg.map(|a| format!(" at {a:.1}°")).unwrap_or_default())]
pub struct SimulationError {
    /// Test name.
    pub test: String,
    /// Angle on the circle where it failed, when it is a circle sample.
    pub angle_deg: Option<f64>,
    /// Why.
    pub reason: KinematicsError,
}

/// How densely and in which directions to sample.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplingOptions {
    /// Samples per circle.
    pub samples_per_circle: usize,
    /// Directions to measure.
    pub directions: Vec<Direction>,
}

impl SamplingOptions {
    /// The plan's standard sampling.
    pub fn standard(plan: &TestPlan) -> Self {
        Self {
            samples_per_circle: plan.samples_per_circle,
            directions: plan.directions.clone(),
        }
    }

    /// The ball bar's native rate (about 56,500 samples per 150 mm circle at 1000 mm/min).
    pub fn raw(plan: &TestPlan) -> Self {
        Self {
            samples_per_circle: plan.raw_samples_per_circle(),
            directions: plan.directions.clone(),
        }
    }
}

/// Commanded angles (rad) of a circle's samples: from 0, increasing for CCW, decreasing for CW.
pub fn sample_angles(samples: usize, direction: Direction) -> Vec<f64> {
    let step = std::f64::consts::TAU / samples as f64 * direction.sign();
    (0..samples).map(|k| k as f64 * step).collect()
}

/// Degrees in [0, 360).
pub fn angle_deg_normalised(theta: f64) -> f64 {
    let d = theta.to_degrees().rem_euclid(360.0);
    if d >= 360.0 { 0.0 } else { d }
}

/// Checks every commanded pose of a test (workspace, stroke, joint limits) for the nominal
/// machine, naming the test and angle of the first problem.
pub fn check_test_reachable(
    machine: &Machine,
    test: &ResolvedTest,
    radius_mm: f64,
    samples: usize,
) -> Result<(), SimulationError> {
    let geometry = machine.geometry(test.tool_length_mm);
    let fail = |angle_deg: Option<f64>, reason| SimulationError {
        test: test.name.clone(),
        angle_deg,
        reason,
    };
    let centre = test.center_pose();
    machine
        .check_workspace(&centre, test.tool_length_mm)
        .map_err(|e| fail(None, e))?;
    machine
        .check_reachable(&geometry, &centre)
        .map_err(|e| fail(None, e))?;
    let circle = test.circle(radius_mm);
    for theta in sample_angles(samples.max(8), Direction::Ccw) {
        let pose = circle(theta);
        let at = Some(angle_deg_normalised(theta));
        machine
            .check_workspace(&pose, test.tool_length_mm)
            .map_err(|e| fail(at, e))?;
        machine
            .check_reachable(&geometry, &pose)
            .map_err(|e| fail(at, e))?;
    }
    Ok(())
}

/// Per-test random set-up: drawn in test order before the parallel part, so results do not
/// depend on thread scheduling.
pub(crate) struct Setup {
    /// True fixed-ball position, or `None` when it is set under the spindle.
    pub ball_in_bore: Option<Vector3<f64>>,
    /// Shift of a ball set under the spindle from the actual tool tip, mm.
    pub ball_shift: Vector3<f64>,
    /// Moving-ball offset in the tool frame, mm.
    pub moving_offset: Vector3<f64>,
    /// Seed of the test's noise.
    pub noise_seed: u64,
}

/// The set-up of each of `tests` measured by `scheme`: the ball in its bore (with the jig's
/// repeatability) or under the spindle (with the set-up errors), the moving-ball offset and the
/// noise seed, drawn in test order from `stream`.
pub(crate) fn draw_setups(
    tests: &[ResolvedTest],
    scenario: &Scenario,
    scheme: Scheme,
    stream: u64,
) -> Vec<Setup> {
    let mut rng = Rng::new(scenario.seed, stream);
    let mm = 1e-3;
    tests
        .iter()
        .map(|t| {
            let rep_sigma = scenario.repeatability_um(&t.holder) * mm / MEAN_NORM_3D;
            let bore = Vector3::from(t.center_mm) + Vector3::from(rng.normal3(rep_sigma));
            let (shift_sigma, moving_sigma) = match scheme {
                Scheme::ConvA => (
                    scenario.setup.fixed_ball_shift_sigma_um,
                    scenario.setup.moving_ball_offset_sigma_um,
                ),
                _ => (
                    scenario.setup.measurement_uncertainty_um,
                    scenario.setup.measurement_uncertainty_um,
                ),
            };
            let s = rng.normal3(shift_sigma * mm);
            let m = rng.normal3(moving_sigma * mm);
            Setup {
                ball_in_bore: scheme.uses_jig().then_some(bore),
                ball_shift: Vector3::new(s[0], s[1], 0.0),
                moving_offset: Vector3::new(m[0], m[1], 0.0),
                noise_seed: rng.next_u64(),
            }
        })
        .collect()
}

/// Where the real machine goes on each test's circle: the actual pose at every commanded
/// angle, in CCW order. It depends on the controller's model and the true errors, not on the
/// scheme or the direction (CW visits the same angles backwards), so one realisation serves
/// every scheme and direction measured with the same controller.
#[derive(Clone, Debug)]
pub struct RealisedCircles {
    /// The controller's model.
    controller: KinematicParams,
    /// Samples per circle.
    samples: usize,
    /// Per test: the actual centre pose, and the actual pose at each CCW sample.
    tests: Vec<(Pose, Vec<Pose>)>,
}

impl RealisedCircles {
    /// The realisations of `wanted`, taken from these of `realised` (the tests they were made
    /// for, in order) where every wanted test is one of them and the controller and sampling
    /// are the same: the same circles solved again would give the same poses. `None` otherwise.
    pub fn subset(
        &self,
        realised: &[ResolvedTest],
        wanted: &[ResolvedTest],
        controller: &KinematicParams,
        samples: usize,
    ) -> Option<Self> {
        if self.controller != *controller || self.samples != samples {
            return None;
        }
        let tests = wanted
            .iter()
            .map(|w| {
                let i = realised.iter().position(|t| t == w)?;
                self.tests.get(i).cloned()
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            controller: self.controller,
            samples,
            tests,
        })
    }
}

/// Solves the real machine along every test's circle with the controller running on
/// `controller` parameters (see [`RealisedCircles`]).
pub fn realise_circles(
    machine: &Machine,
    plan: &TestPlan,
    tests: &[ResolvedTest],
    scenario: &Scenario,
    controller: &KinematicParams,
    sampling: &SamplingOptions,
) -> Result<RealisedCircles, SimulationError> {
    let radius = plan.radius_mm;
    let samples = sampling.samples_per_circle;
    let realised: Result<Vec<(Pose, Vec<Pose>)>, SimulationError> = tests
        .par_iter()
        .map(|test| {
            check_test_reachable(machine, test, radius, 8)?;
            let ctrl = StrutModel::new(machine, test.tool_length_mm, controller);
            let real = StrutModel::real(
                machine,
                test.tool_length_mm,
                &scenario.truth,
                &scenario.platform_errors,
            );
            let fail = |angle_deg: Option<f64>, reason| SimulationError {
                test: test.name.clone(),
                angle_deg,
                reason,
            };
            let centre_cmd = test.center_pose();
            let centre_actual = real
                .realise(&ctrl.command(&centre_cmd), &centre_cmd)
                .map_err(|e| fail(None, e))?;
            // The machine's error changes little from one sample to the next: each solve starts
            // from the commanded pose carrying the previous sample's error (micrometres from
            // the answer) rather than from the previous pose (a sample's step away).
            let mut error = (
                centre_actual.pose.position - centre_cmd.position,
                centre_actual.pose.rotation * centre_cmd.rotation.inverse(),
            );
            let circle = test.circle(radius);
            // Filled in place: collecting results grows the vector by doubling (a realisation
            // is tens of kilobytes, copied several times).
            let mut poses = Vec::with_capacity(samples);
            for theta in sample_angles(samples, Direction::Ccw) {
                let cmd_pose = circle(theta);
                let start = Pose {
                    position: cmd_pose.position + error.0,
                    rotation: error.1 * cmd_pose.rotation,
                };
                let sol = real
                    .realise(&ctrl.command(&cmd_pose), &start)
                    .map_err(|e| fail(Some(angle_deg_normalised(theta)), e))?;
                error = (
                    sol.pose.position - cmd_pose.position,
                    sol.pose.rotation * cmd_pose.rotation.inverse(),
                );
                poses.push(sol.pose);
            }
            Ok((centre_actual.pose, poses))
        })
        .collect();
    Ok(RealisedCircles {
        controller: *controller,
        samples,
        tests: realised?,
    })
}

/// Index into the CCW samples of sample `k` of `n` run in `direction`.
fn ccw_index(k: usize, n: usize, direction: Direction) -> usize {
    match direction {
        Direction::Ccw => k,
        Direction::Cw => (n - k) % n,
    }
}

/// Simulates the circular tests of `tests` as measured by `scheme` with the controller running
/// on `controller` parameters. `stream` separates independent measurement campaigns.
// Each argument is an independent input of the experiment; bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    machine: &Machine,
    plan: &TestPlan,
    tests: &[ResolvedTest],
    scenario: &Scenario,
    scheme: Scheme,
    controller: &KinematicParams,
    sampling: &SamplingOptions,
    stream: u64,
) -> Result<TraceSet, SimulationError> {
    let realised = realise_circles(machine, plan, tests, scenario, controller, sampling)?;
    Ok(measure(
        machine,
        plan,
        tests,
        scenario,
        scheme,
        &sampling.directions,
        &realised,
        stream,
    ))
}

/// The ball bar's readings of `scheme` in `directions` on circles the machine has been solved
/// along: `realised` comes from [`realise_circles`] with the same `tests` (one trace per test
/// and direction, for as many tests as both hold).
// As `simulate`, with the realisation in place of the controller and sampling.
#[allow(clippy::too_many_arguments)]
pub fn measure(
    machine: &Machine,
    plan: &TestPlan,
    tests: &[ResolvedTest],
    scenario: &Scenario,
    scheme: Scheme,
    directions: &[Direction],
    realised: &RealisedCircles,
    stream: u64,
) -> TraceSet {
    let radius = plan.radius_mm;
    let n = realised.samples;
    let setups = draw_setups(tests, scenario, scheme, stream);
    let bb = &scenario.ballbar;
    let traces: Vec<Trace> = tests
        .iter()
        .zip(&setups)
        .zip(&realised.tests)
        .flat_map(|c| directions.iter().map(move |d| (c, *d)))
        .map(|(((test, setup), (centre_actual, poses)), direction)| {
            let ball = match setup.ball_in_bore {
                Some(b) => b,
                None => centre_actual.position + setup.ball_shift,
            };
            let mut noise = Rng::new(setup.noise_seed, direction as u64 + 1);
            let angles = sample_angles(n, direction);
            let mut angles_deg = Vec::with_capacity(n);
            let mut deviation_um = Vec::with_capacity(n);
            for (k, &theta) in angles.iter().enumerate() {
                let pose = &poses[ccw_index(k, n, direction)];
                let moving = pose.position + pose.rotation * setup.moving_offset;
                let dev = bb.reading_um((moving - ball).norm(), radius, noise.normal());
                angles_deg.push(angle_deg_normalised(theta));
                deviation_um.push(dev);
            }
            Trace::of_test(test, direction, test.center_mm, angles_deg, deviation_um)
        })
        .collect();
    TraceSet {
        scheme,
        plan: plan.name.clone(),
        machine: machine.name.clone(),
        radius_mm: radius,
        controller: realised.controller,
        traces,
    }
}

/// Mean length of a 3D vector of unit-σ normals: 2·√(2/π). The jig repeatability is quoted as
/// a mean distance, so σ per axis = repeatability / this.
pub const MEAN_NORM_3D: f64 = 1.595_769_121_605_730_7;
