//! Gauss–Newton (optionally Levenberg–Marquardt) identification on the observable subspace
//! fixed at the start, with every iteration recorded, and the parameter uncertainty from the
//! residual at the end.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::calibration::budget::{CHI2_WARNING, ErrorSources, SourceTerm};
use crate::calibration::observability::{Observability, analyse, reduced_inverse, reduced_step};
use crate::calibration::problem::{CalibrationError, Evaluation, Prediction, Problem, TraceFit};
use crate::calibration::setup::noise_sigma_mm;
use crate::calibration::validation::Setup;
use crate::calibration::weighting::{Augmented, Estimator, Weighting};
use crate::model::params::{PARAM_COUNT, ParamSet, ParamVector};
use crate::model::{KinematicParams, Machine};

/// Settings of the identification.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverOptions {
    /// Parameters to identify.
    pub free: ParamSet,
    /// Starting (prior) parameters; fixed and blind directions stay here.
    pub prior: KinematicParams,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Converged when the next Gauss–Newton step would be at most this (∞-norm), mm.
    pub step_tolerance_mm: f64,
    /// A singular value below this fraction of the largest is a blind direction.
    pub rank_threshold: f64,
    /// Levenberg–Marquardt damping to start with (0: plain Gauss–Newton).
    pub damping: f64,
    /// Keep the per-sample prediction of every iteration (what the app steps through).
    pub record_traces: bool,
    /// What is known of the measurement's errors: the uncertainty budget's inputs.
    pub sources: ErrorSources,
    /// How the samples are weighed: by the budget (generalised) or alike.
    pub weighting: Weighting,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            free: ParamSet::all(),
            prior: KinematicParams::zero(),
            max_iterations: 20,
            step_tolerance_mm: 1e-8,
            rank_threshold: 1e-6,
            damping: 0.0,
            record_traces: true,
            sources: ErrorSources::default(),
            weighting: Weighting::default(),
        }
    }
}

/// One state of the iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// 0 is the prior.
    pub iteration: usize,
    /// Parameters at this state.
    pub params: KinematicParams,
    /// RMS of the residual, µm.
    pub rms_um: f64,
    /// Largest |residual|, µm.
    pub max_abs_um: f64,
    /// ∞-norm of the step that led here, µm (0 for the prior).
    pub step_um: f64,
    /// Damping used for that step.
    pub damping: f64,
    /// Per-trace measured and predicted deviations, when recorded.
    pub traces: Option<Vec<TraceFit>>,
    /// The step that led here weighs the samples by the uncertainty budget (the generalised
    /// step after the ordinary iterations): the residual it leaves is the ordinary one's or
    /// larger, and the parameters nearer the truth.
    #[serde(default)]
    pub weighted: bool,
}

/// The parameters' uncertainty from the budget of every error source (see
/// [`crate::calibration::budget`]), and how well that budget explains the residual.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// Residual standard deviation `√(rᵀr / (m − rank))`, µm.
    pub residual_sigma_um: f64,
    /// Standard deviation of each parameter from the whole budget, µm (0 for fixed and blind
    /// ones). A lower bound where [`Self::missing`] names sources.
    pub std_um: Vec<f64>,
    /// Correlation matrix, 24 × 24 (0 where a deviation is 0).
    pub correlation: Vec<Vec<f64>>,
    /// The readings' white noise, estimated from them, µm.
    #[serde(default)]
    pub noise_sigma_um: f64,
    /// Each parameter's σ from the reading noise alone (`σ²(AᵀA)⁺`, as if every sample were
    /// independent): the lower bound, µm.
    #[serde(default)]
    pub noise_only_std_um: Vec<f64>,
    /// Each source's σ and its part of each parameter's σ (the parts add in quadrature).
    #[serde(default)]
    pub budget: Vec<SourceTerm>,
    /// The sources the inputs did not state, with where to state them.
    #[serde(default)]
    pub missing: Vec<String>,
    /// σ of the residual that the budget explains, µm.
    #[serde(default)]
    pub explained_sigma_um: f64,
    /// `rᵀr / E[rᵀr]`, the residual's χ²/dof against the budget: about 1 when the budget
    /// explains it.
    #[serde(default)]
    pub chi2_per_dof: f64,
    /// The estimate's covariance with the platform joints' errors ΔP, 24 rows of 18 (ΔP_i's x,
    /// y, z in turn), mm²; empty when the budget has no ΔP.
    #[serde(default)]
    pub platform_cross_mm2: Vec<Vec<f64>>,
}

