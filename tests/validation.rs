//! Leave-one-test-out validation: each test is predicted by the identification made without
//! it. Noise-free, with a truth the remaining tests still see whole, every prediction is exact;
//! with noise and unmodelled errors, a held-out test is predicted worse than the fit explains
//! the data it was fitted to, which is what the validation is there to show.

mod common;

use hexacal::calibration::{Identification, Problem, SolverOptions, identify, leave_one_test_out};
use hexacal::measurement::{Scenario, Scheme, TestPlan, TraceSet};
use hexacal::model::{KinematicParams, Machine};

/// The problem of `set` and its identification from every test.
fn identified(
    machine: &Machine,
    set: &TraceSet,
    options: &SolverOptions,
) -> (Problem, Identification) {
    let problem = Problem::new(machine, set).expect("problem");
    let id = identify(&problem, machine, options).expect("identify");
    (problem, id)
}

/// The validation from the full identification's downdated normal equations predicts each
/// held-out test as an identification from scratch on the other tests does (both schemes that
/// identify from the raw deviations and the centre-compensated one; noise and set-up errors as
/// the built-in scenario has them, so the held-out solutions move by micrometres), to the
/// nanometres that the step's second order leaves.
#[test]
fn downdated_validation_agrees_with_identifications_from_scratch() {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    for scheme in [Scheme::Proposed, Scheme::ConvA, Scheme::ConvB] {
        let set = common::measure_plan(
            &machine,
            &Scenario::builtin(),
            scheme,
            90,
            plan.directions.clone(),
        );
        let options = SolverOptions {
            record_traces: false,
            ..SolverOptions::default()
        };
        let (problem, id) = identified(&machine, &set, &options);
        let v = leave_one_test_out(&problem, &machine, &id, &options);
        assert_eq!(v.tests.len(), plan.tests.len(), "{scheme:?}");
        for t in &v.tests {
            assert!(t.failed.is_none(), "{scheme:?} {}: {:?}", t.test, t.failed);
            let (rank, rms, max) = common::held_out_from_scratch(&machine, &set, &options, &t.test);
            assert_eq!(t.rank, rank, "{scheme:?} {}", t.test);
            assert!(
                (t.rms_um - rms).abs() <= 1e-3 * (1.0 + rms),
                "{scheme:?} {}: RMS {} vs {rms} µm from scratch",
                t.test,
                t.rms_um
            );
            assert!(
                (t.max_um - max).abs() <= 2e-3 * (1.0 + max),
                "{scheme:?} {}: max {} vs {max} µm from scratch",
                t.test,
                t.max_um
            );
        }
    }
}

#[test]
fn noise_free_every_held_out_test_is_predicted_exactly() {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let mut truth = KinematicParams::zero();
    truth.dl_mm = [0.05, -0.03, 0.02, 0.04, -0.06, 0.01];
    truth.dq_mm[1] = [0.08, -0.02, 0.03];
    truth.dq_mm[4] = [-0.05, 0.07, -0.03];
    let scenario = Scenario::noise_free("validation", truth);
    let set = common::measure_plan(
        &machine,
        &scenario,
        Scheme::Proposed,
        90,
        plan.directions.clone(),
    );
    let options = SolverOptions::default();
    let (problem, id) = identified(&machine, &set, &options);
    let v = leave_one_test_out(&problem, &machine, &id, &options);
    assert_eq!(v.tests.len(), plan.tests.len());
    for t in &v.tests {
        assert!(t.failed.is_none(), "{}: {:?}", t.test, t.failed);
        assert_eq!(t.rank, 23, "{}", t.test);
        assert!(t.rms_um < 1e-3, "{}: {} µm", t.test, t.rms_um);
        assert!(t.samples > 0);
    }
}

#[test]
fn with_noise_held_out_tests_are_predicted_worse_than_the_fit() {
    let machine = Machine::builtin();
    let set = common::builtin_traces(Scheme::Proposed);
    let options = SolverOptions::default();
    let (problem, id) = identified(&machine, &set, &options);
    let v = leave_one_test_out(&problem, &machine, &id, &options);
    assert!(
        v.tests
            .iter()
            .all(|t| t.failed.is_none() && t.rms_um.is_finite())
    );
    // The residual σ of the full fit against the held-out RMS.
    assert!(
        v.rms_um > id.uncertainty.residual_sigma_um,
        "held out {} µm, fit {} µm",
        v.rms_um,
        id.uncertainty.residual_sigma_um
    );
}

/// What the parameters tab draws: with a truth that has a component along Proposed's blind
/// direction (a common Z shift of the base), the identification lands near the truth's
/// observable part, not near the raw truth; the table gives both.
#[test]
fn the_parameter_table_shows_the_observable_part_of_the_truth() {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let mut truth = KinematicParams::zero();
    truth.dl_mm = [0.05, -0.03, 0.02, 0.04, -0.06, 0.01];
    for q in &mut truth.dq_mm {
        q[2] += 0.1;
    }
    let scenario = Scenario::noise_free("blind", truth);
    let set = common::measure_plan(
        &machine,
        &scenario,
        Scheme::Proposed,
        90,
        plan.directions.clone(),
    );
    let id = identify(
        &Problem::new(&machine, &set).expect("problem"),
        &machine,
        &SolverOptions::default(),
    )
    .expect("id");
    let table = hexacal::report::parameter_table(&id, id.iterations(), Some(&truth));
    let mut far_from_raw = 0;
    for r in &table.rows {
        let (t, o) = (
            r.true_um.expect("true"),
            r.observable_true_um.expect("observable"),
        );
        assert!(
            (r.value_um - o).abs() < 10.0,
            "{}: {} vs observable {o}",
            r.name,
            r.value_um
        );
        if (r.value_um - t).abs() > 50.0 {
            far_from_raw += 1;
        }
    }
    // The six base Z's carry the shift the scheme cannot see.
    assert!(far_from_raw >= 6, "{far_from_raw}");
}
