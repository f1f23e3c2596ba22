//! Another measurement of the same traces starts from what the last identification prepared
//! (a what-if edit, a Monte Carlo run): the result is a fresh start's, bit for bit, and traces
//! that differ in anything but their deviations get a fresh start.

mod common;

use std::sync::Mutex;

use hexacal::calibration::{Problem, SolverOptions, identify, identify_reusing};
use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::{KinematicParams, Machine};
use hexacal::study::{Study, StudyOptions};

fn set_of(
    machine: &Machine,
    truth: KinematicParams,
    scheme: Scheme,
) -> hexacal::measurement::TraceSet {
    let plan = TestPlan::builtin();
    let scenario = Scenario::noise_free("reuse", truth);
    common::measure_plan(machine, &scenario, scheme, 90, plan.directions.clone())
}

#[test]
fn a_remeasured_problem_identifies_as_a_fresh_one_bit_for_bit() {
    let machine = common::other_machine(21);
    let options = SolverOptions::default();
    for scheme in [Scheme::ConvA, Scheme::ConvB, Scheme::Proposed] {
        let first = set_of(&machine, common::random_truth(1, 50.0, 100.0), scheme);
        let second = set_of(&machine, common::random_truth(2, 50.0, 100.0), scheme);
        let problem = Problem::new(&machine, &first).expect("problem");
        let (id_first, start) =
            identify_reusing(&problem, &machine, &options, None).expect("identify");
        let again = problem
            .remeasured(&machine, &second)
            .expect("the same traces measured again");
        assert!(start.serves(&again, &options), "{scheme:?}");
        let (reused, _) =
            identify_reusing(&again, &machine, &options, Some(&start)).expect("identify");
        let fresh = Problem::new(&machine, &second).expect("problem");
        let fresh = identify(&fresh, &machine, &options).expect("identify");
        assert_eq!(reused, fresh, "{scheme:?}");
        // The start carried nothing of the first measurement into the second.
        assert!(
            (reused.params.dl_mm[0] - id_first.params.dl_mm[0]).abs() > 1e-3,
            "{scheme:?}"
        );
        assert_ne!(reused.history[0].rms_um, id_first.history[0].rms_um);
    }
}

#[test]
fn traces_that_differ_in_more_than_their_deviations_start_afresh() {
    let machine = common::other_machine(22);
    let truth = common::random_truth(3, 50.0, 100.0);
    let set = set_of(&machine, truth, Scheme::Proposed);
    let problem = Problem::new(&machine, &set).expect("problem");
    let options = SolverOptions::default();
    let (_, start) = identify_reusing(&problem, &machine, &options, None).expect("identify");
    let mut moved_ball = set.clone();
    moved_ball.traces[4].fixed_ball_mm[1] += 0.01;
    let mut other_angles = set.clone();
    other_angles.traces[0].angles_deg[7] += 0.5;
    let mut controller = set.clone();
    controller.controller.dl_mm[2] = 0.002;
    let mut fewer = set.clone();
    fewer.traces.pop();
    for (what, changed) in [
        ("a fixed ball", &moved_ball),
        ("a sample angle", &other_angles),
        ("the controller", &controller),
        ("the traces", &fewer),
    ] {
        assert!(
            problem.remeasured(&machine, changed).is_none(),
            "{what} changed, and the problem was kept"
        );
    }
    assert!(
        problem
            .remeasured(&common::other_machine(23), &set)
            .is_none(),
        "another machine, and the problem was kept"
    );
    // Another preparation of the same data, or other options: not this start's.
    let prepared_again = Problem::new(&machine, &set).expect("problem");
    assert!(!start.serves(&prepared_again, &options));
    let mut other_prior = options.clone();
    other_prior.prior.dl_mm[0] = 0.001;
    assert!(!start.serves(&problem, &other_prior));
    let mut other_threshold = options.clone();
    other_threshold.rank_threshold = 1e-4;
    assert!(!start.serves(&problem, &other_threshold));
    // A start that does not serve is passed over: a fresh identification.
    let (from_other_prior, _) =
        identify_reusing(&problem, &machine, &other_prior, Some(&start)).expect("identify");
    assert_eq!(
        from_other_prior,
        identify(&problem, &machine, &other_prior).expect("identify")
    );
}

#[test]
fn a_study_after_a_what_if_edit_is_a_fresh_study_bit_for_bit() {
    let plan = TestPlan::builtin();
    let options = StudyOptions::standard(&plan);
    let before = common::builtin_study();
    let mut edited = Scenario::builtin();
    edited.truth.dl_mm[0] += 0.05;
    edited.ballbar.noise_sigma_um *= 1.5;
    let said = Mutex::new(Vec::new());
    let progress = |m: &str| said.lock().expect("lock").push(m.to_string());
    let after = Study::run_after(
        Machine::builtin(),
        plan.clone(),
        edited.clone(),
        &options,
        &progress,
        Some(before),
    )
    .expect("study");
    let fresh = Study::run(Machine::builtin(), plan, edited, &options, &|_| {}).expect("study");
    let json = |s: &Study| serde_json::to_string(s).expect("json");
    assert_eq!(json(&after), json(&fresh));
    assert_ne!(json(&after), json(before));
    let said = said.into_inner().expect("lock");
    assert_eq!(
        taken_over(&said).len(),
        3,
        "every calibration scheme takes over: {said:?}"
    );
}

