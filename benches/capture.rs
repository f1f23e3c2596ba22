//! Speed of raw-capture import: the 15 tests of Table II, both directions in one 1 kHz capture
//! each (about 1.8 million samples with the plateaus, dwells and feed moves), read from their
//! CSV files and imported (start detection, feed estimate, time to angle), and imported from
//! memory alone.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hexacal::measurement::capture::{CaptureToWrite, read_capture_set, write_capture_set};
use hexacal::measurement::capture_import::import_captures;
use hexacal::measurement::capture_sim::{CaptureOptions, simulate_captures};
use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::{KinematicParams, Machine};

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
}

criterion_group!(benches, import);
criterion_main!(benches);
