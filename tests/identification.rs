//! Identification recovers injected errors: noise-free simulation with no unmodelled error, on
//! machines and truths other than the shipped ones, to better than 1 nm in the observable
//! subspace; the blind directions are found and named from the SVD.

mod common;

use hexacal::calibration::{CalibrationError, Problem, SolverOptions, identify};
use hexacal::measurement::ballbar::angle_deg_normalised;
use hexacal::measurement::{
    Direction, SamplingOptions, Scenario, Scheme, TestPlan, TraceSet, simulate,
};
use hexacal::model::params::ParamSet;
use hexacal::model::{KinematicParams, Machine, StrutModel};
use nalgebra::Vector3;

fn run(
    machine: &Machine,
    truth: KinematicParams,
    scheme: Scheme,
    options: &SolverOptions,
) -> hexacal::calibration::Identification {
    let plan = TestPlan::builtin();
    let scenario = Scenario::noise_free("test", truth);
    let set = common::measure_plan(machine, &scenario, scheme, 90, plan.directions.clone());
    let problem = Problem::new(machine, &set).expect("problem");
    identify(&problem, machine, options).expect("identify")
}

/// The truth with its blind components removed. A blind direction is blind at the nominal
/// model only: a common Z shift `s` of the base tilts every bar by `s` plus the Z error `δz(θ)`
/// the other parameters cause, which lengthens it by `(s + δz)²/2R̂`; the cross term `s·δz/R̂`
/// (tens of nm for s, δz ≈ 0.1 mm) is absorbed by the observable parameters.
fn observable_part(machine: &Machine, truth: KinematicParams, scheme: Scheme) -> KinematicParams {
    let probe = run(machine, truth, scheme, &SolverOptions::default());
    let t = truth.to_vector();
    let mut p = t * 0.0;
    for v in &probe.observability.basis {
        p += v * v.dot(&t);
    }
    KinematicParams::from_vector(&p)
}

#[test]
fn proposed_recovers_injected_errors_on_other_machines_to_a_nanometre() {
    for variant in 0..4 {
        let machine = common::other_machine(variant + 10);
        let truth = observable_part(
            &machine,
            common::random_truth(variant, 50.0, 100.0),
            Scheme::Proposed,
        );
        let id = run(&machine, truth, Scheme::Proposed, &SolverOptions::default());
        assert_eq!(id.observability.rank, 23, "variant {variant}");
        assert_eq!(id.observability.blind_directions.len(), 1);
        assert!(
            id.observability.blind_directions[0]
                .name
                .starts_with("common Z shift of all six base joints")
        );
        assert!(id.converged, "variant {variant} did not converge");
        let err_nm = id.observable_error_mm(&truth) * 1e6;
        assert!(
            err_nm < 1.0,
            "variant {variant}: observable error {err_nm} nm"
        );
        // The blind direction is held at the prior: the common Z shift of the result is zero.
        let z_mean: f64 = id.params.dq_mm.iter().map(|q| q[2]).sum::<f64>() / 6.0;
        assert!(z_mean.abs() < 1e-9, "common Z {z_mean}");
        assert!(
            id.history.last().is_some_and(|h| h.rms_um < 1e-6),
            "fit does not reach zero"
        );
    }
}

#[test]
fn conventional_schemes_have_six_blind_rigid_base_motions() {
    let machine = common::other_machine(21);
    for scheme in [Scheme::ConvA, Scheme::ConvB] {
        let truth = observable_part(&machine, common::random_truth(3, 50.0, 100.0), scheme);
        let id = run(&machine, truth, scheme, &SolverOptions::default());
        assert_eq!(id.observability.rank, 18, "{scheme}");
        let names: Vec<&str> = id
            .observability
            .blind_directions
            .iter()
            .map(|b| b.name.as_str())
            .collect();
        assert_eq!(names.len(), 6, "{scheme}: {names:?}");
        for axis in ["X", "Y", "Z"] {
            assert!(
                names
                    .iter()
                    .any(|n| n.starts_with(&format!("common {axis} shift"))),
                "{scheme}: {names:?}"
            );
            assert!(
                names
                    .iter()
                    .any(|n| n.starts_with(&format!("rigid rotation of the base about {axis}"))),
                "{scheme}: {names:?}"
            );
        }
        let err_nm = id.observable_error_mm(&truth) * 1e6;
        assert!(err_nm < 1.0, "{scheme}: observable error {err_nm} nm");
    }
}

