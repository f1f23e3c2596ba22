//! The plan designer: which tests are worth the machine time. Every bore × Z level × tool
//! orientation (A, B on a grid) that the machine reaches all round the circle is a candidate;
//! N of them are picked by a greedy start and a Fedorov-style exchange, maximising an
//! observability index of the column-scaled sensitivity in the observable subspace:
//! D-optimality (log det of the information, O₁ of the robot-calibration literature in its
//! product-of-singular-values form), E-optimality (the smallest singular value, O₃) or the
//! inverse condition number (O₂). The predicted σ of each parameter follows from the
//! information (`σ_n²·(AᵀA)⁺` in the observable subspace, per µm of reading noise).

use nalgebra::{DMatrix, SMatrix, SymmetricEigen};
use rayon::prelude::*;
use serde::Serialize;

use crate::calibration::Problem;
use crate::measurement::ballbar::{SamplingOptions, check_test_reachable, simulate};
use crate::measurement::plan::TestSpec;
use crate::measurement::{Scenario, Scheme, TestPlan};
use crate::model::params::PARAM_COUNT;
use crate::model::{KinematicParams, Machine};

/// 24 × 24.
type Info = SMatrix<f64, PARAM_COUNT, PARAM_COUNT>;

/// Tool orientations the candidates take, degrees (A and B each).
pub const ORIENTATIONS_DEG: [f64; 3] = [-10.0, 0.0, 10.0];
/// Samples per circle of the candidates' sensitivity (scaled to the plan's sampling after).
const DESIGN_SAMPLES: usize = 48;
/// Relative threshold on singular values for the observable subspace (as the identification).
const RANK_THRESHOLD: f64 = 1e-6;

/// The index maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Criterion {
    /// log det: the volume of the confidence ellipsoid (D-optimal).
    D,
    /// The smallest singular value: the worst direction (E-optimal).
    E,
    /// The inverse condition number: how evenly every direction is seen.
    Cond,
}

impl Criterion {
    /// From its command-line name.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "d" => Some(Self::D),
            "e" => Some(Self::E),
            "cond" => Some(Self::Cond),
            _ => None,
        }
    }
}

/// A designed plan.
#[derive(Clone, Debug, Serialize)]
pub struct Design {
    /// The plan: the chosen tests, the jig and evaluation of the plan it started from.
    #[serde(skip)]
    pub plan: TestPlan,
    /// The scheme designed for.
    pub scheme: Scheme,
    /// The index.
    pub criterion: Criterion,
    /// Every candidate (bore, Z level, A, B).
    pub candidates: Vec<TestSpec>,
    /// Indices of the chosen ones, in the order the plan lists them.
    pub chosen: Vec<usize>,
    /// The index of the best plan of n tests found on the way, n = 1 … N (greedy).
    pub criterion_by_tests: Vec<f64>,
    /// The index of the final plan, and of the starting plan with all its tests.
    pub criterion_final: f64,
    /// Its reference value: the starting plan's.
    pub criterion_reference: f64,
    /// Rank of the chosen tests' sensitivity, and of the starting plan's.
    pub rank: usize,
    /// The starting plan's rank.
    pub reference_rank: usize,
    /// Predicted σ per parameter per µm of reading noise, µm (chosen tests).
    pub sigma_um: Vec<f64>,
    /// The same for the starting plan.
    pub reference_sigma_um: Vec<f64>,
}

/// Why a plan cannot be designed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// Default measures nothing.
    #[error("Default identifies nothing: design for Conv-A, Conv-B or Proposed")]
    Default,
    /// Too few candidates for the tests asked.
    #[error("{asked} tests: only {available} candidate tests are reachable all round the circle")]
    TooFew {
        /// Asked.
        asked: usize,
        /// There are.
        available: usize,
    },
    /// A test count out of range.
    #[error("the number of tests: expected 1 to 100, found {0}")]
    Count(usize),
}