/// The schemes' progress lines that say they took over from the previous study.
fn taken_over(said: &[String]) -> Vec<&str> {
    said.iter()
        .filter(|m| m.ends_with("(from the previous study's first pass)"))
        .filter_map(|m| m.split(':').next())
        .collect()
}

#[test]
fn another_seed_takes_over_and_another_machine_starts_afresh() {
    // A seed draws the noise and the set-up errors, which only the deviations carry.
    let plan = TestPlan::builtin();
    let options = StudyOptions::standard(&plan);
    let mut reseeded = Scenario::builtin();
    reseeded.seed += 1;
    let run_after = |machine: Machine, scenario: &Scenario| {
        let said = Mutex::new(Vec::new());
        let progress = |m: &str| said.lock().expect("lock").push(m.to_string());
        let study = Study::run_after(
            machine,
            plan.clone(),
            scenario.clone(),
            &options,
            &progress,
            Some(common::builtin_study()),
        )
        .expect("study");
        (study, said.into_inner().expect("lock"))
    };
    let (after, said) = run_after(Machine::builtin(), &reseeded);
    let fresh = Study::run(
        Machine::builtin(),
        plan.clone(),
        reseeded,
        &options,
        &|_| {},
    )
    .expect("study");
    let json = |s: &Study| serde_json::to_string(s).expect("json");
    assert_eq!(json(&after), json(&fresh));
    let mut schemes = taken_over(&said);
    schemes.sort_unstable();
    assert_eq!(schemes, ["Conv-A", "Conv-B", "Proposed"], "{said:?}");
    let (_, said) = run_after(common::other_machine(24), &Scenario::builtin());
    assert!(taken_over(&said).is_empty(), "{said:?}");
}

#[test]
fn a_study_after_another_checks_reach_again_on_another_machine_or_plan() {
    use hexacal::measurement::ballbar::check_test_reachable;
    // A stroke just short of the longest strut along the circles: out of reach between the
    // eight samples a realisation checks, so only the study's own check refuses it.
    let plan = TestPlan::builtin();
    let options = StudyOptions::standard(&plan);
    let samples = options.sampling.samples_per_circle;
    let reaches = |machine: &Machine, n: usize| {
        plan.resolved_tests()
            .iter()
            .all(|t| check_test_reachable(machine, t, plan.radius_mm, n).is_ok())
    };
    let mut short = Machine::builtin();
    let (mut lo, mut hi) = (short.stroke.min_mm, short.stroke.max_mm);
    for _ in 0..60 {
        short.stroke.max_mm = 0.5 * (lo + hi);
        if reaches(&short, samples) {
            hi = short.stroke.max_mm;
        } else {
            lo = short.stroke.max_mm;
        }
    }
    short.stroke.max_mm = lo;
    assert!(
        !reaches(&short, samples) && reaches(&short, 8),
        "the case needs the fine check"
    );
    let mut wide = TestPlan::builtin();
    wide.radius_mm = 5000.0;
    for (machine, plan) in [(short, plan.clone()), (Machine::builtin(), wide)] {
        let run = |previous| {
            let scenario = Scenario::builtin();
            Study::run_after(
                machine.clone(),
                plan.clone(),
                scenario,
                &options,
                &|_| {},
                previous,
            )
        };
        // (The study itself is not printed: it is megabytes.)
        let (Err(fresh), Err(after)) = (run(None), run(Some(common::builtin_study()))) else {
            panic!("a study out of reach was computed");
        };
        assert_eq!(after, fresh);
    }
}

#[test]
fn circles_realised_for_the_calibration_measure_as_the_same_circles_solved_again() {
    use hexacal::measurement::ballbar::{SamplingOptions, measure, realise_circles, simulate};
    use hexacal::measurement::scenario::streams;
    let (machine, plan, scenario) = (Machine::builtin(), TestPlan::builtin(), Scenario::builtin());
    let sampling = SamplingOptions::standard(&plan);
    let all = plan.resolved_tests();
    let zero = KinematicParams::zero();
    let realised =
        realise_circles(&machine, &plan, &all, &scenario, &zero, &sampling).expect("realise");
    let mut wanted: Vec<_> = ["k", "a", "n"]
        .iter()
        .map(|n| plan.resolve(n).expect("test"))
        .collect();
    let n = sampling.samples_per_circle;
    let subset = realised
        .subset(&all, &wanted, &zero, n)
        .expect("the same circles");
    let dirs = &sampling.directions;
    let stream = streams::EVALUATE;
    let taken = measure(
        &machine,
        &plan,
        &wanted,
        &scenario,
        Scheme::Proposed,
        dirs,
        &subset,
        stream,
    );
    let solved = simulate(
        &machine,
        &plan,
        &wanted,
        &scenario,
        Scheme::Proposed,
        &zero,
        &sampling,
        stream,
    )
    .expect("simulate");
    assert_eq!(taken, solved);
    // Another controller, another sampling or a moved circle is another realisation.
    let mut other = zero;
    other.dl_mm[0] = 0.01;
    assert!(realised.subset(&all, &wanted, &other, n).is_none());
    assert!(realised.subset(&all, &wanted, &zero, n / 2).is_none());
    wanted[1].work_offset_mm = [0.005, 0.0];
    assert!(realised.subset(&all, &wanted, &zero, n).is_none());
}
