//! The identification's uncertainty budget. `σ²(AᵀA)⁺` alone treats every sample as
//! independent, but the errors of a test's set-up (the fixed ball's seating in its bore or its
//! shift under the spindle, the moving ball's offset) are the same for every sample of that
//! test, the bar's length error the same for every reading, and the platform joints' errors
//! ΔP the same for the whole measurement: they do not average out. The measured deviations'
//! covariance is therefore
//!
//! `Σ = σₙ²·I + Σ_t B_t S_t B_tᵀ + σ_ℓ²·11ᵀ + σ_P²·A_P A_Pᵀ`
//!
//! (`B_t` a test's samples' sensitivity to its set-up, `A_P = ∂R/∂ΔP`), and the least-squares
//! estimate `δK = M·Aᵀ·ΔR` (`M` the inverse of `AᵀA` on the observable subspace) has the sandwich
//! covariance `M·AᵀΣA·M`, one term a source. The set-up sensitivities need no solve: a reading
//! `|m − b|` moves by `−n` with the fixed ball and by `Rᵀn` with the moving ball's offset in the
//! tool frame (`n` the bar's unit vector). `∂R/∂ΔP_i = −(∂R/∂ΔQ_i)·R` at a test's fixed
//! orientation `R`, from the rows themselves. The sums over a test's samples are taken on 64
//! of them spread over the circle (the sensitivities are smooth in the angle, so the sums of
//! their products are exact to far below a per cent); `AᵀA` is the pass's own, over every
//! sample.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, Matrix3, SMatrix};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::calibration::centre::project_centre_shift;
use crate::calibration::normal::Gram;
use crate::calibration::pass::Evaluation;
use crate::calibration::prepared::PreparedTrace;
use crate::calibration::problem::{Problem, TraceWarm};
use crate::measurement::ballbar::MEAN_NORM_3D;
use crate::measurement::plan::TestPlan;
use crate::measurement::scheme::Scheme;
use crate::model::params::{PARAM_COUNT, ParamVector, dq_index};
use crate::model::{KinematicParams, Machine, STRUTS};

/// Samples of a test on which its set-up sensitivities are summed.
const BUDGET_SAMPLES: usize = 64;

/// The residual is "much larger" than the budget explains beyond this χ²/dof (its σ twice).
pub const CHI2_WARNING: f64 = 4.0;

/// What an identification is told of its measurement's errors, σ in µm (`None`: not known).
/// They live where the user knows them: the holders' repeatability and the set-up's in the
/// plan, the platform joints' in the machine file. The bar's white noise is estimated from
/// the readings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorSources {
    /// Per holder: the mean distance by which the fixed ball misses its place in a bore.
    pub holder_repeatability_um: BTreeMap<String, f64>,
    /// The bar's calibrated length.
    pub bar_length_um: Option<f64>,
    /// A measured and removed set-up error (the moving ball's offset; Conv-B's ball shift).
    pub measured_setup_um: Option<f64>,
    /// Conv-A's unmeasured shift of a ball set under the spindle.
    pub conv_a_ball_shift_um: Option<f64>,
    /// Conv-A's unmeasured moving-ball offset.
    pub conv_a_moving_ball_offset_um: Option<f64>,
    /// Each component of the platform joints' errors ΔP.
    pub platform_joints_um: Option<f64>,
}

impl ErrorSources {
    /// The sources a plan and a machine file state.
    pub fn of(plan: &TestPlan, machine: &Machine) -> Self {
        let u = &plan.uncertainty;
        Self {
            holder_repeatability_um: plan
                .jig
                .holders
                .iter()
                .filter_map(|(name, h)| Some((name.clone(), h.repeatability_um?)))
                .collect(),
            bar_length_um: u.bar_length_um,
            measured_setup_um: u.measured_setup_um,
            conv_a_ball_shift_um: u.conv_a_ball_shift_um,
            conv_a_moving_ball_offset_um: u.conv_a_moving_ball_offset_um,
            platform_joints_um: machine.platform_joint_sigma_um,
        }
    }

