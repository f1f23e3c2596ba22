//! Broken input files opened from the UI show the error in the UI and leave the study intact.

use egui_kittest::Harness;
use hexacal::app::{HexacalApp, StudyInputs};

#[test]
fn a_broken_scenario_leaves_the_current_study_on_screen() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("broken.toml");
    std::fs::write(&bad, "seed = \"not a number\"\n").expect("write");
    let study = hexacal::app::compute_study(&StudyInputs::default()).expect("study");
    let name = study.scenario.name.clone();
    let mut h: Harness<'static, HexacalApp> = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .wgpu()
        .build_eframe(move |cc| hexacal::app::app_for(cc, study));
    h.run_steps(2);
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
