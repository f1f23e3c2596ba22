//! Leave-one-test-out validation: for each test, the identification made from every other test
//! predicts the held-out test's traces, and the prediction error is reported. The fit residual
//! only says how well the model explains the data it was fitted to; the held-out error says
//! how it will do on a measurement it has not seen, which is what the machine will run.

use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;
use serde::Serialize;

use crate::calibration::normal::NormalMatrix;
use crate::calibration::observability::{analyse, reduced_inverse, reduced_step};
use crate::calibration::pass::TraceSums;
use crate::calibration::prepared::PreparedTrace;
use crate::calibration::problem::TraceWarm;
use crate::calibration::problem::{CalibrationError, Problem};
use crate::calibration::setup::{GroupSums, noise_sigma_mm};
use crate::calibration::solver::{Identification, SolverOptions, identify_with_last_pass};
use crate::calibration::weighting::{Augmented, Weighting};
use crate::model::KinematicParams;
use crate::model::Machine;
use crate::model::params::{PARAM_COUNT, ParamVector};

/// One held-out test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldOut {
    /// The test left out.
    pub test: String,
    /// Rank of the identification without it.
    pub rank: usize,
    /// RMS of (measured − predicted) over the held-out traces, µm.
    pub rms_um: f64,
    /// Largest |measured − predicted| there, µm.
    pub max_um: f64,
    /// Samples held out.
    pub samples: usize,
    /// Why the test could not be validated (the others alone could not be identified, or the
    /// model could not predict it), instead of the figures.
    pub failed: Option<String>,
}

/// The validation of one identification.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Validation {
    /// Per test, in the order the traces first name them.
    pub tests: Vec<HeldOut>,
    /// RMS over every held-out sample of the tests that could be validated, µm.
    pub rms_um: f64,
}

/// The directions of the span of `basis` that `normal` sees: the eigenvectors of its
/// restriction there whose singular value is at least `relative_threshold` of the largest.
fn observable_within(
    basis: &[ParamVector],
    normal: &NormalMatrix,
    relative_threshold: f64,
) -> Vec<ParamVector> {
    let r = basis.len();
    let v = DMatrix::from_fn(PARAM_COUNT, r, |i, j| basis[j][i]);
    let nd = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| normal[(i, j)]);
    let eig = SymmetricEigen::new(v.transpose() * nd * &v);
    let sigma = |k: usize| eig.eigenvalues[k].max(0.0).sqrt();
    let smax = (0..r).map(sigma).fold(0.0, f64::max);
    (0..r)
        .filter(|&k| smax > 0.0 && sigma(k) >= relative_threshold * smax)
        .map(|k| ParamVector::from_column_slice((&v * eig.eigenvectors.column(k)).as_slice()))
        .collect()
}

/// Leaves each test of `problem` out in turn and predicts it with the identification from the
/// rest, made from `id` (the identification from every test, with `options`) by one
/// downdated Gauss–Newton step: the rest's normal equations are the whole pass's at `id`'s
/// parameters less the test's own, and the step from there is the rest's solution to first
/// order (its error is of order the step squared over the machine's lever arms, nanometres
/// for the tens of micrometres one test moves the solution). One pass at the solution and one
/// over each held-out test at its own solution, instead of an identification from scratch per
/// test: a measured study's validation costs about two passes.
pub fn leave_one_test_out(
    problem: &Problem,
    machine: &Machine,
    id: &Identification,
    options: &SolverOptions,
) -> Validation {
    let k = id.params.to_vector();
    // One pass at the solution: its sums per trace, and the set-up's sums as the
    // identification takes them (from its kept rows where the problem is small enough).
    let (whole, groups) = match problem.evaluate(&k, None, false) {
        Ok(eval) => {
            let groups = problem.setup_sums(&k, &eval);
            (Ok(eval.traces), groups)
        }
        Err(e) => (Err(e), Vec::new()),
    };
    let setup = Setup { at: k, groups };
    downdated(problem, machine, id, whole, &setup, options)
}

/// An identification's last pass, summed per trace, and its set-up's sums: what its
/// validation starts from.
#[derive(Clone, Debug)]
pub struct LastPass(Vec<TraceSums>, Setup);

/// The set-up's sums of an identification, and the parameters they were taken at.
#[derive(Clone, Debug)]
pub(crate) struct Setup {
    pub(crate) at: ParamVector,
    pub(crate) groups: Vec<GroupSums>,
}

/// [`identify`](crate::calibration::identify), keeping what [`validate`] needs of its last
/// pass.
pub fn identify_keeping_last_pass(
    problem: &Problem,
    machine: &Machine,
    options: &SolverOptions,
) -> Result<(Identification, LastPass), CalibrationError> {
    let (id, last, setup) = identify_with_last_pass(problem, machine, options)?;
    Ok((id, LastPass(last.traces, setup)))
}

/// [`leave_one_test_out`] from the identification's own last pass, one pass sooner.
pub fn validate(
    problem: &Problem,
    machine: &Machine,
    id: &Identification,
    last: LastPass,
    options: &SolverOptions,
) -> Validation {
    downdated(problem, machine, id, Ok(last.0), &last.1, options)
}

/// [`identify_keeping_last_pass`] and [`validate`] together.
pub fn identify_validated(
    problem: &Problem,
    machine: &Machine,
    options: &SolverOptions,
) -> Result<(Identification, Validation), CalibrationError> {
    let (id, last) = identify_keeping_last_pass(problem, machine, options)?;
    let validation = validate(problem, machine, &id, last, options);
    Ok((id, validation))
}

