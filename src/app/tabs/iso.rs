//! ISO 230-4 figures of the selected test's jig test at the selected iteration (per direction
//! and both together) and the ranked diagnostics: each identified parameter's contribution to
//! the test's error, largest first ([`crate::report::iso_230_4`], [`crate::report::diagnostics`]).

use super::scheme_colour;
use crate::app::HexacalApp;
use crate::measurement::Scheme;
use crate::measurement::plan::Direction;
use crate::report::{fmt_1, fmt_1m, fmt_pct};

/// Width of the largest contribution's bar, points.
const BAR_WIDTH: f32 = 80.0;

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
                ("circular deviation G", |d| fmt_1m(d.g_um)),
                ("radial deviation F max", |d| fmt_1m(d.f_max_um)),
                ("radial deviation F min", |d| fmt_1m(d.f_min_um)),
                ("centre x, y", |d| {
                    format!("{}, {}", fmt_1m(d.centre_um[0]), fmt_1m(d.centre_um[1]))
                }),
                ("mean radial (size)", |d| fmt_1m(d.mean_radial_um)),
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
        "What makes up test {}'s radial deviation (CCW, uncalibrated: {} µm RMS {}), from {}'s \
         identified parameters: each strut's part (its length ΔL and base joint ΔQ together, \
         each parameter's own below it) and what the model leaves unexplained. The parts sum \
         to the RMS and the shares to 100 %; a negative part works against the rest.",
        diag.test,
        fmt_1(diag.measured_rms_um),
        if diag.of_measurement {
            "as measured"
        } else {
            "as the model predicts it"
        },
        scheme.label()
    ));
    let largest = diag
        .struts
        .iter()
        .map(|s| s.part_um.abs())
        .fold(diag.unexplained_part_um.abs(), f64::max)
        .max(1e-9);
    let bar_colour = scheme_colour(scheme);
    let bar = |ui: &mut egui::Ui, part: f64| {
        // The part against the largest, as ball-bar software ranks its error sources.
        let (rect, _) = ui.allocate_exact_size(egui::vec2(BAR_WIDTH, 12.0), egui::Sense::hover());
        let w = BAR_WIDTH * (part.abs() / largest) as f32;
        ui.painter().rect_filled(
            egui::Rect::from_min_size(rect.min, egui::vec2(w.max(1.0), 12.0)),
            0.0,
            bar_colour,
        );
    };
    super::long_table(app.interactive, ui, "diagnostics table", |ui| {
        egui::Grid::new("diagnostics")
            .striped(true)
            .num_columns(5)
            .show(ui, |ui| {
                for h in ["part of", "µm", "", "share", "what it does"] {
                    ui.strong(h);
                }
                ui.end_row();
                for s in &diag.struts {
                    ui.strong(format!("strut {}", s.strut));
                    ui.label(fmt_1m(s.part_um));
                    bar(ui, s.part_um);
                    ui.label(fmt_pct(s.share_pct));
                    wrapped(ui, &s.words);
                    ui.end_row();
                    for c in &s.members {
                        ui.label(format!("   {}", c.parameter));
                        ui.label(fmt_1m(c.part_um));
                        ui.label("");
                        ui.label(fmt_pct(c.share_pct));
                        wrapped(
                            ui,
                            &format!(
                                "identified {} µm; alone {} µm RMS",
                                fmt_1m(c.value_um),
                                fmt_1(c.rms_um)
                            ),
                        );
                        ui.end_row();
                    }
                }
                ui.strong("unexplained");
                ui.label(fmt_1(diag.unexplained_part_um));
                bar(ui, diag.unexplained_part_um);
                ui.label(fmt_pct(diag.unexplained_share_pct));
                wrapped(ui, "set-up, noise, ΔP and what the identification missed");
                ui.end_row();
                ui.strong("total");
                ui.label(fmt_1(diag.measured_rms_um));
                ui.label("");
                ui.label("100 %");
                ui.label("");
                ui.end_row();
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

/// The words of a row, wrapped to what is left of the panel's width (a long one is not cut off
/// at the panel's edge).
fn wrapped(ui: &mut egui::Ui, text: &str) {
    let width = ui.available_width().max(140.0);
    ui.scope(|ui| {
        ui.set_max_width(width);
        ui.add(egui::Label::new(text).wrap());
    });
}
