//! The analytic sensitivity ∂R/∂K (implicit differentiation of the forward kinematics) against
//! central finite differences of the full nonlinear prediction, for every measurement scheme.

mod common;

use hexacal::calibration::Problem;
use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::Machine;
use hexacal::model::params::{PARAM_COUNT, ParamVector, param_name};

fn check_scheme(scheme: Scheme) {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let scenario = Scenario::builtin();
    let set = common::measure_plan(&machine, &scenario, scheme, 24, plan.directions.clone());
    let problem = Problem::new(&machine, &set).expect("problem");
    // Linearise away from zero, at the true errors, so no term vanishes by symmetry.
    let k0 = scenario.truth.to_vector();
    let analytic = problem.predict(&k0).expect("predict");
    let h = 1e-4; // mm
    let mut worst = 0.0f64;
    for j in 0..PARAM_COUNT {
        let mut e = ParamVector::zeros();
        e[j] = h;
        let plus = problem.predict(&(k0 + e)).expect("plus");
        let minus = problem.predict(&(k0 - e)).expect("minus");
        for (t, ((_, rows), ((p, _), (m, _)))) in
            analytic.iter().zip(plus.iter().zip(&minus)).enumerate()
        {
            for s in 0..rows.len() {
                let fd = (p[s] - m[s]) / (2.0 * h);
                let err = (fd - rows[s][j]).abs();
                worst = worst.max(err);
                assert!(
                    err < 1e-7,
                    "{scheme} trace {t} sample {s} {}: analytic {} vs FD {fd}",
                    param_name(j),
                    rows[s][j]
                );
            }
        }
    }
    assert!(worst > 0.0);
}

#[test]
fn proposed_sensitivity_matches_finite_differences() {
    check_scheme(Scheme::Proposed);
}

#[test]
fn conv_b_sensitivity_matches_finite_differences() {
    check_scheme(Scheme::ConvB);
}

#[test]
fn conv_a_sensitivity_matches_finite_differences() {
    check_scheme(Scheme::ConvA);
}