/// Designs `n` tests on `study`'s machine and jig for `scheme` (Default measures nothing: a
/// design asked with it selected is for Proposed).
pub fn design_for_study(
    study: &crate::study::Study,
    n: usize,
    scheme: Scheme,
    criterion: Criterion,
) -> Result<Design, DesignError> {
    let scheme = if scheme == Scheme::Default {
        Scheme::Proposed
    } else {
        scheme
    };
    design(&study.machine, &study.plan, n, scheme, criterion)
}

/// Every candidate of `plan`'s jig that the machine reaches all round the circle.
pub fn candidates(machine: &Machine, plan: &TestPlan) -> Vec<TestSpec> {
    let mut specs = Vec::new();
    for bore in &plan.jig.bores {
        for z in &plan.z_levels {
            for a in ORIENTATIONS_DEG {
                for b in ORIENTATIONS_DEG {
                    specs.push(TestSpec {
                        name: String::new(),
                        bore: bore.number,
                        z_level: z.level,
                        a_deg: a,
                        b_deg: b,
                    });
                }
            }
        }
    }
    let ok: Vec<bool> = specs
        .par_iter()
        .map(|s| {
            plan.resolve_spec(s)
                .is_some_and(|t| check_test_reachable(machine, &t, plan.radius_mm, 360).is_ok())
        })
        .collect();
    specs
        .into_iter()
        .zip(ok)
        .filter_map(|(s, ok)| ok.then_some(s))
        .enumerate()
        .map(|(k, mut s)| {
            s.name = format!("c{:03}", k + 1);
            s
        })
        .collect()
}

/// `AᵀA` of one test measured by `scheme` in the plan's directions at the plan's sampling.
fn information(machine: &Machine, plan: &TestPlan, scheme: Scheme, spec: &TestSpec) -> Info {
    let zero = Info::zeros();
    let Some(test) = plan.resolve_spec(spec) else {
        return zero;
    };
    let sampling = SamplingOptions {
        samples_per_circle: DESIGN_SAMPLES,
        directions: plan.directions.clone(),
    };
    let scenario = Scenario::noise_free("design", KinematicParams::zero());
    let Ok(set) = simulate(
        machine,
        plan,
        std::slice::from_ref(&test),
        &scenario,
        scheme,
        &KinematicParams::zero(),
        &sampling,
        0,
    ) else {
        return zero;
    };
    let Ok(problem) = Problem::new(machine, &set) else {
        return zero;
    };
    let Ok(pass) = problem.evaluate(&crate::model::params::ParamVector::zeros(), None, false)
    else {
        return zero;
    };
    let mut m = Info::zeros();
    for (t, lin) in problem.traces().iter().zip(pass.linear.iter().flatten()) {
        for s in 0..t.theta.len() {
            let r = lin.row(s);
            m += r * r.transpose();
        }
    }
    m * (plan.samples_per_circle as f64 / DESIGN_SAMPLES as f64)
}

/// The observable subspace of `all` after column scaling `d`: an orthonormal basis (24 × r).
fn observable_basis(all: &Info, d: &[f64; PARAM_COUNT]) -> DMatrix<f64> {
    let scaled = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| all[(i, j)] * d[i] * d[j]);
    let eig = SymmetricEigen::new(scaled);
    let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let keep: Vec<usize> = (0..PARAM_COUNT)
        .filter(|&k| eig.eigenvalues[k] >= top * RANK_THRESHOLD * RANK_THRESHOLD)
        .collect();
    DMatrix::from_fn(PARAM_COUNT, keep.len(), |i, j| {
        eig.eigenvectors[(i, keep[j])]
    })
}

/// The criterion and the rank of the scaled information `m` projected on `u`.
fn score(
    m: &Info,
    d: &[f64; PARAM_COUNT],
    u: &DMatrix<f64>,
    c: Criterion,
    ridge: f64,
) -> (f64, usize) {
    let scaled = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| m[(i, j)] * d[i] * d[j]);
    let f = u.transpose() * scaled * u;
    let eig = SymmetricEigen::new(f);
    let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let rank = eig
        .eigenvalues
        .iter()
        .filter(|&&l| top > 0.0 && l >= top * RANK_THRESHOLD * RANK_THRESHOLD)
        .count();
    let low = eig
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(0.0);
    let value = match c {
        Criterion::D => eig
            .eigenvalues
            .iter()
            .map(|l| (l.max(0.0) + ridge).ln())
            .sum(),
        Criterion::E => low.sqrt(),
        Criterion::Cond => {
            if top > 0.0 {
                (low / top).sqrt()
            } else {
                0.0
            }
        }
    };
    (value, rank)
}

