//! Generalised least squares against ordinary on hidden truths: random truths, set-ups and
//! noise drawn from the built-in scenario, each identified both ways from the same traces; the
//! weighted estimate is kept because it is the nearer one.

mod common;

use hexacal::calibration::{ErrorSources, Problem, SolverOptions, Weighting, identify};
use hexacal::measurement::scenario::streams;
use hexacal::measurement::{Scenario, Scheme, TestPlan, simulate};
use hexacal::model::{KinematicParams, Machine};
use hexacal::study::montecarlo::run_scenario;

/// The error's 2-norm in the observable subspace, µm.
fn observable_error_um(id: &hexacal::calibration::Identification, truth: &KinematicParams) -> f64 {
    let d = id.params.to_vector() - truth.to_vector();
    id.observability
        .basis
        .iter()
        .map(|v| v.dot(&d).powi(2))
        .sum::<f64>()
        .sqrt()
        * 1e3
}

/// Over 40 random truths per scheme, the generalised estimate's RMS error in the observable
/// subspace is below the ordinary one's (a fifth of it for Proposed and Conv-B, whose set-up
/// errors dominate; four fifths for Conv-A, whose centre compensation removes most of its own),
/// and it is the nearer in most runs; both state a σ whose χ² fits their own error, and expect
/// the residual they leave.
#[test]
fn the_weighted_estimate_is_nearer_the_truth_than_the_ordinary_one() {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let base = Scenario::builtin();
    let sampling = hexacal::measurement::SamplingOptions {
        samples_per_circle: 90,
        directions: plan.directions.clone(),
    };
    for scheme in Scheme::CALIBRATED {
        let (mut ols2, mut gls2, mut nearer, mut chi2) = (0.0, 0.0, 0usize, [0.0; 2]);
        let mut residual_chi2 = [0.0; 2];
        let runs = 40;
        let mut dof = 0usize;
        for seed in 0..runs {
            let scenario = run_scenario(&base, 1000 + seed);
            let set = simulate(
                &machine,
                &plan,
                &plan.resolved_tests(),
                &scenario,
                scheme,
                &KinematicParams::zero(),
                &sampling,
                streams::MEASURE,
            )
            .expect("simulate");
            let problem = Problem::new(&machine, &set).expect("problem");
            let mut options = SolverOptions {
                sources: ErrorSources::of(&plan, &machine),
                record_traces: false,
                ..SolverOptions::default()
            };
            let gls = identify(&problem, &machine, &options).expect("generalised");
            options.weighting = Weighting::Ordinary;
            let ols = identify(&problem, &machine, &options).expect("ordinary");
            let (eo, eg) = (
                observable_error_um(&ols, &scenario.truth),
                observable_error_um(&gls, &scenario.truth),
            );
            ols2 += eo * eo;
            gls2 += eg * eg;
            nearer += usize::from(eg < eo);
            for (c, id) in residual_chi2.iter_mut().zip([&ols, &gls]) {
                *c += id.uncertainty.chi2_per_dof / runs as f64;
            }
            for (c, id) in chi2.iter_mut().zip([&ols, &gls]) {
                let check = id.error_check(&scenario.truth).expect("check");
                *c += check.chi2;
                dof = check.dof();
            }
            assert!(gls.history.last().is_some_and(|h| h.weighted));
        }
        let n = runs as f64;
        let (ols, gls) = ((ols2 / n).sqrt(), (gls2 / n).sqrt());
        let mean_chi2 = chi2.map(|c| c / n / dof as f64);
        println!(
            "{scheme:?}: RMS observable error ordinary {ols:.1} µm, generalised {gls:.1} µm, nearer in {nearer} of {runs}; mean χ²/dof {:.2} / {:.2}",
            mean_chi2[0], mean_chi2[1]
        );
        assert!(gls < 0.85 * ols, "{scheme:?}: {gls} µm against {ols} µm");
        assert!(nearer * 2 > runs as usize, "{scheme:?}: {nearer}");
        for c in mean_chi2 {
            assert!((0.7..1.4).contains(&c), "{scheme:?}: χ²/dof {c}");
        }
        // The residual each leaves is what its budget expects: one measurement's χ²/dof
        // scatters (its few hundred set-up draws dominate it), their mean does not.
        println!("{scheme:?}: mean residual χ²/dof {residual_chi2:.2?}");
        for c in residual_chi2 {
            assert!((0.85..1.15).contains(&c), "{scheme:?}: residual χ²/dof {c}");
        }
    }
}

/// The weighted step is taken on the linear model where the problem kept its rows: the
/// prediction it records is a solved pass's at the identified parameters to a nanometre.
#[test]
fn the_weighted_steps_prediction_is_a_solved_passs() {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let set = common::builtin_traces(Scheme::Proposed);
    let problem = Problem::new(&machine, &set).expect("problem");
    let options = SolverOptions {
        sources: ErrorSources::of(&plan, &machine),
        ..SolverOptions::default()
    };
    let id = identify(&problem, &machine, &options).expect("identify");
    let last = id.history.last().expect("a state");
    assert!(last.weighted && last.step_um > 10.0, "{}", last.step_um);
    let recorded = last.traces.as_ref().expect("recorded");
    let solved = problem
        .evaluate(&id.params.to_vector(), None, true)
        .expect("pass")
        .fits
        .expect("fits");
    let mut worst = 0.0f64;
    for (a, b) in recorded.iter().zip(&solved) {
        assert_eq!((&a.test, a.direction), (&b.test, b.direction));
        for (p, q) in a.predicted_um.iter().zip(&b.predicted_um) {
            worst = worst.max(f64::from((p - q).abs()));
        }
    }
    println!(
        "weighted step {:.1} µm: recorded against solved {worst:.2e} µm",
        last.step_um
    );
    assert!(worst < 2e-3, "{worst} µm");
}