    /// The sources for traces whose manifest names the plan `traces_plan`: `plan`'s when one
    /// is given, else the built-in plan's when the traces name it, else only the machine
    /// file's (the plan's terms are then missing, and the σ a lower bound that says so).
    pub fn for_traces(plan: Option<&TestPlan>, traces_plan: &str, machine: &Machine) -> Self {
        match plan {
            Some(p) => Self::of(p, machine),
            None => {
                let builtin = TestPlan::builtin();
                if traces_plan == builtin.name {
                    Self::of(&builtin, machine)
                } else {
                    Self {
                        platform_joints_um: machine.platform_joint_sigma_um,
                        ..Self::default()
                    }
                }
            }
        }
    }
}

/// One source's part of the parameters' uncertainty.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceTerm {
    /// What it is.
    pub source: String,
    /// Its σ as given (or estimated, for the reading noise), µm; for the fixed ball, the
    /// largest of its holders' σ per axis.
    pub sigma_um: f64,
    /// Each parameter's σ from this source alone, µm.
    pub std_um: Vec<f64>,
}

/// The names of the sources, as reports show them.
pub mod source {
    /// White noise of the readings (estimated from them).
    pub const NOISE: &str = "reading noise";
    /// The fixed ball's seating in its bore, or its shift under the spindle.
    pub const FIXED_BALL: &str = "fixed ball";
    /// The moving ball's offset from the spindle axis.
    pub const MOVING_BALL: &str = "moving ball";
    /// The bar's calibrated length.
    pub const BAR_LENGTH: &str = "bar length";
    /// The platform joints' errors ΔP (not identified).
    pub const PLATFORM_JOINTS: &str = "platform joints ΔP";
}

/// The budget's result: the covariance (as σ and correlations) and what explains it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Budget {
    pub covariance_mm2: SMatrix<f64, PARAM_COUNT, PARAM_COUNT>,
    pub noise_sigma_um: f64,
    pub terms: Vec<SourceTerm>,
    pub missing: Vec<String>,
    /// `E[rᵀr]` under the budget, mm².
    pub expected_residual_sq: f64,
    /// The covariance of the estimate with the platform joints' errors ΔP (24 × 18), mm²,
    /// when the budget has them: what a prediction of the tool tip, which ΔP moves too, needs.
    pub platform_cross_mm2: Option<DMatrix<f64>>,
}

type Cov = SMatrix<f64, PARAM_COUNT, PARAM_COUNT>;

/// What one test contributes: its sensitivities summed over its samples.
struct TestSums {
    /// `A_tᵀA_t` (for ΔP).
    gram: Cov,
    /// `A_tᵀB_t`, the fixed ball's 3 columns then the moving ball's 2 and the bar's 1.
    cross: SMatrix<f64, PARAM_COUNT, 6>,
    /// `B_tᵀB_t`.
    setup_gram: SMatrix<f64, 6, 6>,
    /// The test's orientation (tool → machine).
    rotation: Matrix3<f64>,
    /// σ per axis of its fixed ball's place, mm (`None`: not known).
    fixed_ball_mm: Option<f64>,
}

