//! Broken input files opened from the UI show the error in the UI and leave the study intact.

mod common;

use egui_kittest::Harness;
use hexacal::app::HexacalApp;
use hexacal::study::StudyInputs;

#[test]
fn a_broken_scenario_leaves_the_current_study_on_screen() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("broken.toml");
    std::fs::write(&bad, "seed = \"not a number\"\n").expect("write");
    let study = hexacal::study::compute_study(&StudyInputs::default()).expect("study");
    let name = study.scenario.name.clone();
    let mut h: Harness<'static, HexacalApp> = common::app::window(study, Default::default());
    h.state_mut().open_files(None, None, Some(bad.clone()));
    // The worker answers off the UI thread; keep stepping until it has.
    for _ in 0..200 {
        h.run_steps(1);
        if h.state().error().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let error = h.state().error().expect("an error in the UI").to_string();
    assert!(error.contains("broken.toml"), "{error}");
    assert_eq!(h.state().study().scenario.name, name);
}

#[test]
fn a_good_scenario_file_replaces_the_study_off_the_ui_thread() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("noisier.toml");
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/default.toml"),
    )
    .expect("default scenario")
    .replace("name = \"default\"", "name = \"noisier\"")
    .replace("noise_sigma_um = 0.3", "noise_sigma_um = 2.0");
    std::fs::write(&path, text).expect("write");
    let study = hexacal::study::compute_study(&StudyInputs::default()).expect("study");
    let before = study.results[3].evaluation.mean_circularity_um();
    let mut h: Harness<'static, HexacalApp> = common::app::window(study, Default::default());
    h.state_mut().open_files(None, None, Some(path));
    for _ in 0..300 {
        h.run_steps(1);
        if h.state().study().scenario.name == "noisier" {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_eq!(h.state().study().scenario.name, "noisier");
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    let after = h.state().study().results[3]
        .evaluation
        .mean_circularity_um();
    assert!(after > before, "more noise should show: {before} → {after}");
}

#[test]
fn export_report_writes_the_html_report_through_the_save_dialog() {
    use egui_kittest::kittest::Queryable;
    let dir = tempfile::tempdir().expect("tempdir");
    let study = hexacal::study::compute_study(&StudyInputs::default()).expect("study");
    let mut h: Harness<'static, HexacalApp> = common::app::window(study, Default::default());
    h.get_by_label("Files").click();
    h.run_steps(2);
    // The save dialog starts beside the measurement field's folder.
    h.state_mut()
        .set_path_field(3, &dir.path().join("x").display().to_string());
    h.run_steps(1);
    h.get_by_label("Export report…").click();
    h.run_steps(3);
    h.get_by_label_contains("Export the calibration report");
    h.get_by_label("Save here").click();
    let path = dir.path().join("hexacal-report-pm600-like.html");
    for _ in 0..1500 {
        h.run_steps(1);
        if h.state().status().starts_with("report written") {
            break;
        }
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(
        h.state()
            .status()
            .contains("hexacal-report-pm600-like.html"),
        "{}",
        h.state().status()
    );
    let html = std::fs::read_to_string(&path).expect("the report");
    assert!(html.contains("hexacal calibration report"));
    assert!(html.matches("<img ").count() >= 32);
    assert!(html.contains("hexacal app: Export report"));
    // A second export never writes over the first.
    let before = std::fs::read(&path).expect("the report");
    h.get_by_label("Export report…").click();
    h.run_steps(3);
    h.get_by_label("Save here").click();
    h.run_steps(3);
    assert!(
        h.state()
            .error()
            .is_some_and(|e| e.contains("not overwritten")),
        "{:?}",
        h.state().error()
    );
    assert_eq!(std::fs::read(&path).expect("the report"), before);
}

#[test]
fn an_error_line_does_not_move_the_layout() {
    use egui_kittest::kittest::Queryable;
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("broken.toml");
    std::fs::write(&bad, "seed = \"not a number\"\n").expect("write");
    let study = hexacal::study::compute_study(&StudyInputs::default()).expect("study");
    let mut h: Harness<'static, HexacalApp> = common::app::window(study, Default::default());
    let where_ = |h: &Harness<'static, HexacalApp>| {
        [
            h.get_by_label("Polar").rect(),
            h.get_by_label("Measured fit").rect(),
            h.get_by_label_contains("µm per division, reference circle")
                .rect(),
            h.get_by_label("test a").rect(),
        ]
    };
    let before = where_(&h);
    h.state_mut().open_files(None, None, Some(bad.clone()));
    for _ in 0..200 {
        h.run_steps(1);
        if h.state().error().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.run_steps(2);
    assert!(h.state().error().is_some());
    h.get_by_label_contains("Error: ");
    assert_eq!(
        where_(&h),
        before,
        "the layout moved when the error appeared"
    );
}
