//! ISO 230-4 figures of the selected test's jig test at the selected iteration (per direction
//! and both together) and the ranked diagnostics: each identified parameter's contribution to
//! the test's error, largest first ([`crate::report::iso_230_4`], [`crate::report::diagnostics`]).

use super::scheme_colour;
use crate::app::HexacalApp;
use crate::measurement::Scheme;
use crate::measurement::plan::Direction;
use crate::report::fmt_1;

/// Width of the largest contribution's bar, points.
const BAR_WIDTH: f32 = 160.0;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let traces = app.traces();
    let paths: Vec<(Direction, &[f64], &[f64])> = traces
        .iter()
        .map(|(d, v)| (*d, &v.theta[..], &v.measured_um[..]))
        .collect();
    let iso = crate::report::iso_230_4(&paths, app.study.plan.radius_mm);
    ui.label(format!(
        "ISO 230-4 · test {} · jig test with {} at iteration {} · R = {} mm",
        app.view.test,
        app.view.scheme.label(),
        app.iteration(),
        app.study.plan.radius_mm
    ));
    ui.label(crate::app::panel::selected_test_figures(app));
    egui::Grid::new("iso")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.strong("µm");
            for d in &iso.directions {
                ui.strong(d.direction.label());
            }
            ui.end_row();
            let rows: [(&str, crate::report::IsoField<String>); 5] = [
                ("circular deviation G", |d| fmt_1(d.g_um)),
                ("radial deviation F max", |d| fmt_1(d.f_max_um)),
                ("radial deviation F min", |d| fmt_1(d.f_min_um)),
                ("centre x, y", |d| {
                    format!("{}, {}", fmt_1(d.centre_um[0]), fmt_1(d.centre_um[1]))
                }),
                ("mean radial (size)", |d| fmt_1(d.mean_radial_um)),
            ];
            for (name, value) in rows {
                ui.label(name);
                for d in &iso.directions {
                    ui.label(value(d));
                }
                ui.end_row();
            }
            ui.label("bi-directional G(b)");
            ui.label(iso.g_bidirectional_um.map_or("—".into(), fmt_1));
            ui.end_row();
            ui.label("circular hysteresis H");
            ui.label(iso.hysteresis_um.map_or("—".into(), fmt_1));
            ui.end_row();
        });
    super::super::panel::section_gap(ui);
    let scheme = diagnosing_scheme(app);
    let diag = match app.diagnostics(scheme) {
        Ok(d) => d,
        Err(e) => {
            ui.label(format!("No diagnostics: {e}"));
            return;
        }
    };
    ui.label(format!(
        "What drives test {}'s error (CCW, uncalibrated), from {}'s identified parameters: \
         each one's contribution to the radial deviation (µm), largest first",
        diag.test,
        scheme.label()
    ));
    if let Some(left) = diag.unexplained_rms_um {
        ui.label(format!(
            "Together they leave {} µm of the jig test's {} µm RMS (form and size, its centre \
             removed) unexplained.",
            fmt_1(left),
            fmt_1(diag.jig_rms_um)
        ));
    }
    let largest = diag
        .contributions
        .first()
        .map_or(1.0, |c| c.rms_um)
        .max(1e-9);
    let bar_colour = scheme_colour(scheme);
    egui::ScrollArea::vertical()
        .id_salt("diagnostics table")
        .show(ui, |ui| {
            egui::Grid::new("diagnostics")
                .striped(true)
                .num_columns(8)
                .show(ui, |ui| {
                    for h in [
                        "parameter",
                        "RMS contribution, µm",
                        "",
                        "value",
                        "size",
                        "centre",
                        "form",
                        "share",
                    ] {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for c in &diag.contributions {
                        ui.label(&c.parameter);
                        // The bar: the contribution against the largest, as ball-bar software
                        // ranks its error sources.
                        let (rect, _) = ui
                            .allocate_exact_size(egui::vec2(BAR_WIDTH, 12.0), egui::Sense::hover());
                        let w = BAR_WIDTH * (c.rms_um / largest) as f32;
                        ui.painter().rect_filled(
                            egui::Rect::from_min_size(rect.min, egui::vec2(w.max(1.0), 12.0)),
                            0.0,
                            bar_colour,
                        );
                        ui.label(fmt_1(c.rms_um));
                        ui.label(fmt_1(c.value_um));
                        ui.label(fmt_1(c.size_um));
                        ui.label(fmt_1(c.centre_um));
                        ui.label(fmt_1(c.form_um));
                        ui.label(format!("{:.0} %", c.share_pct));
                        ui.end_row();
                    }
                });
        });
}

/// The scheme whose identification the diagnostics use: the selected one, or for Default
/// (which identifies nothing) the measured scheme of measured data, else Proposed.
pub(in crate::app) fn diagnosing_scheme(app: &HexacalApp) -> Scheme {
    if app.view.scheme != Scheme::Default {
        return app.view.scheme;
    }
    app.study
        .measured
        .as_ref()
        .map_or(Scheme::Proposed, |m| m.scheme)
}