#[test]
fn levenberg_marquardt_reaches_the_same_solution() {
    let machine = common::other_machine(30);
    let truth = common::random_truth(8, 50.0, 100.0);
    let gn = run(&machine, truth, Scheme::Proposed, &SolverOptions::default());
    let lm = run(
        &machine,
        truth,
        Scheme::Proposed,
        &SolverOptions {
            damping: 1e-3,
            ..SolverOptions::default()
        },
    );
    assert!(lm.converged);
    let d = (gn.params.to_vector() - lm.params.to_vector()).amax();
    assert!(d < 1e-9, "GN and LM differ by {d} mm");
}

#[test]
fn fixed_parameters_stay_at_the_prior() {
    let machine = Machine::builtin();
    let truth = common::random_truth(4, 50.0, 100.0);
    let free = ParamSet::parse("all,-dQ*.z").expect("parse");
    let id = run(
        &machine,
        truth,
        Scheme::Proposed,
        &SolverOptions {
            free,
            ..SolverOptions::default()
        },
    );
    assert_eq!(id.observability.free, 18);
    assert!(id.params.dq_mm.iter().all(|q| q[2] == 0.0));
    assert_eq!(id.uncertainty.std_um[8], 0.0);
}

#[test]
fn every_iteration_is_recorded_with_its_prediction() {
    let machine = Machine::builtin();
    let truth = common::random_truth(5, 50.0, 100.0);
    let id = run(&machine, truth, Scheme::Proposed, &SolverOptions::default());
    assert!(id.history.len() >= 3);
    assert_eq!(id.history[0].params, KinematicParams::zero());
    for w in id.history.windows(2) {
        assert!(
            w[1].rms_um <= w[0].rms_um + 1e-9,
            "RMS grew: {} → {}",
            w[0].rms_um,
            w[1].rms_um
        );
    }
    let first = id.history[0].traces.as_ref().expect("recorded");
    assert_eq!(first.len(), 30);
    assert_eq!(first[0].predicted_um.len(), 90);
    // At the prior the model predicts a perfect circle (the controller's own model).
    assert!(first[0].predicted_um.iter().all(|p| p.abs() < 1e-6));
}

#[test]
fn a_plan_too_small_to_identify_is_refused() {
    let machine = Machine::builtin();
    let mut plan = TestPlan::builtin();
    plan.tests.truncate(1);
    let scenario = Scenario::noise_free("test", common::random_truth(1, 50.0, 100.0));
    let sampling = SamplingOptions {
        samples_per_circle: 8,
        directions: vec![hexacal::measurement::Direction::Ccw],
    };
    let set = simulate(
        &machine,
        &plan,
        &plan.resolved_tests(),
        &scenario,
        Scheme::Proposed,
        &KinematicParams::zero(),
        &sampling,
        1,
    )
    .expect("simulate");
    let problem = Problem::new(&machine, &set).expect("problem");
    let err = identify(&problem, &machine, &SolverOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            CalibrationError::TooFewSamples {
                samples: 8,
                free: 24
            }
        ),
        "{err}"
    );
    let none = SolverOptions {
        free: ParamSet::parse("none").expect("none"),
        ..SolverOptions::default()
    };
    assert!(matches!(
        identify(&problem, &machine, &none),
        Err(CalibrationError::NoFreeParameters)
    ));
}