/// The validation from `whole`, the pass at `id`'s parameters summed per trace.
fn downdated(
    problem: &Problem,
    machine: &Machine,
    id: &Identification,
    whole: Result<Vec<TraceSums>, CalibrationError>,
    setup: &Setup,
    options: &SolverOptions,
) -> Validation {
    let noise_mm = noise_sigma_mm(problem).unwrap_or(0.0);
    let mut names: Vec<String> = Vec::new();
    for t in problem.traces() {
        if !names.contains(&t.test) {
            names.push(t.test.clone());
        }
    }
    let k = id.params.to_vector();
    // What the whole identification could see (analysed at the prior, as an identification
    // from the rest would be); a deserialised one has lost its basis and is analysed again.
    let whole_basis = match &whole {
        Ok(w) if id.observability.basis.len() != id.observability.rank => {
            let normal = w.iter().map(|t| t.normal).sum();
            analyse(&normal, &options.free, machine, options.rank_threshold).basis
        }
        _ => id.observability.basis.clone(),
    };
    let tests: Vec<HeldOut> = names
        .par_iter()
        .map(|name| {
            let of_test = |i: usize| problem.traces()[i].test == *name;
            let samples = problem
                .traces()
                .iter()
                .filter(|t| t.test == *name)
                .map(|t| t.theta.len())
                .sum();
            let run = || -> Result<(usize, f64, f64), CalibrationError> {
                let whole = whole.as_ref().map_err(Clone::clone)?;
                let (mut normal, mut gradient, mut rest) =
                    (NormalMatrix::zeros(), ParamVector::zeros(), 0usize);
                for t in whole.iter().filter(|t| !of_test(t.index)) {
                    normal += t.normal;
                    gradient += t.gradient;
                    rest += t.samples;
                }
                let free = options.free.count();
                if rest < free {
                    return Err(CalibrationError::TooFewSamples {
                        samples: rest,
                        free,
                    });
                }
                let basis = observable_within(&whole_basis, &normal, options.rank_threshold);
                if basis.is_empty() {
                    return Err(CalibrationError::NothingObservable { free });
                }
                // The rest's solution is the prior plus its observable part: the directions the
                // rest cannot see go back to the prior, as an identification from it leaves them.
                let prior = options.prior.to_vector();
                let rhs = gradient + normal * (k - prior);
                let step = reduced_step(&basis, &normal, &rhs, 0.0).ok_or(
                    CalibrationError::Unsolvable {
                        condition_number: f64::INFINITY,
                    },
                )?;
                let mut k_rest = prior + step;
                if options.weighting == Weighting::Generalised {
                    // The rest's generalised step from its ordinary solution, as an
                    // identification from it takes: its set-up's sums moved there.
                    let rest_setup: Vec<GroupSums> = setup
                        .groups
                        .iter()
                        .filter(|g| g.test != *name)
                        .cloned()
                        .collect();
                    let mut aug =
                        Augmented::new(&rest_setup, problem.scheme, &options.sources, &normal);
                    aug.moved(&(k_rest - setup.at));
                    let m = reduced_inverse(&basis, &normal);
                    let est = aug.estimator(m.as_ref(), &basis, noise_mm, options.weighting);
                    k_rest += est.step;
                }
                let held = problem.pass_by_trace(&k_rest, false, &|t| t.test == *name)?;
                let sq: f64 = held.iter().map(|t| t.residual_sq).sum();
                let max = held.iter().map(|t| t.residual_max).fold(0.0, f64::max);
                let n: usize = held.iter().map(|t| t.samples).sum();
                Ok((basis.len(), (sq / n.max(1) as f64).sqrt() * 1e3, max * 1e3))
            };
            match run() {
                Ok((rank, rms_um, max_um)) => HeldOut {
                    test: name.clone(),
                    rank,
                    rms_um,
                    max_um,
                    samples,
                    failed: None,
                },
                Err(e) => HeldOut {
                    test: name.clone(),
                    rank: 0,
                    rms_um: f64::NAN,
                    max_um: f64::NAN,
                    samples,
                    failed: Some(e.to_string()),
                },
            }
        })
        .collect();
    let (sq, n) = tests
        .iter()
        .filter(|t| t.failed.is_none())
        .fold((0.0, 0usize), |(sq, n), t| {
            (sq + t.rms_um * t.rms_um * t.samples as f64, n + t.samples)
        });
    Validation {
        tests,
        rms_um: if n > 0 {
            (sq / n as f64).sqrt()
        } else {
            f64::NAN
        },
    }
}

impl Problem {
    /// A pass at `k` over the groups whose primary trace `keep` selects, summed per member
    /// trace (in no particular order), keeping no warm start: what leave-one-test-out
    /// downdates and (without `rows`, residuals alone) predicts with.
    pub(super) fn pass_by_trace(
        &self,
        k: &ParamVector,
        rows: bool,
        keep: &(dyn Fn(&PreparedTrace) -> bool + Sync),
    ) -> Result<Vec<TraceSums>, CalibrationError> {
        let params = KinematicParams::from_vector(k);
        let parts: Vec<Vec<TraceSums>> = self
            .groups
            .par_iter()
            .filter(|g| keep(&self.traces[g.primary]))
            .map(|g| {
                let (p, _) = self.predict_group(g, &params, TraceWarm::default(), false, rows)?;
                Ok(self.fit_group(&p, false, false).0)
            })
            .collect::<Result<_, CalibrationError>>()?;
        Ok(parts.into_iter().flatten().collect())
    }
}
