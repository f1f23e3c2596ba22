//! The History tab: the measured study on screen recorded with *Record*, listed with its
//! parameter's value ± σ, a record made by the command line seen when the tab is shown again,
//! a figure picked instead of a parameter, and a record's measurement opened with one click
//! (and refused once its files changed).

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable};
use hexacal::app::{HexacalApp, PlotTab};
use hexacal::measurement::{Scenario, Scheme, TestPlan, write_trace_set};
use hexacal::model::Machine;

fn trace_folder(dir: &std::path::Path, name: &str, scenario: &Scenario) -> std::path::PathBuf {
    let set = common::measure_plan(
        &Machine::builtin(),
        scenario,
        Scheme::Proposed,
        90,
        TestPlan::builtin().directions.clone(),
    );
    let out = dir.join(name);
    write_trace_set(&out, &set).expect("write traces");
    out
}

fn wait_for_source(h: &mut Harness<'static, HexacalApp>, folder: &std::path::Path) {
    for _ in 0..600 {
        h.run_steps(1);
        if h.state()
            .study()
            .measured
            .as_ref()
            .is_some_and(|m| m.source.contains(&folder.display().to_string()))
        {
            return;
        }
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    panic!("{} never opened", folder.display());
}

#[test]
fn the_history_tab_records_lists_and_opens_calibrations() {
    let dir = tempfile::tempdir().expect("tmp");
    let a = trace_folder(dir.path(), "a", &Scenario::builtin());
    let mut crash = Scenario::builtin();
    crash.truth.dl_mm[2] += 0.060;
    crash.seed = 777;
    let b = trace_folder(dir.path(), "b", &crash);
    let file = dir.path().join("h.sqlite");
    let study = common::builtin_study().clone();
    let options = hexacal::app::AppOptions {
        history: Some(file.clone()),
        ..Default::default()
    };
    let mut h = common::app::window(study, options);

    // A simulated study is no calibration: Record is there, greyed.
    h.get_by_label("History").click();
    h.run_steps(3);
    assert_eq!(h.state().tab(), PlotTab::History);
    h.get_by_label_contains("No record of this machine yet");
    assert!(h.get_by_label("Record").accesskit_node().is_disabled());

    // The measurement of `a`, recorded with a note.
    h.state_mut().open_measurement(a.clone());
    wait_for_source(&mut h, &a);
    h.run_steps(3);
    h.get_all_by_role(egui::accesskit::Role::TextInput)
        .nth(1)
        .expect("note")
        .click();
    h.run_steps(2);
    h.get_all_by_role(egui::accesskit::Role::TextInput)
        .nth(1)
        .expect("note")
        .type_text("installation");
    h.run_steps(2);
    h.get_by_label("Record").click();
    h.run_steps(3);
    assert!(
        h.state().status().contains("recorded as 1"),
        "{}",
        h.state().status()
    );
    h.get_by_label("installation");
    // Its row gives the plotted parameter (dL1) as value ± σ.
    let cells: Vec<String> = h
        .get_all_by_label_contains(" ± ")
        .filter_map(|n| {
            n.accesskit_node()
                .label()
                .or_else(|| n.accesskit_node().value())
        })
        .collect();
    assert!(cells.iter().any(|l| l.ends_with(" µm")), "{cells:?}");

    // `b` recorded from the command line meanwhile: seen once the tab is shown again.
    common::hexacal_ok(
        &[
            "calibrate",
            b.to_str().expect("utf-8"),
            "--no-validation",
            "--record",
            "--history",
            file.to_str().expect("utf-8"),
            "--note",
            "after the crash",
        ],
        dir.path(),
    );
    h.get_by_label("Polar").click();
    h.run_steps(2);
    h.get_by_label("History").click();
    h.run_steps(3);
    h.get_by_label("after the crash");
    assert_eq!(h.get_all_by_label("Open").count(), 2);

    // A figure is picked like a parameter: the table then gives each record's figure.
    h.get_all_by_role(egui::accesskit::Role::ComboBox)
        .next()
        .expect("the parameter picker")
        .click();
    h.run_steps(2);
    // Below the 24 parameters, in the list's scrolled part.
    h.get_by_label("rms_um").click_accesskit();
    h.run_steps(3);
    let store = hexacal::history::sqlite::SqliteStore::open_existing(&file).expect("open");
    let records = hexacal::history::Store::list(&store, None).expect("list");
    for r in &records {
        let rms = r
            .data
            .figures
            .iter()
            .find(|(n, _)| n == "rms_um")
            .expect("rms");
        h.get_by_label(&format!("{:.2} µm", rms.1));
    }
    // A figure has no σ.
    assert_eq!(h.query_all_by_label_contains(" ± ").count(), 0);

    // One click opens a record's measurement: the table is newest first, so the second
    // Open is record 1's, `a`. Open `b`'s first.
    h.get_all_by_label("Open").next().expect("open").click();
    wait_for_source(&mut h, &std::fs::canonicalize(&b).expect("b"));

    // Once a file of `a` changed, its record is not opened as if it were the same data.
    let manifest = a.join("manifest.toml");
    let text = std::fs::read_to_string(&manifest).expect("read");
    std::fs::write(&manifest, format!("{text}\n# edited\n")).expect("write");
    h.get_by_label("History").click();
    h.run_steps(3);
    h.get_all_by_label("Open").nth(1).expect("open").click();
    h.run_steps(2);
    let e = h.state().error().expect("an error").to_string();
    assert!(
        e.contains("manifest.toml") && e.contains("changed since record 1"),
        "{e}"
    );
}