#[test]
fn a_held_blind_shift_leaves_only_its_cross_term() {
    // With no other error, a common Z shift only lengthens every bar by s²/2R̂ (≈ 5 nm at
    // s = 40 µm); with other errors the cross term s·δz/R̂ dominates, so the error it leaves
    // in the observable parameters grows linearly in s: halving s halves it.
    let machine = common::other_machine(40);
    let base = observable_part(
        &machine,
        common::random_truth(9, 50.0, 100.0),
        Scheme::Proposed,
    );
    let with_shift = |s_mm: f64| {
        let mut t = base;
        for q in &mut t.dq_mm {
            q[2] += s_mm;
        }
        run(&machine, t, Scheme::Proposed, &SolverOptions::default()).observable_error_mm(&base)
    };
    let e1 = with_shift(0.08);
    let e2 = with_shift(0.04);
    assert!(
        e1 > 1e-6,
        "an 80 µm common Z shift should leave a trace, got {e1} mm"
    );
    let ratio = e1 / e2;
    assert!(
        (1.7..2.3).contains(&ratio),
        "error ratio {ratio}, expected ≈ 2 (cross term)"
    );
}

/// The traces of one direction only.
fn one_direction(set: &hexacal::measurement::TraceSet, direction: Direction) -> TraceSet {
    let mut out = set.clone();
    out.traces.retain(|t| t.direction == direction);
    out
}

#[test]
fn both_directions_share_their_poses_and_sum_their_normal_equations() {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let scenario = Scenario::builtin();
    let k = common::random_truth(7, 30.0, 60.0).to_vector();
    for scheme in [Scheme::ConvA, Scheme::ConvB, Scheme::Proposed] {
        let set = common::measure_plan(&machine, &scenario, scheme, 90, plan.directions.clone());
        let both = Problem::new(&machine, &set).expect("problem");
        assert_eq!(both.traces().len(), 2 * plan.tests.len());
        assert_eq!(both.solved_trace_count(), plan.tests.len(), "{scheme}");
        let whole = both.evaluate(&k, None, true).expect("both");
        let mut sum = None::<hexacal::calibration::problem::Evaluation>;
        for direction in [Direction::Ccw, Direction::Cw] {
            let alone = Problem::new(&machine, &one_direction(&set, direction)).expect("one");
            assert_eq!(alone.solved_trace_count(), plan.tests.len());
            let e = alone.evaluate(&k, None, false).expect("one direction");
            sum = Some(match sum {
                None => e,
                Some(mut s) => {
                    s.normal += e.normal;
                    s.gradient += e.gradient;
                    s.residual_sq += e.residual_sq;
                    s.residual_max = s.residual_max.max(e.residual_max);
                    s
                }
            });
        }
        let sum = sum.expect("two directions");
        let scale = sum.normal.amax();
        assert!(
            (whole.normal - sum.normal).amax() <= 1e-9 * scale,
            "{scheme}"
        );
        assert!(
            (whole.gradient - sum.gradient).amax() <= 1e-9 * sum.gradient.amax(),
            "{scheme}"
        );
        assert!((whole.residual_sq - sum.residual_sq).abs() <= 1e-9 * sum.residual_sq);
        assert!((whole.residual_max - sum.residual_max).abs() <= 1e-12);
        // Each trace's own prediction, in the order of the set.
        let fits = whole.fits.expect("fits");
        for (fit, trace) in fits.iter().zip(&set.traces) {
            assert_eq!((&fit.test, fit.direction), (&trace.test, trace.direction));
        }
    }
}

#[test]
fn a_cw_trace_reads_the_machine_solved_at_its_own_angles() {
    // The CW trace reuses the poses solved along the CCW circle; check it against the real
    // machine solved afresh at each CW command.
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let scenario = Scenario::noise_free("cw", common::random_truth(3, 50.0, 100.0));
    let tests = plan.resolved_tests();
    let set = common::measure_plan(
        &machine,
        &scenario,
        Scheme::Proposed,
        72,
        vec![Direction::Cw],
    );
    assert_eq!(set.traces.len(), tests.len());
    for (test, trace) in tests.iter().zip(&set.traces) {
        assert_eq!(trace.direction, Direction::Cw);
        let ctrl = StrutModel::new(&machine, test.tool_length_mm, &KinematicParams::zero());
        let real = StrutModel::real(
            &machine,
            test.tool_length_mm,
            &scenario.truth,
            &scenario.platform_errors,
        );
        for (k, (angle, dev)) in trace.angles_deg.iter().zip(&trace.deviation_um).enumerate() {
            let theta = -(k as f64) * std::f64::consts::TAU / 72.0;
            assert!((angle - angle_deg_normalised(theta)).abs() < 1e-9);
            let cmd = test.pose_at(plan.radius_mm, theta);
            let pose = real.realise(&ctrl.command(&cmd), &cmd).expect("solve").pose;
            let expected =
                ((pose.position - Vector3::from(test.center_mm)).norm() - plan.radius_mm) * 1e3;
            assert!(
                (dev - expected).abs() < 1e-6,
                "{} sample {k}: {dev} vs {expected}",
                test.name
            );
        }
    }
}