impl Uncertainty {
    /// A plain warning when the residual is much larger than the budget explains.
    pub fn warning(&self) -> Option<String> {
        (self.chi2_per_dof > CHI2_WARNING).then(|| {
            format!(
                "the residual (σ {:.2} µm) is {:.1}× what the uncertainty budget explains ({:.2} µm): an error the model does not have (a loose holder, drift, thermal growth, unmodelled geometry) or a budget input set too small; the stated σ do not cover it",
                self.residual_sigma_um,
                self.chi2_per_dof.sqrt(),
                self.explained_sigma_um
            )
        })
    }

    /// Whether σ is a lower bound (some source was not stated).
    pub fn is_lower_bound(&self) -> bool {
        !self.missing.is_empty()
    }

    /// The parameters' covariance, mm², from σ and the correlations (`None` when the sizes
    /// are not the parameters').
    pub fn covariance_mm2(&self) -> Option<nalgebra::SMatrix<f64, PARAM_COUNT, PARAM_COUNT>> {
        if self.std_um.len() != PARAM_COUNT || self.correlation.len() != PARAM_COUNT {
            return None;
        }
        Some(nalgebra::SMatrix::from_fn(|i, j| {
            self.correlation[i].get(j).copied().unwrap_or(0.0)
                * self.std_um[i]
                * self.std_um[j]
                * 1e-6
        }))
    }
}

/// The result of one identification.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    /// Identified parameters.
    pub params: KinematicParams,
    /// Whether the next step fell below the tolerance.
    pub converged: bool,
    /// Every state, prior first.
    pub history: Vec<IterationRecord>,
    /// Rank analysis at the start.
    pub observability: Observability,
    /// Uncertainty at the end.
    pub uncertainty: Uncertainty,
    /// Samples used.
    pub samples: usize,
}

/// Steps up to this (∞-norm, mm) are taken on the linear model: the residual's curvature in K
/// is of order one over the machine's lever arms (≥ 100 mm), so the prediction is off by about
/// `|step|²/100 mm`, some 1e-12 mm here, far below the 0.1 µm a ball bar resolves.
pub const LINEAR_STEP_MM: f64 = 1e-5;

/// The generalised step (see [`crate::calibration::weighting`]) is taken on the linear model
/// up to this (∞-norm, mm): its residual error grows as the step squared, 0.75 nm at 61 µm.
pub const WEIGHTED_LINEAR_STEP_MM: f64 = 0.1;

/// What an identification computes before the measured values enter: the first pass's
/// prediction at the prior and the rank analysis of its `AᵀA`. A problem remeasured from the
/// one it was made on ([`Problem::remeasured`]), identified with the same prior, free set and
/// rank threshold, starts from it ([`identify_reusing`]): its iterations are then those of a
/// start from scratch, bit for bit, one solved pass sooner.
#[derive(Clone, Debug)]
pub struct Start {
    preparation: u64,
    prior: ParamVector,
    free: ParamSet,
    rank_threshold: f64,
    prediction: Prediction,
    observability: Observability,
}

impl Start {
    /// Whether it serves `problem` identified with `options`.
    pub fn serves(&self, problem: &Problem, options: &SolverOptions) -> bool {
        self.preparation == problem.preparation()
            && self.prior == options.prior.to_vector()
            && self.free == options.free
            && self.rank_threshold == options.rank_threshold
    }
}

/// Identifies the parameters from a prepared problem.
pub fn identify(
    problem: &Problem,
    machine: &Machine,
    options: &SolverOptions,
) -> Result<Identification, CalibrationError> {
    check_size(problem, options)?;
    let eval = problem.evaluate(&options.prior.to_vector(), None, options.record_traces)?;
    let observability = analyse(&eval.normal, &options.free, machine, options.rank_threshold);
    Ok(iterate(problem, options, eval, observability)?.0)
}

/// [`identify`], with its last pass (at the identified parameters) and its set-up's sums.
pub(crate) fn identify_with_last_pass(
    problem: &Problem,
    machine: &Machine,
    options: &SolverOptions,
) -> Result<(Identification, Evaluation, Setup), CalibrationError> {
    check_size(problem, options)?;
    let eval = problem.evaluate(&options.prior.to_vector(), None, options.record_traces)?;
    let observability = analyse(&eval.normal, &options.free, machine, options.rank_threshold);
    iterate(problem, options, eval, observability)
}

/// [`identify`] from `start` where it serves this problem and these options (else from
/// scratch), with the start of this identification for the next measurement of its traces.
pub fn identify_reusing(
    problem: &Problem,
    machine: &Machine,
    options: &SolverOptions,
    start: Option<&Arc<Start>>,
) -> Result<(Identification, Arc<Start>), CalibrationError> {
    check_size(problem, options)?;
    let start = match start.filter(|s| s.serves(problem, options)) {
        Some(s) => s.clone(),
        None => {
            let prediction = problem.predict_pass(&options.prior.to_vector(), None)?;
            Arc::new(Start {
                preparation: problem.preparation(),
                prior: prediction.k,
                free: options.free,
                rank_threshold: options.rank_threshold,
                observability: analyse(
                    &prediction.normal,
                    &options.free,
                    machine,
                    options.rank_threshold,
                ),
                prediction,
            })
        }
    };
    let eval = problem.fit(&start.prediction, options.record_traces);
    let (id, ..) = iterate(problem, options, eval, start.observability.clone())?;
    Ok((id, start))
}