/// Predicted σ per parameter per µm of reading noise, µm: `√diag(U (Uᵀ M U)⁻¹ Uᵀ)` with `U`
/// the observable basis (unscaled).
fn sigma_um(m: &Info, d: &[f64; PARAM_COUNT], u: &DMatrix<f64>) -> Vec<f64> {
    // In scaled coordinates k' = k / d, so the covariance of k is D C' D.
    let scaled = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| m[(i, j)] * d[i] * d[j]);
    let f = u.transpose() * scaled * u;
    let Some(inv) = f.try_inverse() else {
        return vec![f64::INFINITY; PARAM_COUNT];
    };
    let c = u * inv * u.transpose();
    // AᵀA in mm/mm with 1 µm of noise: σ² in µm².
    (0..PARAM_COUNT)
        .map(|i| (c[(i, i)].max(0.0)).sqrt() * d[i])
        .collect()
}

/// Picks `n` tests for `scheme` by `criterion` from the candidates of `plan`'s jig; the
/// result keeps `plan`'s jig, Z levels, evaluation and capture.
pub fn design(
    machine: &Machine,
    plan: &TestPlan,
    n: usize,
    scheme: Scheme,
    criterion: Criterion,
) -> Result<Design, DesignError> {
    if scheme == Scheme::Default {
        return Err(DesignError::Default);
    }
    if !(1..=100).contains(&n) {
        return Err(DesignError::Count(n));
    }
    let candidates = candidates(machine, plan);
    if candidates.len() < n {
        return Err(DesignError::TooFew {
            asked: n,
            available: candidates.len(),
        });
    }
    let infos: Vec<Info> = candidates
        .par_iter()
        .map(|c| information(machine, plan, scheme, c))
        .collect();
    let reference = plan
        .tests
        .par_iter()
        .map(|t| information(machine, plan, scheme, t))
        .reduce(Info::zeros, |a, b| a + b);
    let all: Info = infos.iter().fold(Info::zeros(), |a, b| a + b);
    // Column scaling: every parameter's column to unit norm over all candidates.
    let d: [f64; PARAM_COUNT] = std::array::from_fn(|i| {
        if all[(i, i)] > 0.0 {
            1.0 / all[(i, i)].sqrt()
        } else {
            0.0
        }
    });
    let u = observable_basis(&all, &d);
    // A ridge lets the greedy start compare plans that do not yet see every direction.
    let ridge = 1e-9;
    let sum = |set: &[usize]| set.iter().fold(Info::zeros(), |a, &k| a + infos[k]);
    let eval = |set: &[usize]| score(&sum(set), &d, &u, criterion, ridge).0;
    let mut chosen: Vec<usize> = Vec::new();
    let mut criterion_by_tests = Vec::new();
    for _ in 0..n {
        let best = (0..infos.len()).filter(|k| !chosen.contains(k)).map(|k| {
            let mut s = chosen.clone();
            s.push(k);
            // The D index until the plan sees every direction: E and the condition number
            // are zero for all of them before.
            let v = score(&sum(&s), &d, &u, Criterion::D, ridge).0;
            (k, v)
        });
        let best = first_best(best);
        let Some((k, _)) = best else { break };
        chosen.push(k);
        criterion_by_tests.push(eval(&chosen));
    }
    // Fedorov-style exchange: swap a chosen test for a candidate while that improves the index.
    let mut current = eval(&chosen);
    for _ in 0..50 {
        let mut improved = false;
        for i in 0..chosen.len() {
            let best = (0..infos.len()).filter(|k| !chosen.contains(k)).map(|k| {
                let mut s = chosen.clone();
                s[i] = k;
                (k, eval(&s))
            });
            let best = first_best(best);
            if let Some((k, v)) = best
                && v > current * (1.0 + 1e-9) + 1e-12
            {
                chosen[i] = k;
                current = v;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    let final_info = sum(&chosen);
    let (_, rank) = score(&final_info, &d, &u, criterion, 0.0);
    let (criterion_reference, reference_rank) = score(&reference, &d, &u, criterion, ridge);
    let criterion_reference = if criterion == Criterion::D {
        criterion_reference
    } else {
        score(&reference, &d, &u, criterion, 0.0).0
    };
    let mut out_plan = plan.clone();
    // The evaluation keeps its positions as jig-only tests.
    let positions = &plan.evaluation.positions;
    out_plan.evaluation.tests = plan
        .tests
        .iter()
        .chain(&plan.evaluation.tests)
        .filter(|t| positions.contains(&t.name))
        .cloned()
        .collect();
    out_plan.tests = chosen
        .iter()
        .enumerate()
        .map(|(k, &c)| TestSpec {
            name: format!("p{}", k + 1),
            ..candidates[c].clone()
        })
        .collect();
    out_plan.name = format!("{}-designed-{n}", plan.name);
    out_plan.description = format!(
        "{n} tests designed for {} by the {} index from {} candidates of the {} jig",
        scheme.label(),
        match criterion {
            Criterion::D => "D-optimal (log det)",
            Criterion::E => "E-optimal (smallest singular value)",
            Criterion::Cond => "inverse condition number",
        },
        candidates.len(),
        plan.name
    );
    Ok(Design {
        scheme,
        criterion,
        sigma_um: sigma_um(&final_info, &d, &u),
        reference_sigma_um: sigma_um(&reference, &d, &u),
        criterion_final: current,
        criterion_reference,
        rank,
        reference_rank,
        criterion_by_tests,
        chosen,
        candidates,
        plan: out_plan,
    })
}

/// The first candidate whose index is within rounding (1e-9 relative) of the best. The
/// machine's symmetry makes ties (mirror images of one test), and which of two tied values
/// rounds higher would otherwise decide between them.
fn first_best(scores: impl Iterator<Item = (usize, f64)>) -> Option<(usize, f64)> {
    let scores: Vec<(usize, f64)> = scores.filter(|(_, v)| !v.is_nan()).collect();
    let top = scores
        .iter()
        .map(|&(_, v)| v)
        .fold(f64::NEG_INFINITY, f64::max);
    let slack = 1e-9 * top.abs().max(1.0);
    scores.into_iter().find(|&(_, v)| v >= top - slack)
}

/// The designed plan as the TOML file that `reproduce`, `calibrate` and the app read, headed by
/// how it was made; checked to read back as the plan.
pub fn design_toml(d: &Design) -> Result<String, String> {
    let text = toml::to_string(&d.plan).map_err(|e| e.to_string())?;
    let back = TestPlan::from_toml_str(std::path::Path::new("designed plan"), &text)
        .map_err(|e| e.to_string())?;
    if back != d.plan {
        return Err("the designed plan does not read back as written".into());
    }
    Ok(format!(
        "# {}\n# written by hexacal {} (`hexacal plan design`); the evaluation keeps the starting \
         plan's positions as jig-only tests.\n{text}",
        d.plan.description,
        env!("CARGO_PKG_VERSION")
    ))
}

#[cfg(test)]
mod tests {
    use super::first_best;

    #[test]
    fn ties_within_rounding_go_to_the_first_candidate() {
        // Mirror images: equal but for the last bits.
        let tied = [(3, -140.0), (5, -139.0), (8, -139.0 + 1e-12), (9, -150.0)];
        assert_eq!(first_best(tied.into_iter()).map(|(k, _)| k), Some(5));
        // A real difference still wins.
        let better = [(3, -140.0), (5, -139.0), (8, -138.9)];
        assert_eq!(first_best(better.into_iter()).map(|(k, _)| k), Some(8));
        // NaN scores are passed over; nothing to choose from gives nothing.
        let with_nan = [(1, f64::NAN), (2, 0.5)];
        assert_eq!(first_best(with_nan.into_iter()).map(|(k, _)| k), Some(2));
        assert_eq!(first_best(std::iter::empty()), None);
    }
}
