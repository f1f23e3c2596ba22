//! Monte Carlo of the schemes: many random truths (the scenario's `[truth.random]` σ), each
//! with its own set-up, jig and noise draws, every one run through all four schemes as the
//! built-in study is; the distribution of each Table III figure and of Proposed against the
//! conventional schemes. Each run depends on its own seed only, so the result is the same for a
//! seed whatever the number of threads.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use super::{Study, StudyError, StudyOptions};
use crate::calibration::{ErrorCheck, Weighting};
use crate::measurement::rng::Rng;
use crate::measurement::scenario::streams;
use crate::measurement::{Scenario, Scheme, TestPlan};
use crate::model::{KinematicParams, Machine, PlatformErrors, STRUTS};

/// The most runs one Monte Carlo takes.
pub const MAX_RUNS: usize = 100_000;

/// One scheme's figures in one run, µm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SchemeFigures {
    /// The scheme.
    pub scheme: Scheme,
    /// Table III (a): mean centre deviation (first position left out).
    pub mean_center_deviation_um: f64,
    /// Table III (a): largest centre deviation.
    pub max_center_deviation_um: f64,
    /// Table III (b): mean radial error.
    pub mean_radial_um: f64,
    /// Table III (c): mean circularity.
    pub mean_circularity_um: f64,
    /// Fig. 7(a).
    pub flatness_um: f64,
    /// Fig. 7(b).
    pub parallelity_um: f64,
    /// The identification's error against the run's truth in its stated σ (`None` for the
    /// uncalibrated machine).
    pub error_check: Option<ErrorCheck>,
    /// The true machine's tip error at the plan's test centres with this model in the
    /// controller, work offset zeroed per tool, in its stated σ (`None` for the uncalibrated
    /// machine).
    pub tip_check: Option<ErrorCheck>,
}

/// One run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Run {
    /// Its seed (truth, set-up, jig and noise draws).
    pub seed: u64,
    /// Per scheme, in `Scheme::ALL` order.
    pub schemes: Vec<SchemeFigures>,
}

/// A figure's distribution over the runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Distribution {
    /// What it is: `proposed.mean_center_deviation_um`, `proposed/conv-a.mean_circularity`, …
    pub figure: String,
    /// Median.
    pub median: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 25th percentile.
    pub p25: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// The result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MonteCarlo {
    /// Base seed.
    pub seed: u64,
    /// The σ the truths were drawn with, µm: ΔL, ΔQ, ΔP.
    pub sigma_um: [f64; 3],
    /// Every run.
    pub runs: Vec<Run>,
    /// Every figure's distribution.
    pub distributions: Vec<Distribution>,
    /// Per calibrated scheme: how the stated σ of the parameters held against the truths.
    pub coverage: Vec<Coverage>,
    /// Per calibrated scheme: how the stated σ of the tool tip's error at the plan's test
    /// centres (work offset zeroed per tool) held against where the true machine put it.
    pub tip_coverage: Vec<Coverage>,
}

/// How a scheme's stated σ held over the runs: how often each observable combination's 95 %
/// interval held the truth (honest σ: about 95 %), and the error's χ² per degree of freedom
/// (honest σ: about 1).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coverage {
    /// The scheme.
    pub scheme: Scheme,
    /// Runs with an error check.
    pub runs: usize,
    /// Observable combinations per run.
    pub dof: usize,
    /// The fraction of all combinations of all runs whose 95 % interval held the truth.
    pub covered_95: f64,
    /// The mean of χ²/dof over the runs.
    pub mean_chi2_per_dof: f64,
    /// The median of χ² over the runs.
    pub median_chi2: f64,
}

impl MonteCarlo {
    /// The distribution of `figure`, if there is one.
    pub fn distribution(&self, figure: &str) -> Option<&Distribution> {
        self.distributions.iter().find(|d| d.figure == figure)
    }
}

/// Why a Monte Carlo cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MonteCarloError {
    /// No σ to draw truths from.
    #[error(
        "the scenario `{0}` has no [truth.random] σ to draw truths from: give dL_sigma_um, dQ_sigma_um (and dP_sigma_um) in µm"
    )]
    NoRandomSection(String),
    /// The run count.
    #[error("the number of runs: expected 1 to {MAX_RUNS}, found {0}")]
    Runs(usize),
    /// A run failed.
    #[error("run {run} (seed {seed}): {reason}")]
    Run {
        /// Its index.
        run: usize,
        /// Its seed.
        seed: u64,
        /// Why.
        reason: StudyError,
    },
}

