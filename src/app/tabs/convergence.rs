//! RMS residual per iteration for every scheme, the selected iteration marked.

use egui_plot::{Line, Points};

use super::{legend, plot, scheme_colour};
use crate::app::HexacalApp;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    ui.label(
        "RMS residual per iteration (log₁₀ µm); the selected iteration is marked. Each scheme's \
         last step weighs the samples by the uncertainty budget: its residual is the ordinary \
         fit's or larger, its parameters nearer the truth.",
    );
    let study = app.study.clone();
    let current = app.iteration();
    plot("convergence")
        .legend(legend())
        .x_axis_label("iteration")
        .y_axis_label("log₁₀ RMS residual, µm")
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
