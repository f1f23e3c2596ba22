//! Fig. 7: the parallelity profile of every scheme and the flatness and parallelity figures
//! beside the paper's, from [`crate::report::fig7`].

use egui_plot::Line;

use super::{legend, plot, scheme_colour};
use crate::app::HexacalApp;
use crate::report::fmt_1;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let fig = crate::report::fig7(&app.study);
    ui.label(
        "Fig. 7: parallelity along +X (µm against X, mm) and flatness (max − min of 8 points)",
    );
    plot("parallelity")
        .legend(legend())
        .x_axis_label("X, mm")
        .y_axis_label("Y deviation, µm")
        .height(ui.available_height().min(300.0))
        .show(ui, |plot| {
            for s in &fig.schemes {
                plot.line(
                    Line::new(s.scheme.label(), s.profile_um.clone())
                        .color(scheme_colour(s.scheme))
                        .width(if s.scheme == app.view.scheme {
                            3.0
                        } else {
                            1.5
                        }),
                );
            }
        });
    egui::Grid::new("fig7").show(ui, |ui| {
        ui.label("µm: this study | the paper");
        for s in &fig.schemes {
            ui.label(s.scheme.label());
        }
        ui.end_row();
        ui.label("flatness");
        for s in &fig.schemes {
            let paper = s.paper_flatness_um.map_or("—".into(), fmt_1);
            ui.label(format!("{} | {paper}", fmt_1(s.flatness_um)));
        }
        ui.end_row();
        ui.label("parallelity");
        for s in &fig.schemes {
            let paper = s.paper_parallelity_um.map_or("—".into(), fmt_1);
            ui.label(format!("{} | {paper}", fmt_1(s.parallelity_um)));
        }
        ui.end_row();
    });
}