/// Refuses what cannot be identified at all.
fn check_size(problem: &Problem, options: &SolverOptions) -> Result<(), CalibrationError> {
    let free = options.free.count();
    if free == 0 {
        return Err(CalibrationError::NoFreeParameters);
    }
    let samples = problem.sample_count();
    if samples < free {
        return Err(CalibrationError::TooFewSamples { samples, free });
    }
    Ok(())
}

/// The iteration from the first pass's evaluation `eval` at the prior, its last pass and its
/// set-up's sums.
fn iterate(
    problem: &Problem,
    options: &SolverOptions,
    mut eval: Evaluation,
    observability: Observability,
) -> Result<(Identification, Evaluation, Setup), CalibrationError> {
    let free = options.free.count();
    let samples = problem.sample_count();
    let mut k = options.prior.to_vector();
    if observability.rank == 0 {
        return Err(CalibrationError::NothingObservable { free });
    }
    let mut history = vec![IterationRecord {
        iteration: 0,
        params: options.prior,
        rms_um: rms(&eval),
        max_abs_um: eval.residual_max * 1e3,
        step_um: 0.0,
        damping: 0.0,
        traces: eval.fits.take(),
        weighted: false,
    }];
    let mut damping = options.damping;
    let mut converged = false;
    for iteration in 1..=options.max_iterations {
        let Some(step) = reduced_step(&observability.basis, &eval.normal, &eval.gradient, damping)
        else {
            // Not even a first step: the subspace let in directions the data cannot fix.
            if iteration == 1 {
                return Err(CalibrationError::Unsolvable {
                    condition_number: observability.condition_number,
                });
            }
            break;
        };
        let step_inf = step.amax();
        // Converged where the next step would change nothing that matters: the current
        // state, already evaluated, is the answer (no pass is spent on a negligible step).
        if step_inf <= options.step_tolerance_mm {
            converged = true;
            break;
        }
        let trial_k = k + step;
        // After a step this small the residual is linear in it to far below a picometre: the
        // pass is predicted from the rows just computed rather than solved sample by sample.
        let trial = pass_after(
            problem,
            &mut eval,
            &trial_k,
            &step,
            LINEAR_STEP_MM,
            iteration,
            options,
        )?;
        if damping > 0.0 && trial.residual_sq > eval.residual_sq {
            // Levenberg–Marquardt: reject, damp harder, try again from the same point.
            damping *= 10.0;
            eval.warm = trial.warm;
            if damping > 1e8 {
                break;
            }
            continue;
        }
        k = trial_k;
        eval = trial;
        history.push(record(iteration, &k, &mut eval, step_inf, damping, false));
        if damping > 0.0 {
            damping = (damping * 0.1).max(1e-12);
        }
    }
    let dof = samples.saturating_sub(observability.rank).max(1);
    let noise_mm =
        noise_sigma_mm(problem).unwrap_or_else(|| (eval.residual_sq / dof as f64).sqrt());
    let inverse = reduced_inverse(&observability.basis, &eval.normal);
    let setup = problem.setup_sums(&k, &eval);
    let aug = Augmented::new(&setup, problem.scheme, &options.sources, &eval.normal);
    let est: Estimator = aug.estimator(
        inverse.as_ref(),
        &observability.basis,
        noise_mm,
        options.weighting,
    );
    let at = k;
    let step_inf = est.step.amax();
    if step_inf > options.step_tolerance_mm {
        // The generalised step from the ordinary solution: the last state. The residual is
        // linear in K over it to far below the bar's resolution (after a 61 µm step on the
        // built-in study the linear model's residuals are within 0.75 nm of a solved pass's,
        // the model's curvature being that of lever arms of metres), so a problem that kept
        // its rows predicts the pass from them; a larger step, or no rows, is solved.
        let iteration = history.len();
        let next = k + est.step;
        eval = pass_after(
            problem,
            &mut eval,
            &next,
            &est.step,
            WEIGHTED_LINEAR_STEP_MM,
            iteration,
            options,
        )?;
        k = next;
        history.push(record(iteration, &k, &mut eval, step_inf, 0.0, true));
    }
    let sigma2 = eval.residual_sq / dof as f64;
    let b = aug.propagate(&est, noise_mm, samples);
    let cov = inverse.is_some().then_some(b.covariance);
    let std_um: Vec<f64> = (0..PARAM_COUNT)
        .map(|i| {
            cov.as_ref()
                .map_or(0.0, |c| c[(i, i)].max(0.0).sqrt() * 1e3)
        })
        .collect();
    let correlation = (0..PARAM_COUNT)
        .map(|i| {
            (0..PARAM_COUNT)
                .map(|j| {
                    let d = std_um[i] * std_um[j];
                    match (&cov, d > 0.0) {
                        (Some(c), true) => c[(i, j)] * 1e6 / d,
                        _ => 0.0,
                    }
                })
                .collect()
        })
        .collect();
    // What the ordinary estimate would state from the noise alone, whichever estimate is kept:
    // the figure a residual-only tool reports, and the lower bound of any honest one.
    let noise_only_std_um = (0..PARAM_COUNT)
        .map(|i| inverse.map_or(0.0, |m| m[(i, i)].max(0.0).sqrt() * noise_mm * 1e3))
        .collect();
    let id = Identification {
        params: KinematicParams::from_vector(&k),
        converged,
        history,
        observability,
        uncertainty: Uncertainty {
            residual_sigma_um: sigma2.sqrt() * 1e3,
            std_um,
            correlation,
            noise_sigma_um: noise_mm * 1e3,
            noise_only_std_um,
            budget: b.terms,
            missing: aug.missing.clone(),
            explained_sigma_um: (b.expected_residual_sq / dof as f64).sqrt() * 1e3,
            platform_cross_mm2: b
                .platform_cross
                .as_ref()
                .filter(|_| cov.is_some())
                .map(|c| c.row_iter().map(|r| r.iter().copied().collect()).collect())
                .unwrap_or_default(),
            chi2_per_dof: if b.expected_residual_sq > 0.0 {
                eval.residual_sq / b.expected_residual_sq
            } else {
                0.0
            },
        },
        samples,
    };
    Ok((id, eval, Setup { at, groups: setup }))
}

