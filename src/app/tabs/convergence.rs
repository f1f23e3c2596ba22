//! RMS residual per iteration for every scheme on a log scale in µm, the selected iteration
//! marked.

use egui_plot::{Line, Points};

use super::axes::{Mark, legend_row, log_label, log_y};
use super::{plot, scheme_colour, scheme_entries};
use crate::app::HexacalApp;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    ui.label(
        "RMS residual per iteration, µm on a log scale; the selected iteration is marked. Each \
         scheme's last step weighs the samples by the uncertainty budget: its residual is the \
         ordinary fit's or larger, its parameters nearer the truth.",
    );
    ui.label(
        "A residual is how well a scheme's model fits its own tests, not how accurate the \
         machine is: Proposed's tests span heights and orientations the conventional schemes \
         never measure, so its residual keeps more of each test's set-up error and ends higher. \
         Table III and the workspace map show the accuracy.",
    );
    let study = app.study.clone();
    let current = app.iteration();
    let identified = study
        .results
        .iter()
        .filter(|r| r.identification.is_some())
        .map(|r| r.scheme);
    let mut entries = scheme_entries(identified, Mark::Line);
    entries.push((
        Mark::Dot,
        scheme_colour(app.view.scheme),
        "the selected iteration".into(),
    ));
    legend_row(ui, &entries);
    plot("convergence")
        .x_axis_label("iteration")
        .x_grid_spacer(super::axes::integers_x)
        .y_axis_label("RMS residual, µm (log scale)")
        .y_grid_spacer(log_y)
        .y_axis_formatter(log_label)
        .height(ui.available_height().min(420.0))
        .show(ui, |plot| {
            for r in &study.results {
                let Some(id) = &r.identification else {
                    continue;
                };
                let pts: Vec<[f64; 2]> = id
                    .history
                    .iter()
                    .map(|h| [h.iteration as f64, h.rms_um.max(1e-6).log10()])
                    .collect();
                plot.line(
                    Line::new(r.scheme.label(), pts.clone())
                        .color(scheme_colour(r.scheme))
                        .width(2.0),
                );
                if r.scheme == app.view.scheme
                    && let Some(p) = pts.get(current)
                {
                    plot.points(
                        Points::new("selected", vec![*p])
                            .radius(6.0)
                            .color(scheme_colour(r.scheme)),
                    );
                }
            }
        });
}