#[test]
fn a_small_step_predicted_on_the_linear_model_matches_a_solved_pass() {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    for scheme in [Scheme::ConvA, Scheme::Proposed] {
        let set = common::measure_plan(
            &machine,
            &Scenario::builtin(),
            scheme,
            90,
            plan.directions.clone(),
        );
        let problem = Problem::new(&machine, &set).expect("problem");
        let k = common::random_truth(5, 40.0, 80.0).to_vector();
        let here = problem.evaluate(&k, None, false).expect("evaluate");
        let direction = common::random_truth(6, 1.0, 1.0).to_vector();
        let direction = direction / direction.amax();
        // Largest difference of any sample's residual between the prediction and a solve.
        let gap = |size_mm: f64| {
            let dk = direction * size_mm;
            let predicted = problem.linear_step(&here, &dk, false).expect("rows kept");
            let solved = problem.evaluate(&(k + dk), None, false).expect("solve");
            let (p, s) = (predicted.linear.expect("p"), solved.linear.expect("s"));
            p.iter()
                .zip(&s)
                .flat_map(|(a, b)| a.residual_mm.iter().zip(&b.residual_mm))
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        };
        let small = gap(hexacal::calibration::solver::LINEAR_STEP_MM);
        let large = gap(0.1);
        assert!(
            small < 1e-10,
            "{scheme}: {small:e} mm at the largest linear step"
        );
        // The comparison sees the curvature where there is some.
        assert!(large > 1e-8, "{scheme}: {large:e} mm at a 0.1 mm step");
    }
}

/// The built-in study's identification (real set-up errors, ΔP, noise) states a σ its error
/// fits: the error's χ² in the observable subspace is within dof + 5√(2·dof), its budget names
/// every source and misses none, and the residual is what the budget explains (χ²/dof near 1,
/// no warning; one measurement's scatters by some ±50 %, its set-up's few hundred draws
/// dominating it: `tests/weighting.rs` checks the mean). The noise-only σ, as if every sample were independent, is far smaller.
#[test]
fn the_builtin_studys_sigma_fits_its_error_and_its_residual() {
    let study = common::builtin_study();
    for r in study.results.iter().filter(|r| r.identification.is_some()) {
        let id = r.identification.as_ref().expect("identified");
        let u = &id.uncertainty;
        assert!(u.missing.is_empty(), "{:?}: {:?}", r.scheme, u.missing);
        assert_eq!(u.budget.len(), 5, "{:?}", u.budget);
        assert!(
            (0.3..2.0).contains(&u.chi2_per_dof) && u.warning().is_none(),
            "{:?}: χ²/dof {}",
            r.scheme,
            u.chi2_per_dof
        );
        assert!(
            (u.noise_sigma_um - 0.3).abs() < 0.05,
            "{}",
            u.noise_sigma_um
        );
        let check = id
            .error_check(&study.scenario.truth)
            .expect("an error check");
        let dof = check.dof() as f64;
        assert!(
            check.chi2 <= dof + 5.0 * (2.0 * dof).sqrt(),
            "{:?}: χ² {:.1} for {dof} dof",
            r.scheme,
            check.chi2
        );
        for (s, n) in u.std_um.iter().zip(&u.noise_only_std_um) {
            assert!(*s >= *n);
        }
    }
}
