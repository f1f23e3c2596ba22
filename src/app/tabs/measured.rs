//! A measured study's fit: where the traces came from, the identification's rank and residual,
//! the fit residual per test and the leave-one-test-out validation (each test predicted by the
//! identification from the others), and what the other tabs show of it (the jig tests and
//! Table III are predicted under the identified model).

use crate::app::HexacalApp;
use crate::report::fmt_1m;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    let Some(m) = &study.measured else {
        ui.label("A simulated study: open a measurement folder (Files › Traces) to see a fit.");
        return;
    };
    ui.strong(&m.source);
    if let Some(id) = study
        .result(m.scheme)
        .and_then(|r| r.identification.as_ref())
    {
        let o = &id.observability;
        ui.label(format!(
            "{}: rank {} of {}, {} iterations, residual σ {:.2} µm; blind: {}",
            m.scheme.label(),
            o.rank,
            o.free,
            id.iterations(),
            id.uncertainty.residual_sigma_um,
            if o.blind_directions.is_empty() {
                "none".into()
            } else {
                o.blind_directions
                    .iter()
                    .map(|b| b.name.clone())
                    .collect::<Vec<_>>()
                    .join("; ")
            }
        ));
    }
    ui.label(if m.table_from_measurement {
        "Table III: Default is this measurement, the scheme is what the model leaves unexplained; the other schemes and Fig. 7 are predicted under the identified model."
    } else {
        "The jig tests, Table III and Fig. 7 are predicted under the identified model."
    });
    super::super::panel::section_gap(ui);
    ui.label(
        "Per test: the fit residual (the model's prediction against this measurement) and, left out of the fit, how the identification from the other tests predicts it: the honest measure of how the model will do on the machine.",
    );
    super::long_table(app.interactive, ui, "measured fit", |ui| {
        egui::Grid::new("measured-fit").show(ui, |ui| {
            ui.strong("test");
            ui.strong("fit RMS, µm");
            ui.strong("left out: RMS, µm");
            ui.strong("max, µm");
            ui.strong("rank");
            ui.end_row();
            for (test, rms) in &m.residual_rms_um {
                ui.label(test);
                ui.label(fmt_1m(*rms));
                match m.validation.tests.iter().find(|t| &t.test == test) {
                    Some(v) if v.failed.is_none() => {
                        ui.label(fmt_1m(v.rms_um));
                        ui.label(fmt_1m(v.max_um));
                        ui.label(format!("{}", v.rank));
                    }
                    Some(v) => {
                        ui.label("—")
                            .on_hover_text(v.failed.clone().unwrap_or_default());
                        ui.label("—");
                        ui.label("—");
                    }
                    None => {
                        ui.label("—");
                        ui.label("—");
                        ui.label("—");
                    }
                }
                ui.end_row();
            }
        });
        ui.label(format!(
            "held-out RMS over all tests: {} µm",
            fmt_1m(m.validation.rms_um)
        ));
    });
}
