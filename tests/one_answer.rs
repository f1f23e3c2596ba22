//! One answer per quantity: test d's centre deviation as every view shows it (the test list,
//! the 3D title, the polar plot's and the ISO tab's captions, Table III at the last iteration)
//! is one number, for a simulated study and for a measured one, at the first and the last
//! iteration.

mod common;

use egui_kittest::kittest::Queryable;
use hexacal::evaluation::IterationSel;
use hexacal::measurement::Scheme;
use hexacal::study::Study;

/// Test d's centre deviation in every view of `scheme` at the first and the last iteration.
fn views_agree(study: Study, scheme: Scheme) {
    let table = hexacal::report::table3(&study);
    let mut h = common::app::window(study, Default::default());
    h.get_by_label("test d").click();
    h.run_steps(2);
    h.key_press(match scheme {
        Scheme::Default => egui::Key::Num1,
        Scheme::ConvA => egui::Key::Num2,
        Scheme::ConvB => egui::Key::Num3,
        Scheme::Proposed => egui::Key::Num4,
    });
    h.run_steps(2);
    assert_eq!(h.state().view().scheme, scheme);
    let last = h.state().iteration();
    for step in [0, 1] {
        if step == 0 {
            for _ in 0..last {
                h.key_press(egui::Key::ArrowLeft);
                h.run_steps(1);
            }
        } else {
            for _ in 0..last {
                h.key_press(egui::Key::ArrowRight);
                h.run_steps(1);
            }
        }
        h.run_steps(2);
        let iteration = h.state().iteration();
        let figure = h
            .state()
            .study()
            .test_figure(scheme, "d", IterationSel::Index(iteration))
            .expect("figures")
            .expect("test d measured");
        let cd = format!("{:.1}", figure.center_deviation_um);
        let what = format!("{scheme:?} at iteration {iteration}");
        // The test list: its row's number.
        assert!(
            h.query_all_by_label(&cd).count() > 0,
            "{what}: the test list has no {cd}"
        );
        // The 3D title.
        let scene = hexacal::app::current_scene(h.state()).expect("scene");
        let title = format!("centre deviation {cd} µm ·");
        assert!(
            scene.labels.iter().any(|l| l.text.starts_with(&title))
                && scene
                    .labels
                    .iter()
                    .any(|l| l.text == "(jig test, CCW + CW, work offset zeroed at a)"),
            "{what}: 3D title: {:?}",
            scene.labels.iter().map(|l| &l.text).collect::<Vec<_>>()
        );
        // The polar plot's and the ISO tab's captions.
        let caption = format!("centre deviation {cd} µm, circularity");
        for tab in ["Polar", "ISO 230-4"] {
            h.get_by_label(tab).click();
            h.run_steps(2);
            assert!(
                h.query_all_by_label_contains(&caption).count() > 0,
                "{what}: the {tab} tab does not say {caption}"
            );
        }
        // Table III is each scheme's last iteration: there its row is the same number.
        if iteration == last {
            let col = table
                .schemes
                .iter()
                .position(|s| *s == scheme)
                .expect("column");
            let row = table.sections[0]
                .rows
                .iter()
                .find(|r| r.label == "d")
                .expect("row d");
            let cell = row.cells[col].value_um.expect("a value");
            assert!(
                (cell - figure.center_deviation_um).abs() < 1e-9,
                "{what}: Table III {cell} against {}",
                figure.center_deviation_um
            );
        }
    }
}

#[test]
fn every_view_of_a_simulated_study_shows_one_centre_deviation() {
    for scheme in [Scheme::Default, Scheme::Proposed] {
        views_agree(common::builtin_study().clone(), scheme);
    }
}

#[test]
fn every_view_of_a_measured_study_shows_one_centre_deviation() {
    let dir = tempfile::tempdir().expect("tmp");
    common::hexacal_ok(&["simulate", "--raw-capture", "--out", "raw"], dir.path());
    let study = hexacal::study::compute_study(&hexacal::study::StudyInputs {
        traces: Some(dir.path().join("raw")),
        ..Default::default()
    })
    .expect("measured study");
    // Conv-A's and Conv-B's columns are predictions on the identified model: marked, and never
    // ranked against the measured ones.
    let table = hexacal::report::table3(&study);
    assert_eq!(table.predicted, [false, true, true, false]);
    assert_eq!(table.heading(1), "Conv-A (predicted)");
    for section in &table.sections {
        for row in section.rows.iter().chain([&section.mean, &section.max]) {
            assert!(!row.cells[1].best && !row.cells[2].best, "{}", row.label);
            assert!(row.cells[0].best || row.cells[3].best, "{}", row.label);
        }
    }
    for scheme in [Scheme::Default, Scheme::Proposed] {
        views_agree(study.clone(), scheme);
    }
}
