//! The identified parameters of the selected scheme at the selected iteration: bars with ±1σ
//! and the injected truth, from [`crate::report::parameter_table`].

use egui::Color32;
use egui_plot::{Bar, BarChart, Line, Points};

use super::{identification_or_say, legend, plot, scheme_colour};
use crate::app::HexacalApp;
use crate::model::params::PARAM_COUNT;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    let Some(id) = identification_or_say(&study, app.view.scheme, ui) else {
        return;
    };
    // Measured data has no truth: its scenario is the identified model itself.
    let truth = study.measured.is_none().then_some(&study.scenario.truth);
    let table = crate::report::parameter_table(id, app.iteration(), truth);
    ui.label(format!(
        "{} at iteration {}: identified (bars, ±1σ){}, µm",
        app.view.scheme.label(),
        table.iteration,
        if truth.is_some() {
            ", true injected values (red dots)"
        } else {
            "; measured data: no truth to show"
        }
    ));
    let names: Vec<String> = table.rows.iter().map(|r| r.name.clone()).collect();
    let bars: Vec<Bar> = table
        .rows
        .iter()
        .enumerate()
        .map(|(j, r)| Bar::new(j as f64, r.value_um).name(&r.name).width(0.7))
        .collect();
    plot("parameters")
        .legend(legend())
        .x_axis_formatter(move |mark, _| {
            let j = mark.value.round() as usize;
            if (mark.value - j as f64).abs() < 1e-6 && j < PARAM_COUNT {
                names.get(j).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .height(ui.available_height().min(420.0))
        .show(ui, |plot| {
            plot.bar_chart(BarChart::new("identified", bars).color(scheme_colour(app.view.scheme)));
            for (j, r) in table.rows.iter().enumerate() {
                if r.std_um > 0.0 {
                    let x = j as f64;
                    plot.line(
                        Line::new(
                            "±1σ",
                            vec![[x, r.value_um - r.std_um], [x, r.value_um + r.std_um]],
                        )
                        .color(Color32::BLACK)
                        .width(1.5),
                    );
                }
            }
            let t: Vec<[f64; 2]> = table
                .rows
                .iter()
                .enumerate()
                .filter_map(|(j, r)| Some([j as f64, r.true_um?]))
                .collect();
            plot.points(
                Points::new("true", t)
                    .radius(3.5)
                    .color(Color32::from_rgb(220, 30, 30)),
            );
        });
}