/// RMS of a pass's residual, µm.
fn rms(e: &Evaluation) -> f64 {
    (e.residual_sq / e.samples.max(1) as f64).sqrt() * 1e3
}

/// The state `iteration` reached at `k` by a step of ∞-norm `step_inf` (mm), whose pass is
/// `eval` (its fits are taken).
fn record(
    iteration: usize,
    k: &ParamVector,
    eval: &mut Evaluation,
    step_inf: f64,
    damping: f64,
    weighted: bool,
) -> IterationRecord {
    IterationRecord {
        iteration,
        params: KinematicParams::from_vector(k),
        rms_um: rms(eval),
        max_abs_um: eval.residual_max * 1e3,
        step_um: step_inf * 1e3,
        damping,
        traces: eval.fits.take(),
        weighted,
    }
}

/// The pass at `next` after a step `step` from `eval` (whose warm start it takes): predicted on
/// the linear model from `eval`'s rows up to `linear_mm` (∞-norm), else solved.
fn pass_after(
    problem: &Problem,
    eval: &mut Evaluation,
    next: &ParamVector,
    step: &ParamVector,
    linear_mm: f64,
    iteration: usize,
    options: &SolverOptions,
) -> Result<Evaluation, CalibrationError> {
    let step_inf = step.amax();
    let linear = (step_inf <= linear_mm)
        .then(|| problem.linear_step(eval, step, options.record_traces))
        .flatten();
    Ok(match linear {
        Some(mut t) => {
            t.warm = std::mem::take(&mut eval.warm);
            t
        }
        None => problem
            .evaluate(
                next,
                Some(std::mem::take(&mut eval.warm)),
                options.record_traces,
            )
            .map_err(|e| diverged(e, iteration, step_inf))?,
    })
}

/// The model a step leads to cannot reach the data: the iteration diverged, which is what the
/// user must hear, not the kinematics underneath.
fn diverged(e: CalibrationError, iteration: usize, step_inf: f64) -> CalibrationError {
    match e {
        CalibrationError::Kinematics { .. } => CalibrationError::Diverged {
            iteration,
            step_um: step_inf * 1e3,
            reason: Box::new(e),
        },
        other => other,
    }
}

impl Identification {
    /// Difference to a known truth projected on the observable subspace, ∞-norm, mm: what a
    /// noise-free identification must drive to zero.
    pub fn observable_error_mm(&self, truth: &KinematicParams) -> f64 {
        let d = self.params.to_vector() - truth.to_vector();
        let mut p = ParamVector::zeros();
        for v in &self.observability.basis {
            p += v * v.dot(&d);
        }
        p.amax()
    }

    /// Number of iterations taken (states after the prior).
    pub fn iterations(&self) -> usize {
        self.history.len().saturating_sub(1)
    }
}