/// The budget of an identification at `k`, whose last pass is `eval`, on the observable
/// subspace `basis` with `M` = `inverse` (`None` when `AᵀA` is not invertible there).
pub(crate) fn budget(
    problem: &Problem,
    k: &ParamVector,
    eval: &Evaluation,
    inverse: Option<&Cov>,
    rank: usize,
    sources: &ErrorSources,
) -> Budget {
    let zero = Cov::zeros();
    let m = inverse.unwrap_or(&zero);
    let noise_mm = noise_sigma_mm(problem).unwrap_or_else(|| {
        (eval.residual_sq / eval.samples.saturating_sub(rank).max(1) as f64).sqrt()
    });
    let scheme = problem.scheme;
    let (ball_um, moving_um) = match scheme {
        Scheme::ConvA => (
            sources.conv_a_ball_shift_um,
            sources.conv_a_moving_ball_offset_um,
        ),
        Scheme::ConvB => (sources.measured_setup_um, sources.measured_setup_um),
        _ => (None, sources.measured_setup_um),
    };
    let tests = test_sums(problem, k, eval, sources, ball_um);
    let mut platform_cross = None;
    let mut missing = Vec::new();
    let mut terms = Vec::new();
    let mut covariance = m * noise_mm * noise_mm;
    let samples = eval.samples as f64;
    let mut expected = noise_mm * noise_mm * (samples - rank as f64).max(0.0);
    let sigma_of = |c: &Cov| -> Vec<f64> {
        (0..PARAM_COUNT)
            .map(|i| c[(i, i)].max(0.0).sqrt() * 1e3)
            .collect()
    };
    terms.push(SourceTerm {
        source: source::NOISE.into(),
        sigma_um: noise_mm * 1e3,
        std_um: sigma_of(&covariance),
    });
    // A term `M·C·S·Cᵀ·M` of columns `C` (sensitivity of Aᵀ to the source) with variance `s²`,
    // and its share of the residual `s²·tr(D − CᵀMC)` (`D` the columns' own Gram).
    let mut add = |name: &str, sigma_um: f64, parts: Vec<(f64, DMatrix<f64>, DMatrix<f64>)>| {
        let mut c = Cov::zeros();
        let mut e = 0.0;
        for (s2, cols, gram) in &parts {
            let mc = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| m[(i, j)]) * cols;
            let t = &mc * mc.transpose() * *s2;
            c += Cov::from_fn(|i, j| t[(i, j)]);
            e += s2 * (gram.trace() - (cols.transpose() * &mc).trace());
        }
        covariance += c;
        expected += e.max(0.0);
        terms.push(SourceTerm {
            source: name.into(),
            sigma_um,
            std_um: sigma_of(&c),
        });
    };
    let dyn_cols = |t: &TestSums, from: usize, n: usize| {
        (
            DMatrix::from_fn(PARAM_COUNT, n, |i, j| t.cross[(i, from + j)]),
            DMatrix::from_fn(n, n, |i, j| t.setup_gram[(from + i, from + j)]),
        )
    };
    // The fixed ball: 3 axes in a bore, 2 (XY) under the spindle.
    let ball_axes = if scheme.ball_under_spindle() { 2 } else { 3 };
    let ball: Option<Vec<_>> = tests
        .iter()
        .map(|t| {
            let s = t.fixed_ball_mm?;
            let (c, d) = dyn_cols(t, 0, ball_axes);
            Some((s * s, c, d))
        })
        .collect();
    match ball {
        Some(parts) if !tests.is_empty() => {
            let largest = tests
                .iter()
                .filter_map(|t| t.fixed_ball_mm)
                .fold(0.0, f64::max);
            add(source::FIXED_BALL, largest * 1e3, parts);
        }
        _ => missing.push(if scheme.uses_jig() {
            "fixed ball (jig.holders.<name>.repeatability_um in the plan)".to_string()
        } else {
            "fixed ball (uncertainty.measured_setup_um or conv_a_ball_shift_um in the plan)"
                .to_string()
        }),
    }
    match moving_um {
        Some(s) => {
            let s2 = (s * 1e-3).powi(2);
            let parts = tests
                .iter()
                .map(|t| {
                    let (c, d) = dyn_cols(t, 3, 2);
                    (s2, c, d)
                })
                .collect();
            add(source::MOVING_BALL, s, parts);
        }
        None => missing.push(
            "moving ball (uncertainty.measured_setup_um or conv_a_moving_ball_offset_um in the plan)"
                .into(),
        ),
    }
    match sources.bar_length_um {
        Some(s) => {
            // One error for every reading: the tests' columns add before they are squared.
            let mut cols = DMatrix::zeros(PARAM_COUNT, 1);
            let mut gram = DMatrix::zeros(1, 1);
            for t in &tests {
                cols += dyn_cols(t, 5, 1).0;
                gram += dyn_cols(t, 5, 1).1;
            }
            add(
                source::BAR_LENGTH,
                s,
                vec![((s * 1e-3).powi(2), cols, gram)],
            );
        }
        None => missing.push("bar length (uncertainty.bar_length_um in the plan)".into()),
    }
    match sources.platform_joints_um {
        Some(s) => {
            // `AᵀA_P` and `A_PᵀA_P` from each test's Gram: `∂R/∂ΔP_i = −(∂R/∂ΔQ_i)·R`.
            let mut cols = DMatrix::zeros(PARAM_COUNT, 3 * STRUTS);
            let mut gram = DMatrix::zeros(3 * STRUTS, 3 * STRUTS);
            for t in &tests {
                let mut rot = DMatrix::zeros(PARAM_COUNT, 3 * STRUTS);
                for i in 0..STRUTS {
                    for a in 0..3 {
                        for b in 0..3 {
                            rot[(dq_index(i, a), 3 * i + b)] = -t.rotation[(a, b)];
                        }
                    }
                }
                let g = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| t.gram[(i, j)]);
                cols += &g * &rot;
                gram += rot.transpose() * &g * &rot;
            }
            let s2 = (s * 1e-3).powi(2);
            platform_cross =
                Some(DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| m[(i, j)]) * &cols * s2);
            add(
                source::PLATFORM_JOINTS,
                s,
                vec![((s * 1e-3).powi(2), cols, gram)],
            );
        }
        None => missing
            .push("platform joints ΔP (uncertainty.platform_joints_um in the machine file)".into()),
    }
    Budget {
        covariance_mm2: covariance,
        noise_sigma_um: noise_mm * 1e3,
        terms,
        missing,
        expected_residual_sq: expected,
        platform_cross_mm2: platform_cross,
    }
}

