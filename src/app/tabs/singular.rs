//! Singular values of the selected scheme against the rank threshold, and its blind
//! directions named in parameter terms.

use egui::Color32;
use egui_plot::{Bar, BarChart, Line};

use super::{identification_or_say, plot, scheme_colour};
use crate::app::HexacalApp;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    let Some(id) = identification_or_say(&study, app.view.scheme, ui) else {
        return;
    };
    let o = &id.observability;
    ui.label(format!(
        "{}: rank {} of {} · condition number {:.3e} · σ_min {:.3e} · noise amplification σ_min²/σ_max {:.3e}",
        app.view.scheme.label(),
        o.rank,
        o.free,
        o.condition_number,
        o.min_singular_value,
        o.noise_amplification
    ));
    let max = o
        .singular_values
        .iter()
        .cloned()
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let bars: Vec<Bar> = o
        .singular_values
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let v = (s / max).max(1e-18).log10();
            let bar = Bar::new(i as f64, v).width(0.7);
            if s / max < o.relative_threshold {
                bar.fill(Color32::from_rgb(220, 40, 40))
            } else {
                bar
            }
        })
        .collect();
    plot("singular")
        .y_axis_label("log₁₀ σ / σ_max")
        .height((ui.available_height() - 120.0).clamp(160.0, 360.0))
        .show(ui, |plot| {
            plot.bar_chart(
                BarChart::new("singular values", bars).color(scheme_colour(app.view.scheme)),
            );
            let t = o.relative_threshold.log10();
            plot.line(
                Line::new(
                    "threshold",
                    vec![[-0.5, t], [o.singular_values.len() as f64, t]],
                )
                .color(Color32::RED),
            );
        });
    ui.strong("Blind directions");
    if o.blind_directions.is_empty() {
        ui.label("none: every free parameter is observable");
    }
    for b in &o.blind_directions {
        ui.label(format!("• {}", b.name));
        ui.indent(&b.name, |ui| {
            ui.weak(crate::report::blind_sentence(app.view.scheme, &b.name));
        });
    }
    // Each direction on the machine: it moves along it (×M) and its ball-bar reading stays.
    let shown = crate::scene::shown_directions(&study, app.view.scheme);
    if !shown.is_empty() {
        ui.strong("On the machine (3D view)");
        ui.horizontal_wrapped(|ui| {
            let playing = app.play.blind.map(|(d, _)| d);
            for (k, d) in shown.iter().enumerate() {
                let label = d.name.trim_start_matches("blind: ");
                if ui.selectable_label(playing == Some(k), label).clicked() {
                    app.show_blind(if playing == Some(k) { None } else { Some(k) });
                }
            }
            if playing.is_some() && ui.button("stop").clicked() {
                app.show_blind(None);
            }
        });
        if let Some(w) = shown.iter().find_map(|d| d.sigma_um) {
            ui.weak(format!(
                "The weakest direction it sees: σ {w:.1} µm along it (residual σ over the smallest \
                 singular value above the threshold)."
            ));
        }
    }
}
