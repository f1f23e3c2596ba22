//! Measured data in the app: a trace folder opened through the file dialog and by drop becomes
//! a measured study, whose views show the measured traces against the model, the fit residual
//! and the leave-one-test-out validation, with no truth where there is none.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use hexacal::app::{HexacalApp, PlotTab};
use hexacal::measurement::{Scenario, Scheme, TestPlan, write_trace_set};
use hexacal::model::Machine;

/// A folder of measured (here simulated) Proposed traces in `dir/tr`.
fn trace_folder(dir: &std::path::Path) -> std::path::PathBuf {
    let plan = TestPlan::builtin();
    let set = common::measure_plan(
        &Machine::builtin(),
        &Scenario::builtin(),
        Scheme::Proposed,
        90,
        plan.directions.clone(),
    );
    let out = dir.join("tr");
    write_trace_set(&out, &set).expect("write traces");
    out
}

/// Steps until the study is a measured one (the worker answers off the UI thread).
fn wait_for_measured(h: &mut Harness<'static, HexacalApp>) {
    for _ in 0..600 {
        h.run_steps(1);
        if h.state().study().measured.is_some() {
            return;
        }
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    panic!("the measured study never came");
}

fn check_measured_views(h: &mut Harness<'static, HexacalApp>, folder: &std::path::Path) {
    // The measured scheme's views (the app opens on the uncalibrated machine's).
    h.key_press(egui::Key::Num4);
    h.run_steps(2);
    let m = h.state().study().measured.clone().expect("measured");
    assert!(
        m.source.contains(&folder.display().to_string()),
        "{}",
        m.source
    );
    assert_eq!(m.scheme, Scheme::Proposed);
    assert_eq!(m.validation.tests.len(), 15);
    assert!(
        m.residual_rms_um
            .iter()
            .all(|(_, r)| r.is_finite() && *r > 0.0)
    );
    // The top bar names the measurement; the fit tab is there and lists every test.
    h.get_by_label_contains("measured: Proposed traces in");
    h.get_by_label("Measured fit").click();
    h.run_steps(3);
    assert_eq!(h.state().tab(), PlotTab::Measured);
    h.get_by_label_contains("held-out RMS over all tests");
    h.get_by_label("left out: RMS, µm");
    // No truth to show among the parameters.
    h.get_by_label("Parameters").click();
    h.run_steps(3);
    h.get_by_label_contains("measured data: no truth to show");
    // The polar plot's traces at the last iteration are the measurement less the model…
    let views = h
        .state()
        .study()
        .trace_views(
            Scheme::Proposed,
            "d",
            &[hexacal::measurement::Direction::Ccw],
            hexacal::scene::IterationSel::Last,
        )
        .expect("views");
    // …with the work offset zeroed on the first position, as touching off would (each
    // deviation moved by the offset's radial component), as every view of the test shows it.
    let v = &views[0];
    let [ox, oy] = v.work_offset_mm;
    assert!(ox != 0.0 || oy != 0.0);
    for (((m, c), p), th) in v
        .measured_um
        .iter()
        .zip(&v.calibration_um)
        .zip(&v.predicted_um)
        .zip(&v.theta)
    {
        let zeroing = (ox * th.cos() + oy * th.sin()) * 1e3;
        assert!((m - (c - p) - zeroing).abs() < 1e-9);
    }
}

#[test]
fn a_trace_folder_opens_through_the_file_dialog() {
    let dir = tempfile::tempdir().expect("tmp");
    let folder = trace_folder(dir.path());
    let mut h = common::app::builtin_window();
    // Files › Traces … opens the dialog at the folder the field names; choose `tr` in it.
    h.get_by_label("Files").click();
    h.run_steps(2);
    h.state_mut()
        .set_path_field(3, &dir.path().join("x").display().to_string());
    h.run_steps(1);
    // The fourth "…" is the Traces field's.
    h.get_all_by_label("…")
        .nth(3)
        .expect("the Traces field's button")
        .click();
    h.run_steps(3);
    h.get_by_label_contains("Open a measurement folder");
    h.get_by_label("🗀 tr").click();
    h.run_steps(2);
    h.get_by_label("Choose").click();
    wait_for_measured(&mut h);
    check_measured_views(&mut h, &folder);
}

/// A folder dropped on the window, as the windowing layer hands it to egui.
#[derive(Debug)]
struct DroppedFolder(std::path::PathBuf);

impl egui::DroppedFile for DroppedFolder {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        Err("a folder".into())
    }
}

#[test]
fn a_trace_folder_opens_by_drop() {
    let dir = tempfile::tempdir().expect("tmp");
    let folder = trace_folder(dir.path());
    let mut h = common::app::builtin_window();
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(DroppedFolder(folder.clone())));
    wait_for_measured(&mut h);
    check_measured_views(&mut h, &folder);
}

/// A raw-capture folder takes seconds to open (1.7 million samples imported, identified,
/// validated): the window keeps drawing meanwhile, and its status line shows a progress bar
/// with the stage under way, stage after stage, until the measured study comes.
#[test]
fn a_capture_folder_opens_with_its_progress_shown() {
    let dir = tempfile::tempdir().expect("tmp");
    common::hexacal_ok(&["simulate", "--raw-capture", "--out", "raw"], dir.path());
    let folder = dir.path().join("raw");
    let mut h = common::app::builtin_window();
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(DroppedFolder(folder.clone())));
    let stages = [
        "reading ",
        "identifying from ",
        "validating: each test predicted by the others",
        "evaluating the model",
    ];
    let mut seen = Vec::new();
    let mut frames = 0;
    for _ in 0..3000 {
        h.run_steps(1);
        if h.state().study().measured.is_some() {
            break;
        }
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        frames += 1;
        for s in stages {
            if h.query_by_label_contains(s).is_some() && !seen.contains(&s) {
                seen.push(s);
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(h.state().study().measured.is_some(), "the study never came");
    // Frames were drawn while it computed, and the stages came in their order.
    assert!(frames >= 5, "{frames} frames");
    assert!(seen.len() >= 2, "stages seen: {seen:?}");
    let order: Vec<usize> = seen
        .iter()
        .map(|s| stages.iter().position(|t| t == s).expect("a stage"))
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
    // Once it has come, the bar is gone and the status says what was opened.
    h.run_steps(2);
    assert!(
        stages
            .iter()
            .all(|s| h.query_by_label_contains(s).is_none())
    );
    h.get_by_label_contains("opened in");
}