/// The scenario of run `k`: the base scenario with its seed and a truth drawn from its σ.
pub fn run_scenario(base: &Scenario, seed: u64) -> Scenario {
    let s = base.random_sigma_um;
    let mut truth = KinematicParams::zero();
    let mut rng = Rng::new(seed, streams::DL);
    for l in &mut truth.dl_mm {
        *l = rng.normal() * s.dl * 1e-3;
    }
    let mut rng = Rng::new(seed, streams::DQ);
    for q in &mut truth.dq_mm {
        *q = rng.normal3(s.dq * 1e-3);
    }
    let mut rng = Rng::new(seed, streams::DP);
    let dp_mm: [[f64; 3]; STRUTS] = std::array::from_fn(|_| rng.normal3(s.dp * 1e-3));
    Scenario {
        name: format!("{} #{seed}", base.name),
        seed,
        truth,
        platform_errors: PlatformErrors { dp_mm },
        ..base.clone()
    }
}

/// The seed of run `k` of a Monte Carlo seeded `seed`.
pub fn run_seed(seed: u64, k: usize) -> u64 {
    seed.wrapping_add(k as u64)
}

/// Runs `runs` random truths through every scheme, on all cores; `progress` is told each
/// finished run.
pub fn monte_carlo(
    machine: &Machine,
    plan: &TestPlan,
    base: &Scenario,
    runs: usize,
    seed: u64,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<MonteCarlo, MonteCarloError> {
    monte_carlo_weighted(
        machine,
        plan,
        base,
        runs,
        seed,
        Weighting::default(),
        progress,
    )
}

/// [`monte_carlo`] with the identifications weighing their samples by `weighting`: the same
/// truths, set-ups and noise draws either way, so two runs compare the estimates alone.
pub fn monte_carlo_weighted(
    machine: &Machine,
    plan: &TestPlan,
    base: &Scenario,
    runs: usize,
    seed: u64,
    weighting: Weighting,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<MonteCarlo, MonteCarloError> {
    if !(1..=MAX_RUNS).contains(&runs) {
        return Err(MonteCarloError::Runs(runs));
    }
    let s = base.random_sigma_um;
    if s.dl <= 0.0 && s.dq <= 0.0 {
        return Err(MonteCarloError::NoRandomSection(base.name.clone()));
    }
    let mut options = StudyOptions::standard(plan);
    options.solver.record_traces = false;
    options.solver.weighting = weighting;
    let done = AtomicUsize::new(0);
    let one = |k: usize, first: Option<&Study>| -> Result<(Run, Study), MonteCarloError> {
        let seed = run_seed(seed, k);
        let scenario = run_scenario(base, seed);
        let study = Study::run_after(
            machine.clone(),
            plan.clone(),
            scenario,
            &options,
            &|_| {},
            first,
        )
        .map_err(|reason| MonteCarloError::Run {
            run: k,
            seed,
            reason,
        })?;
        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
        let run = Run {
            seed,
            schemes: study
                .results
                .iter()
                .map(|r| figures_of(r, &study))
                .collect(),
        };
        Ok((run, study))
    };
    // Every run measures the same traces: the first one's preparation serves the others.
    let (first_run, first) = one(0, None)?;
    let rest: Result<Vec<Run>, MonteCarloError> = (1..runs)
        .into_par_iter()
        .map(|k| one(k, Some(&first)).map(|(run, _)| run))
        .collect();
    let runs: Vec<Run> = std::iter::once(first_run).chain(rest?).collect();
    let distributions = distributions(&runs);
    let coverage_of_parameters = coverage(&runs, |f| f.error_check.as_ref());
    let coverage_of_tip = coverage(&runs, |f| f.tip_check.as_ref());
    Ok(MonteCarlo {
        seed,
        sigma_um: [s.dl, s.dq, s.dp],
        runs,
        distributions,
        coverage: coverage_of_parameters,
        tip_coverage: coverage_of_tip,
    })
}

/// [`monte_carlo`] on `study`'s machine, plan and scenario.
pub fn monte_carlo_of_study(
    study: &Study,
    runs: usize,
    seed: u64,
) -> Result<MonteCarlo, MonteCarloError> {
    monte_carlo(
        &study.machine,
        &study.plan,
        &study.scenario,
        runs,
        seed,
        &|_| {},
    )
}

fn figures_of(r: &super::SchemeResult, study: &Study) -> SchemeFigures {
    let e = &r.evaluation;
    SchemeFigures {
        scheme: r.scheme,
        mean_center_deviation_um: e.mean_center_deviation_um(),
        max_center_deviation_um: e
            .positions
            .iter()
            .map(|p| p.center_deviation_um)
            .fold(0.0, f64::max),
        mean_radial_um: e.mean_radial_um(),
        mean_circularity_um: e.mean_circularity_um(),
        flatness_um: e.flatness.flatness_um,
        parallelity_um: e.parallelity.parallelity_um,
        error_check: r
            .identification
            .as_ref()
            .and_then(|id| id.error_check(&study.scenario.truth)),
        tip_check: r.identification.as_ref().and_then(|id| {
            id.tip_error_check(
                &study.machine,
                &study.plan.resolved_tests(),
                &study.scenario.truth,
                &study.scenario.platform_errors,
            )
        }),
    }
}

/// Each calibrated scheme's [`Coverage`] over `runs` of the check `check` gets.
fn coverage(runs: &[Run], check: fn(&SchemeFigures) -> Option<&ErrorCheck>) -> Vec<Coverage> {
    Scheme::CALIBRATED
        .into_iter()
        .filter_map(|scheme| {
            let checks: Vec<&ErrorCheck> = runs
                .iter()
                .filter_map(|r| r.schemes.iter().find(|f| f.scheme == scheme))
                .filter_map(check)
                .collect();
            let first = checks.first()?;
            let combinations: usize = checks.iter().map(|c| c.dof()).sum();
            let covered: usize = checks.iter().map(|c| c.covered_95()).sum();
            let chi2 = distribution(String::new(), checks.iter().map(|c| c.chi2).collect())?;
            Some(Coverage {
                scheme,
                runs: checks.len(),
                dof: first.dof(),
                covered_95: covered as f64 / combinations.max(1) as f64,
                mean_chi2_per_dof: checks
                    .iter()
                    .map(|c| c.chi2 / c.dof().max(1) as f64)
                    .sum::<f64>()
                    / checks.len() as f64,
                median_chi2: chi2.median,
            })
        })
        .collect()
}

/// A figure read from one scheme's figures.
pub type Figure = fn(&SchemeFigures) -> f64;

/// The figures of a scheme by name, for the tables.
pub const FIGURES: [(&str, Figure); 6] = [
    ("mean_center_deviation_um", |f| f.mean_center_deviation_um),
    ("max_center_deviation_um", |f| f.max_center_deviation_um),
    ("mean_radial_um", |f| f.mean_radial_um),
    ("mean_circularity_um", |f| f.mean_circularity_um),
    ("flatness_um", |f| f.flatness_um),
    ("parallelity_um", |f| f.parallelity_um),
];

fn distributions(runs: &[Run]) -> Vec<Distribution> {
    let mut out = Vec::new();
    let of = |scheme: Scheme, run: &Run| run.schemes.iter().find(|f| f.scheme == scheme).cloned();
    for scheme in Scheme::ALL {
        for (name, get) in FIGURES {
            let v: Vec<f64> = runs
                .iter()
                .filter_map(|r| of(scheme, r))
                .map(|f| get(&f))
                .collect();
            out.extend(distribution(format!("{}.{name}", scheme.key()), v));
        }
    }
    // Proposed against each conventional scheme, run by run (not the mean radial error, which
    // is near zero for every identification: its ratio would be noise).
    for other in [Scheme::ConvA, Scheme::ConvB] {
        for (name, get) in FIGURES.into_iter().filter(|(n, _)| *n != "mean_radial_um") {
            let v: Vec<f64> = runs
                .iter()
                .filter_map(|r| {
                    let p = get(&of(Scheme::Proposed, r)?);
                    let o = get(&of(other, r)?);
                    (o != 0.0).then(|| p / o)
                })
                .collect();
            let name = name.trim_end_matches("_um");
            out.extend(distribution(format!("proposed/{}.{name}", other.key()), v));
        }
    }
    out
}

/// Median, 5–95 % and range of `v` (linear interpolation between order statistics).
fn distribution(figure: String, mut v: Vec<f64>) -> Option<Distribution> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let x = p * (v.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x - x.floor());
        let hi = v[(i + 1).min(v.len() - 1)];
        v[i] + (hi - v[i]) * f
    };
    Some(Distribution {
        figure,
        median: q(0.5),
        p5: q(0.05),
        p25: q(0.25),
        p75: q(0.75),
        p95: q(0.95),
        min: v[0],
        max: v[v.len() - 1],
    })
}

#[cfg(test)]
mod tests {
    use super::distribution;

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let d = distribution("x".into(), (1..=101).map(f64::from).collect()).expect("values");
        assert_eq!(
            (d.median, d.p5, d.p95, d.min, d.max),
            (51.0, 6.0, 96.0, 1.0, 101.0)
        );
        let d = distribution("y".into(), vec![2.0, 1.0]).expect("values");
        assert_eq!(d.median, 1.5);
        assert!(distribution("z".into(), vec![f64::NAN]).is_none());
    }
}
