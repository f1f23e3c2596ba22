//! Speed of raw-capture import: the 15 tests of Table II, both directions in one 1 kHz capture
//! each (about 1.8 million samples with the plateaus, dwells and feed moves), read from their
//! CSV files and imported (start detection, feed estimate, time to angle), and imported from
//! memory alone; and the measured study made from them: `calibrate` without and with its
//! leave-one-test-out validation, and everything the app computes before it shows the folder.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hexacal::calibration::{ErrorSources, Problem, SolverOptions, identify, identify_validated};
use hexacal::measurement::capture::import::import_captures;
use hexacal::measurement::capture::sim::{CaptureOptions, simulate_captures};
use hexacal::measurement::capture::{CaptureToWrite, read_capture_set, write_capture_set};
use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::{KinematicParams, Machine};
use hexacal::study::{StudyInputs, compute_study};

fn import(c: &mut Criterion) {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let scenario = Scenario::builtin();
    let captures = simulate_captures(
        &machine,
        &plan,
        &plan.resolved_tests(),
        &scenario,
        Scheme::Proposed,
        &KinematicParams::zero(),
        &CaptureOptions::default(),
    )
    .expect("simulate");
    let dir = tempfile::tempdir().expect("tmp");
    let to_write: Vec<CaptureToWrite<'_>> = captures
        .iter()
        .map(|c| CaptureToWrite {
            test: &c.test,
            fixed_ball_mm: Some(c.fixed_ball_mm),
            samples: &c.samples,
        })
        .collect();
    write_capture_set(
        dir.path(),
        Scheme::Proposed,
        &machine.name,
        &plan.name,
        plan.ballbar_sample_rate_hz,
        &KinematicParams::zero(),
        &to_write,
    )
    .expect("write");
    let set = read_capture_set(dir.path()).expect("read");
    let mut group = c.benchmark_group("import_captures");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("15_tests_from_files", |b| {
        b.iter(|| {
            let set = read_capture_set(dir.path()).expect("read");
            import_captures(&set, &plan, &machine).expect("import")
        })
    });
    group.bench_function("15_tests_in_memory", |b| {
        b.iter(|| import_captures(&set, &plan, &machine).expect("import"))
    });
    group.finish();
    // What `calibrate CAPTURES` does without and with the validation, and what the app
    // computes before it shows a capture folder's first views (the whole measured study).
    let solver = SolverOptions {
        sources: ErrorSources::of(&plan, &machine),
        ..SolverOptions::default()
    };
    let imported = || {
        let set = read_capture_set(dir.path()).expect("read");
        let (traces, _) = import_captures(&set, &plan, &machine).expect("import");
        Problem::new(&machine, &traces).expect("problem")
    };
    let mut group = c.benchmark_group("measured_study");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(40));
    group.bench_function("calibrate_no_validation", |b| {
        b.iter(|| identify(&imported(), &machine, &solver).expect("identify"))
    });
    group.bench_function("calibrate_with_validation", |b| {
        b.iter(|| identify_validated(&imported(), &machine, &solver).expect("identify"))
    });
    let inputs = StudyInputs {
        traces: Some(dir.path().to_path_buf()),
        ..StudyInputs::default()
    };
    group.bench_function("app_opens_the_folder", |b| {
        b.iter(|| compute_study(&inputs).expect("study"))
    });
    group.finish();
}

criterion_group!(benches, import);
criterion_main!(benches);
