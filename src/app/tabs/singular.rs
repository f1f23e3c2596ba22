//! Singular values of the selected scheme against the rank threshold, and its blind
//! directions named in parameter terms.

use egui::Color32;
use egui_plot::{Bar, BarChart, Line};

use super::axes::{Mark, legend_row, log_y, power_label};
use super::{identification_or_say, plot, scheme_colour};
use crate::app::HexacalApp;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    let Some(id) = identification_or_say(&study, app.view.scheme, ui) else {
        return;
    };
    let o = &id.observability;
    ui.label(format!(
        "{}: rank {} of {} · condition number {} · σ_min {} · noise amplification σ_min²/σ_max {}",
        app.view.scheme.label(),
        o.rank,
        o.free,
        readable(o.condition_number),
        readable(o.min_singular_value),
        readable(o.noise_amplification)
    ));
    let max = o
        .singular_values
        .iter()
        .cloned()
        .fold(0.0f64, f64::max)
        .max(1e-300);
    // Bars rise from below the smallest value: the taller, the better the direction is seen.
    let logs: Vec<f64> = o
        .singular_values
        .iter()
        .map(|s| (s / max).max(1e-18).log10())
        .collect();
    let floor = (logs
        .iter()
        .copied()
        .fold(0.0f64, f64::min)
        .min(o.relative_threshold.log10()))
    .floor()
        - 0.5;
    let bars: Vec<Bar> = o
        .singular_values
        .iter()
        .zip(&logs)
        .enumerate()
        .map(|(i, (s, v))| {
            let bar = Bar::new((i + 1) as f64, v - floor)
                .base_offset(floor)
                .width(0.7);
            if s / max < o.relative_threshold {
                bar.fill(Color32::from_rgb(220, 40, 40))
            } else {
                bar
            }
        })
        .collect();
    let colour = scheme_colour(app.view.scheme);
    legend_row(
        ui,
        &[
            (Mark::Bar, colour, "singular value, σ / σ_max".into()),
            (
                Mark::FilledBar,
                Color32::from_rgb(220, 40, 40),
                "below the threshold: blind".into(),
            ),
            (Mark::Line, Color32::RED, "rank threshold".into()),
        ],
    );
    plot("singular")
        .x_axis_label("singular value, largest first")
        .x_grid_spacer(super::axes::integers_x)
        .y_axis_label("σ / σ_max (log scale)")
        .y_grid_spacer(log_y)
        .y_axis_formatter(power_label)
        .height((ui.available_height() - 120.0).clamp(160.0, 360.0))
        .show(ui, |plot| {
            plot.bar_chart(
                BarChart::new("singular values", bars).color(scheme_colour(app.view.scheme)),
            );
            let t = o.relative_threshold.log10();
            plot.line(
                Line::new(
                    "threshold",
                    vec![[0.5, t], [o.singular_values.len() as f64 + 0.5, t]],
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
    // Buttons of the window: an exported image has none.
    if !shown.is_empty() && app.interactive {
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

/// A figure as a person writes it: 996, 0.141, 1.4 × 10⁻⁴.
fn readable(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if (-2..4).contains(&e) {
        let decimals = (2 - e).max(0) as usize;
        return format!("{v:.decimals$}");
    }
    let m = v / 10f64.powi(e);
    let exponent = super::axes::power_label(
        egui_plot::GridMark {
            value: f64::from(e),
            step_size: 1.0,
        },
        &(0.0..=1.0),
    );
    format!("{m:.1} × {exponent}")
}