/// σ of the readings' white noise, mm, from their fourth differences (a smooth deviation of
/// tens of µm adds nothing to them; white noise of σ gives them a variance of 70σ²), pooled
/// over the traces. `None` when no trace has five samples.
fn noise_sigma_mm(problem: &Problem) -> Option<f64> {
    let mut sum = 0.0;
    let mut count = 0usize;
    for m in &problem.measured {
        for w in m.windows(5) {
            let d4 = w[0] - 4.0 * w[1] + 6.0 * w[2] - 4.0 * w[3] + w[4];
            sum += d4 * d4;
            count += 1;
        }
    }
    (count > 0).then(|| (sum / (70.0 * count as f64)).sqrt())
}

/// Each test's sums: its runs share its set-up (the ball stays seated from one direction to the
/// other), so the groups of traces of one test (one group when the runs visit the same angles,
/// one a run when they do not, as raw captures) add into one.
fn test_sums(
    problem: &Problem,
    k: &ParamVector,
    eval: &Evaluation,
    sources: &ErrorSources,
    ball_under_spindle_um: Option<f64>,
) -> Vec<TestSums> {
    let mut tests: Vec<(String, TestSums)> = Vec::new();
    for (name, sums) in group_sums(problem, k, eval, sources, ball_under_spindle_um) {
        match tests.iter_mut().find(|(n, _)| *n == name) {
            Some((_, t)) => {
                t.gram += sums.gram;
                t.cross += sums.cross;
                t.setup_gram += sums.setup_gram;
            }
            None => tests.push((name, sums)),
        }
    }
    tests.into_iter().map(|(_, t)| t).collect()
}

