//! Speed of the numerical core: a warm forward-kinematics solve, one full Proposed
//! identification (standard and raw sampling), the whole `reproduce` pipeline, and the
//! leave-one-test-out validation.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hexacal::calibration::{ErrorSources, Problem, SolverOptions, Weighting, identify};
use hexacal::measurement::plan::Direction;
use hexacal::measurement::scenario::streams;
use hexacal::measurement::{SamplingOptions, Scenario, Scheme, TestPlan, simulate};
use hexacal::model::{ForwardOptions, KinematicParams, Machine, Pose, forward, inverse};
use hexacal::study::{Study, StudyOptions};

fn forward_warm(c: &mut Criterion) {
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    // A 1 kHz step along a 150 mm circle at 1000 mm/min: the warm start is one sample back.
    let step = (1000.0 / 60.0 / 1000.0) / 150.0;
    let at =
        |th: f64| Pose::from_array([150.0 * th.cos(), 150.0 * th.sin(), 150.0, 10.0, -10.0, 0.0]);
    let target = at(0.3);
    let lengths = inverse(&g, &target);
    let warm = at(0.3 - step);
    c.bench_function("forward_kinematics_warm", |b| {
        b.iter(|| {
            forward(
                &g,
                black_box(&lengths),
                black_box(&warm),
                &ForwardOptions::default(),
            )
        })
    });
}

fn identification(c: &mut Criterion) {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let scenario = Scenario::builtin();
    let tests = plan.resolved_tests();
    // As a study identifies: with the budget's inputs its plan and machine state, so that the
    // generalised step is taken.
    let options = SolverOptions {
        record_traces: false,
        sources: ErrorSources::of(&plan, &machine),
        ..SolverOptions::default()
    };
    let ordinary = SolverOptions {
        weighting: Weighting::Ordinary,
        ..options.clone()
    };
    // As releases before the weighted step benched it: no budget inputs stated.
    let unstated = SolverOptions {
        record_traces: false,
        ..SolverOptions::default()
    };
    let mut group = c.benchmark_group("identify_proposed");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    for (name, sampling) in [
        ("360_per_circle_cw_ccw", SamplingOptions::standard(&plan)),
        (
            "raw_ccw",
            SamplingOptions {
                samples_per_circle: plan.raw_samples_per_circle(),
                directions: vec![Direction::Ccw],
            },
        ),
    ] {
        let set = simulate(
            &machine,
            &plan,
            &tests,
            &scenario,
            Scheme::Proposed,
            &KinematicParams::zero(),
            &sampling,
            streams::MEASURE,
        )
        .expect("simulate");
        let problem = Problem::new(&machine, &set).expect("problem");
        if name.starts_with("raw") {
            group
                .sample_size(10)
                .measurement_time(Duration::from_secs(30));
        }
        group.bench_function(name, |b| {
            b.iter(|| identify(black_box(&problem), &machine, &options).expect("identify"))
        });
        group.bench_function(format!("{name}_ordinary"), |b| {
            b.iter(|| identify(black_box(&problem), &machine, &ordinary).expect("identify"))
        });
        group.bench_function(format!("{name}_no_budget"), |b| {
            b.iter(|| identify(black_box(&problem), &machine, &unstated).expect("identify"))
        });
    }
    group.finish();
}

fn reproduce(c: &mut Criterion) {
    let plan = TestPlan::builtin();
    let mut options = StudyOptions::standard(&plan);
    options.solver.record_traces = false;
    let mut group = c.benchmark_group("reproduce");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("built_in_study", |b| {
        b.iter(|| {
            Study::run(
                Machine::builtin(),
                plan.clone(),
                Scenario::builtin(),
                &options,
                &|_| {},
            )
            .expect("study")
        })
    });
    // What a what-if edit in the app reruns: the same study with every iteration's fitted
    // traces kept for the iteration stepper.
    group.bench_function("what_if_rerun_in_the_app", |b| {
        b.iter(|| hexacal::study::compute_study(&Default::default()).expect("study"))
    });
    // What the app's what-if worker runs for an edit of the truth: the study after the one
    // shown, which its schemes' preparation and first pass are taken over from.
    let shown = hexacal::study::compute_study(&Default::default()).expect("study");
    let mut edited = Scenario::builtin();
    edited.truth.dl_mm[0] += 0.01;
    let inputs = hexacal::study::StudyInputs {
        scenario_override: Some(edited),
        ..Default::default()
    };
    group.bench_function("what_if_after_an_edit", |b| {
        b.iter(|| hexacal::study::compute_study_after(&inputs, Some(&shown)).expect("study"))
    });
    // What the window waits for when it shows one scheme: that scheme alone (the rest is
    // computed after the frame that shows it).
    for scheme in [Scheme::Default, Scheme::Proposed] {
        group.bench_function(format!("what_if_{}_shown_first", scheme.label()), |b| {
            b.iter(|| {
                hexacal::study::compute_schemes_after(&inputs, Some(&shown), &[scheme])
                    .expect("study")
            })
        });
    }
    group.finish();
}

/// Leave-one-test-out over the 15 tests of Table II (360 samples a circle, CW and CCW): 15
/// identifications from 14 tests, each predicting the one left out.
fn leave_one_out(c: &mut Criterion) {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let set = simulate(
        &machine,
        &plan,
        &plan.resolved_tests(),
        &Scenario::builtin(),
        Scheme::Proposed,
        &KinematicParams::zero(),
        &SamplingOptions::standard(&plan),
        streams::MEASURE,
    )
    .expect("simulate");
    let options = SolverOptions::default();
    let problem = Problem::new(&machine, &set).expect("problem");
    let id = identify(&problem, &machine, &options).expect("identify");
    let mut group = c.benchmark_group("validation");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("leave_one_test_out_15_tests", |b| {
        b.iter(|| {
            hexacal::calibration::leave_one_test_out(black_box(&problem), &machine, &id, &options)
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    forward_warm,
    identification,
    reproduce,
    leave_one_out
);
criterion_main!(benches);
