//! Headless rendering on the machine's adapter (software Vulkan where there is no GPU): one
//! 1280×800 snapshot with 4× MSAA, readback and PNG encoding on a reused device, and the 60
//! images of `snapshot --all`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::Machine;
use hexacal::render::{AdapterChoice, encode_png};
use hexacal::scene::{Camera, CameraPreset, ViewState};
use hexacal::snapshot::{Snapshotter, all_file_name};
use hexacal::study::{Study, StudyOptions};

fn snapshots(c: &mut Criterion) {
    let plan = TestPlan::builtin();
    let options = StudyOptions::standard(&plan);
    let study = Study::run(
        Machine::builtin(),
        plan,
        Scenario::builtin(),
        &options,
        &|_| {},
    )
    .expect("study");
    let mut shots = Snapshotter::new(AdapterChoice::Any).expect("adapter");
    let camera = Camera::preset(CameraPreset::Iso, Vec3::ZERO);
    let view = ViewState::default();
    let mut group = c.benchmark_group("snapshot");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("one_1280x800_msaa4_readback_png", |b| {
        b.iter(|| {
            let image = shots
                .render(&study, black_box(&view), &camera, (1280, 800))
                .expect("render");
            encode_png(&image).expect("png")
        })
    });
    let dir = tempfile::tempdir().expect("tempdir");
    let tests = study.plan.test_names();
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(60));
    group.bench_function("all_60_1280x800_to_files", |b| {
        b.iter(|| {
            for test in &tests {
                for scheme in Scheme::ALL {
                    let v = ViewState {
                        test: test.clone(),
                        scheme,
                        ..ViewState::default()
                    };
                    shots
                        .write_png(
                            &study,
                            &v,
                            &camera,
                            (1280, 800),
                            &dir.path().join(all_file_name(test, scheme)),
                        )
                        .expect("snapshot");
                }
            }
        })
    });
    group.finish();
}

criterion_group!(benches, snapshots);
criterion_main!(benches);