/// Each group's sums (the runs that visit the same angles), with its test's name, from
/// [`BUDGET_SAMPLES`] of its primary trace's samples weighted to all of its members'.
fn group_sums(
    problem: &Problem,
    k: &ParamVector,
    eval: &Evaluation,
    sources: &ErrorSources,
    ball_under_spindle_um: Option<f64>,
) -> Vec<(String, TestSums)> {
    let params = KinematicParams::from_vector(k);
    let scheme = problem.scheme;
    problem
        .groups
        .par_iter()
        .enumerate()
        .filter_map(|(gi, g)| {
            let primary = &problem.traces[g.primary];
            let n = primary.theta.len();
            if n == 0 {
                return None;
            }
            let total: usize = n + g
                .twins
                .iter()
                .map(|(i, _)| problem.traces[*i].theta.len())
                .sum::<usize>();
            let stride = n.div_ceil(BUDGET_SAMPLES).max(1);
            let picked: Vec<usize> = (0..n).step_by(stride).collect();
            let sub = subsample(primary, &picked);
            // The last pass's poses, and its factorisations where it kept them: each picked
            // sample then solves in place of where it was solved last (micrometres at most).
            let last = eval.warm.get(gi);
            let warm = TraceWarm {
                poses: last
                    .filter(|w| w.poses.len() == n)
                    .map(|w| pick(&w.poses, &picked))
                    .unwrap_or_default(),
                factors: last
                    .filter(|w| w.factors.len() == n)
                    .map(|w| pick(&w.factors, &picked))
                    .unwrap_or_default(),
            };
            let keep_factors = !warm.factors.is_empty();
            let mut rows = Vec::with_capacity(picked.len());
            problem
                .predict_trace(&sub, &params, warm, keep_factors, true, |_, _, row| {
                    rows.push(*row)
                })
                .ok()?;
            let ball = if scheme.ball_under_spindle() {
                sub.centre_pose.position
            } else {
                sub.fixed_ball
            };
            let rotation = *sub.centre_pose.rotation.matrix();
            // The set-up's columns, packed in a row's place so that Conv-A's projection of the
            // centre shift treats them as it treats the rows.
            let mut setup: Vec<ParamVector> = (0..sub.unit.len())
                .map(|s| {
                    let p = sub.commanded_pose(s, problem.radius_mm);
                    let d = p.position - ball;
                    let nrm = d / d.norm();
                    let tool = rotation.transpose() * nrm;
                    let mut b = ParamVector::zeros();
                    b[0] = -nrm.x;
                    b[1] = -nrm.y;
                    b[2] = -nrm.z;
                    b[3] = tool.x;
                    b[4] = tool.y;
                    b[5] = 1.0;
                    b
                })
                .collect();
            if scheme.center_compensated() {
                project_centre_shift(&sub.unit, &mut rows);
                project_centre_shift(&sub.unit, &mut setup);
            }
            let w = total as f64 / picked.len() as f64;
            let mut sums = TestSums {
                gram: Cov::zeros(),
                cross: SMatrix::zeros(),
                setup_gram: SMatrix::zeros(),
                rotation,
                fixed_ball_mm: if scheme.uses_jig() {
                    sources
                        .holder_repeatability_um
                        .get(&primary.holder)
                        .map(|r| r * 1e-3 / MEAN_NORM_3D)
                } else {
                    ball_under_spindle_um.map(|s| s * 1e-3)
                },
            };
            // `AᵀA` as the passes take it (one matrix product); the set-up's few columns by hand
            // (nalgebra's products of 24-row temporaries, a sample at a time, cost ten times more).
            let mut gram = Gram::default();
            gram.add(&rows, w);
            sums.gram = gram.normal();
            for (a, b) in rows.iter().zip(&setup) {
                for j in 0..6 {
                    let bj = b[j] * w;
                    for i in 0..PARAM_COUNT {
                        sums.cross[(i, j)] += a[i] * bj;
                    }
                    for i in 0..6 {
                        sums.setup_gram[(i, j)] += b[i] * bj;
                    }
                }
            }
            Some((primary.test.clone(), sums))
        })
        .collect()
}

/// The entries of `v` at `picked`.
fn pick<T: Clone>(v: &[T], picked: &[usize]) -> Vec<T> {
    picked.iter().map(|&s| v[s].clone()).collect()
}

/// `t` at the samples `picked` only.
fn subsample(t: &PreparedTrace, picked: &[usize]) -> PreparedTrace {
    PreparedTrace {
        test: t.test.clone(),
        direction: t.direction,
        holder: t.holder.clone(),
        nominal: t.nominal,
        fixed_ball: t.fixed_ball,
        strut_offsets_mm: t.strut_offsets_mm,
        theta: pick(&t.theta, picked),
        unit: pick(&t.unit, picked),
        commanded: pick(&t.commanded, picked),
        centre_commanded: t.centre_commanded,
        centre_pose: t.centre_pose,
    }
}
