//! The app's plots rendered headless (one 900×700 polar plot and one ISO 230-4 tab, each with
//! its readback and PNG encoding, on a reused device) and the whole HTML report of the built-in
//! study (its study, some forty images and the document).

use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hexacal::app::{PlotKind, PlotPainter, PlotRequest, ReportOptions, report_html};
use hexacal::evaluation::IterationSel;
use hexacal::measurement::Scheme;
use hexacal::render::{AdapterChoice, encode_png};
use hexacal::study::{StudyInputs, compute_study};

fn plots(c: &mut Criterion) {
    let study = Arc::new(compute_study(&StudyInputs::default()).expect("study"));
    let mut painter = PlotPainter::new(study.clone(), AdapterChoice::Any).expect("adapter");
    let mut group = c.benchmark_group("plot");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(10));
    for (kind, name) in [(PlotKind::Polar, "polar"), (PlotKind::Iso, "iso")] {
        let request = PlotRequest {
            kind,
            test: Some("d".into()),
            scheme: Scheme::Proposed,
            iteration: IterationSel::Last,
            size: (900, 700),
            dark: false,
            division_um: None,
            one_scale: true,
        };
        group.bench_function(format!("{name}_900x700_readback_png"), |b| {
            b.iter(|| {
                let image = painter.render(&request).expect("plot");
                encode_png(&image).expect("png")
            })
        });
    }
    group.finish();
    let mut group = c.benchmark_group("report");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(30));
    group.bench_function("builtin_study_html", |b| {
        b.iter(|| {
            let study = Arc::new(compute_study(&StudyInputs::default()).expect("study"));
            report_html(study, &ReportOptions::default()).expect("report")
        })
    });
    group.finish();
}

criterion_group!(benches, plots);
criterion_main!(benches);
