//! Fig. 7: the flatness heights and the parallelity profile of every scheme and the flatness and parallelity figures
//! beside the paper's, from [`crate::report::fig7`].

use egui_plot::{Line, Points};

use super::axes::{Mark, legend_row};
use super::{plot, scheme_colour, scheme_entries, scheme_width};
use crate::app::HexacalApp;
use crate::report::fmt_1m;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let fig = crate::report::fig7(&app.study);
    // Both plots share what is left above the table.
    let height = ((ui.available_height() - 230.0) / 2.0).clamp(120.0, 300.0);
    ui.label(
        "Fig. 7(a): flatness — the height of each point of the plane (µm) against the point, \
         relative to the reference point",
    );
    let schemes = || fig.schemes.iter().map(|s| s.scheme);
    legend_row(ui, &scheme_entries(schemes(), Mark::LineDots));
    plot("flatness")
        .x_axis_label("flatness point")
        // Every point numbered where there is room.
        .x_grid_spacer(|input| super::axes::linear(input, 28.0))
        .y_axis_label("height, µm")
        .height(height)
        .show(ui, |plot| {
            for s in &fig.schemes {
                let points: Vec<[f64; 2]> = s
                    .heights_um
                    .iter()
                    .enumerate()
                    .map(|(k, h)| [(k + 1) as f64, h[2]])
                    .collect();
                plot.line(
                    Line::new(s.scheme.label(), points.clone())
                        .color(scheme_colour(s.scheme))
                        .width(scheme_width(s.scheme, app.view.scheme)),
                );
                plot.points(
                    Points::new(s.scheme.label(), points)
                        .color(scheme_colour(s.scheme))
                        .radius(3.5),
                );
            }
        });
    ui.label("Fig. 7(b): parallelity — the Y deviation (µm) along the +X move (mm)");
    legend_row(ui, &scheme_entries(schemes(), Mark::Line));
    plot("parallelity")
        .x_axis_label("X, mm")
        .y_axis_label("Y deviation, µm")
        .height(height)
        .show(ui, |plot| {
            for s in &fig.schemes {
                plot.line(
                    Line::new(s.scheme.label(), s.profile_um.clone())
                        .color(scheme_colour(s.scheme))
                        .width(scheme_width(s.scheme, app.view.scheme)),
                );
            }
        });
    // A scheme a row: four columns of "this | paper" would not fit a narrow panel.
    egui::Grid::new("fig7").striped(true).show(ui, |ui| {
        for h in ["µm: this study | the paper", "flatness", "parallelity"] {
            ui.strong(h);
        }
        ui.end_row();
        for s in &fig.schemes {
            let paper = |p: Option<f64>| p.map_or("—".into(), fmt_1m);
            ui.label(s.scheme.label());
            ui.label(format!(
                "{} | {}",
                fmt_1m(s.flatness_um),
                paper(s.paper_flatness_um)
            ));
            ui.label(format!(
                "{} | {}",
                fmt_1m(s.parallelity_um),
                paper(s.paper_parallelity_um)
            ));
            ui.end_row();
        }
    });
}
