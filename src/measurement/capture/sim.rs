//! Raw captures simulated as a ball bar records them: the whole program of each test (start
//! plateau after a start delay, the feed-in, every direction's circle, the feed-out, the dwells)
//! on the real machine with the controller on a model, each feed move on the symmetric
//! acceleration profile of [`crate::measurement::capture::protocol`] at a feed that is off the
//! programmed one, sampled at the bar's rate with its noise, resolution and length error, and
//! optionally a burst of samples the instrument dropped. What new users and the tests import.

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::measurement::ballbar::{SimulationError, check_test_reachable, draw_setups};
use crate::measurement::capture::protocol::{MotionLaw, Timeline};
use crate::measurement::plan::{Direction, ResolvedTest, TestPlan, circle_poses};
use crate::measurement::rng::Rng;
use crate::measurement::scenario::Scenario;
use crate::measurement::scheme::Scheme;
use crate::model::{KinematicParams, Machine, Pose, StrutModel};

/// What is off in a simulated capture.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureOptions {
    /// Largest feed error, per cent: each capture's feed is drawn uniformly within ±this.
    pub feed_error_pct: f64,
    /// Longest start delay (capture start to cycle start), s: drawn uniformly from a tenth of
    /// it to it.
    pub max_start_delay_s: f64,
    /// Length of a burst of dropped samples put in one circle of each capture (0: none).
    pub dropped_burst: usize,
    /// The machine's motion law, where it is not the plan's (its trapezoid).
    pub law: Option<MotionLaw>,
    /// How far the bar's sample clock is off, parts per million: sample k is taken at
    /// `k / (rate·(1 + ppm·10⁻⁶))` while the capture says `k / rate`.
    pub clock_ppm: f64,
    /// Timestamp jitter: each sample is taken up to this far (uniformly) either side of its
    /// slot, s.
    pub jitter_s: f64,
    /// Random stream of the draws.
    pub stream: u64,
}

impl Default for CaptureOptions {
    fn default() -> Self {
        Self {
            feed_error_pct: 1.0,
            max_start_delay_s: 3.0,
            dropped_burst: 0,
            law: None,
            clock_ppm: 0.0,
            jitter_s: 0.0,
            stream: 300,
        }
    }
}

/// One simulated capture.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulatedCapture {
    /// Test name.
    pub test: String,
    /// The fixed ball's position as the jig's CMM map gives it (its bore), mm.
    pub fixed_ball_mm: [f64; 3],
    /// The feed it ran at relative to the programmed one, per cent.
    pub feed_error_pct: f64,
    /// `(sample index, deviation µm)`, with the dropped samples left out.
    pub samples: Vec<(u64, f64)>,
}

/// The commanded pose `t` seconds after the capture's feed-in starts (negative: before it).
fn commanded(
    test: &ResolvedTest,
    plan: &TestPlan,
    tl: &Timeline,
    directions: &[Direction],
    t: f64,
) -> Pose {
    let r = plan.radius_mm;
    let f = plan.capture.feed_in_mm;
    let centre = test.commanded_center_mm();
    let abc = [test.orientation_deg[0], test.orientation_deg[1], 0.0];
    let on = |radius: f64, theta: f64| circle_poses(centre, abc, radius)(theta);
    if t < tl.feed_s() {
        return on(r + f - tl.law.position_mm(t, f, tl.v_mm_s), 0.0);
    }
    for (k, d) in directions.iter().enumerate() {
        let start = tl.circle_start_s(k);
        if t < start {
            return on(r, 0.0);
        }
        if t < start + tl.circle_s() {
            let theta = tl.law.position_mm(t - start, tl.arc_mm, tl.v_mm_s) / r;
            return on(r, theta * d.sign());
        }
    }
    let out = tl.feed_out_start_s();
    on(r + tl.law.position_mm(t - out, f, tl.v_mm_s), 0.0)
}

/// Simulates the capture of every one of `tests` measured by `scheme` with the controller on
/// `controller`.
#[allow(clippy::too_many_arguments)]
pub fn simulate_captures(
    machine: &Machine,
    plan: &TestPlan,
    tests: &[ResolvedTest],
    scenario: &Scenario,
    scheme: Scheme,
    controller: &KinematicParams,
    options: &CaptureOptions,
) -> Result<Vec<SimulatedCapture>, SimulationError> {
    let setups = draw_setups(tests, scenario, scheme, options.stream);
    let mut rng = Rng::new(scenario.seed, options.stream + 1);
    // Every draw before the parallel part.
    let draws: Vec<(f64, f64, f64)> = tests
        .iter()
        .map(|_| {
            let feed = (2.0 * rng.uniform() - 1.0) * options.feed_error_pct;
            let delay = options.max_start_delay_s * (0.1 + 0.9 * rng.uniform());
            (feed, delay, rng.uniform())
        })
        .collect();
    let rate = plan.ballbar_sample_rate_hz;
    let bb = &scenario.ballbar;
    let radius = plan.radius_mm;
    tests
        .par_iter()
        .zip(&setups)
        .zip(&draws)
        .map(|((test, setup), &(feed_pct, delay, burst_at))| {
            check_test_reachable(machine, test, radius, 720)?;
            check_test_reachable(machine, test, radius + plan.capture.feed_in_mm, 8)?;
            let v = plan.feed_mm_per_min / 60.0 * (1.0 + feed_pct / 100.0);
            let law = options
                .law
                .unwrap_or(MotionLaw::trapezoid(plan.capture.acceleration_mm_s2));
            let tl = Timeline::with_law(&plan.capture, law, radius, v, plan.directions.len());
            let dwell = plan.capture.dwell_s;
            // Capture start, then the start delay and the first dwell, then the feed-in.
            let t_feed_in = delay + dwell;
            let total = t_feed_in + tl.feed_out_start_s() + tl.feed_s() + dwell + 0.5;
            let n = (total * rate).ceil() as u64;
            let ctrl = StrutModel::new(machine, test.tool_length_mm, controller);
            let real = StrutModel::real(
                machine,
                test.tool_length_mm,
                &scenario.truth,
                &scenario.platform_errors,
            );
            let fail = |reason| SimulationError {
                test: test.name.clone(),
                angle_deg: None,
                reason,
            };
            let centre_cmd = test.center_pose();
            let centre = real
                .realise(&ctrl.command(&centre_cmd), &centre_cmd)
                .map_err(fail)?
                .pose;
            let ball: Vector3<f64> = match setup.ball_in_bore {
                Some(b) => b,
                None => centre.position + setup.ball_shift,
            };
            // The burst sits in the first circle, at a drawn place away from its ends.
            let burst_start =
                t_feed_in + tl.circle_start_s(0) + tl.circle_s() * (0.2 + 0.6 * burst_at);
            let burst_first = (burst_start * rate) as u64;
            let burst = burst_first..burst_first + options.dropped_burst as u64;
            let mut noise = Rng::new(setup.noise_seed, 7);
            let mut jitter = Rng::new(setup.noise_seed, 8);
            let clock = rate * (1.0 + options.clock_ppm * 1e-6);
            let mut warm = centre;
            let mut samples = Vec::with_capacity(n as usize);
            for k in 0..n {
                let slot = if options.jitter_s > 0.0 {
                    (2.0 * jitter.uniform() - 1.0) * options.jitter_s
                } else {
                    0.0
                };
                let t = k as f64 / clock + slot - t_feed_in;
                let cmd = commanded(test, plan, &tl, &plan.directions, t);
                let sol = real.realise(&ctrl.command(&cmd), &warm).map_err(fail)?;
                warm = sol.pose;
                let moving = sol.pose.position + sol.pose.rotation * setup.moving_offset;
                let dev = bb.reading_um((moving - ball).norm(), radius, noise.normal());
                if !burst.contains(&k) {
                    samples.push((k, dev));
                }
            }
            Ok(SimulatedCapture {
                test: test.name.clone(),
                fixed_ball_mm: test.center_mm,
                feed_error_pct: feed_pct,
                samples,
            })
        })
        .collect()
}
