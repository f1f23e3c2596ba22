//! The identified parameters of the selected scheme at the selected iteration, one labelled
//! row each: bars with ±1σ, the injected truth and its observable part (what the scheme can
//! recover; the difference lies along the blind directions), and the correlation matrix as a
//! heat map. From [`crate::report::parameter_table`].

use egui::Color32;
use egui_plot::{Bar, BarChart, Line, MarkerShape, Points};

use super::axes::{Mark, legend_row};
use super::{identification_or_say, plot, scheme_colour};
use crate::app::HexacalApp;
use crate::model::params::PARAM_COUNT;

/// The injected truth's dots.
const TRUE_COLOUR: Color32 = Color32::from_rgb(220, 30, 30);

/// The row of parameter `j`, the first at the top.
fn row_y(j: usize) -> f64 {
    (PARAM_COUNT - 1 - j) as f64
}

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
            "; injected truth (red dots) and its observable part (diamonds)"
        } else {
            "; measured data: no truth to show"
        }
    ));
    ui.label(crate::report::budget_summary(&id.uncertainty));
    if let Some(w) = &table.warning {
        ui.colored_label(ui.visuals().warn_fg_color, format!("⚠ {w}"));
    }
    if truth.is_some() && !id.observability.blind_directions.is_empty() {
        ui.label(
            "The identified values converge to the diamonds, not the dots: the difference is the truth's component along the blind directions, which no measurement of this scheme sees.",
        );
    }
    // Every row named, left of everything drawn (the axis would drop most labels as too dense).
    let left = table
        .rows
        .iter()
        .flat_map(|r| {
            [
                Some(r.value_um - r.std_um),
                r.true_um,
                r.observable_true_um,
                Some(0.0),
            ]
        })
        .flatten()
        .fold(0.0f64, f64::min);
    let right = table
        .rows
        .iter()
        .flat_map(|r| [Some(r.value_um + r.std_um), r.true_um, r.observable_true_um])
        .flatten()
        .fold(0.0f64, f64::max);
    // The names take the left 62 px of the plot, whatever its width: the range is widened by
    // that much, so that no name is clipped at the plot's edge.
    let label_px = 62.0;
    let width = f64::from(ui.available_width()).max(240.0);
    let range = (right - left).max(1e-3) / (1.0 - label_px / width);
    let name_x = left - range * 4.0 / width;
    let names_left = left - range * label_px / width;
    let bars: Vec<Bar> = table
        .rows
        .iter()
        .enumerate()
        .map(|(j, r)| Bar::new(row_y(j), r.value_um).name(&r.name).width(0.7))
        .collect();
    // The ±1σ bars in the strong text colour: they read on a dark theme as on a light one.
    let strong = ui.visuals().strong_text_color();
    let panel = ui.visuals().panel_fill;
    let mut entries = vec![
        (
            Mark::Bar,
            scheme_colour(app.view.scheme),
            "identified".to_string(),
        ),
        (Mark::Whisker, strong, "±1σ".to_string()),
    ];
    if truth.is_some() {
        entries.push((Mark::Dot, TRUE_COLOUR, "injected truth".to_string()));
        entries.push((
            Mark::HollowDiamond,
            strong,
            "its observable part".to_string(),
        ));
    }
    legend_row(ui, &entries);
    plot("parameters")
        // Rows are named by text beside them: a horizontal grid line would strike through it.
        .show_grid([true, false])
        .show_y(false)
        .y_axis_formatter(|_, _| String::new())
        .x_axis_label("µm")
        .include_x(names_left)
        .height((ui.available_height() - 40.0).clamp(240.0, 560.0))
        .show(ui, |plot| {
            // The names' column on the panel's own colour: no grid line runs through a name.
            let (top, bottom) = (PARAM_COUNT as f64, -1.0);
            let column_right = left - range * 2.0 / width;
            plot.polygon(
                egui_plot::Polygon::new(
                    "",
                    vec![
                        [names_left, bottom],
                        [column_right, bottom],
                        [column_right, top],
                        [names_left, top],
                    ],
                )
                .fill_color(panel)
                .stroke(egui::Stroke::NONE)
                .allow_hover(false),
            );
            for (j, r) in table.rows.iter().enumerate() {
                plot.text(
                    egui_plot::Text::new(
                        "",
                        egui_plot::PlotPoint::new(name_x, row_y(j)),
                        egui::RichText::new(&r.name).size(11.0),
                    )
                    .anchor(egui::Align2::RIGHT_CENTER)
                    .color(strong)
                    .allow_hover(false),
                );
            }
            plot.bar_chart(
                BarChart::new("identified", bars)
                    .horizontal()
                    .color(scheme_colour(app.view.scheme)),
            );
            for (j, r) in table.rows.iter().enumerate() {
                if r.std_um > 0.0 {
                    let y = row_y(j);
                    plot.line(
                        Line::new(
                            "±1σ",
                            vec![[r.value_um - r.std_um, y], [r.value_um + r.std_um, y]],
                        )
                        .color(strong)
                        .width(1.5),
                    );
                }
            }
            let points = |get: fn(&crate::report::ParameterRow) -> Option<f64>| -> Vec<[f64; 2]> {
                table
                    .rows
                    .iter()
                    .enumerate()
                    .filter_map(|(j, r)| Some([get(r)?, row_y(j)]))
                    .collect()
            };
            plot.points(
                Points::new("true", points(|r| r.true_um))
                    .radius(3.5)
                    .color(TRUE_COLOUR),
            );
            plot.points(
                Points::new(
                    "observable part of the truth",
                    points(|r| r.observable_true_um),
                )
                .shape(MarkerShape::Diamond)
                .radius(4.5)
                .filled(false)
                .color(strong),
            );
        });
    // An exported image shows no control to open.
    if app.interactive {
        egui::CollapsingHeader::new("Correlations (heat map)")
            .default_open(false)
            .show(ui, |ui| correlation_heat_map(ui, &table));
    }
}

/// The correlation matrix at the solution, one cell a pair, blue −1 … red +1.
fn correlation_heat_map(ui: &mut egui::Ui, table: &crate::report::ParameterTable) {
    ui.label("Correlations at the solution (blue −1, white 0, red +1; hover a cell):");
    let n = table.correlation.len();
    let cell = ((ui.available_width() - 8.0) / n.max(1) as f32).clamp(3.0, 9.0);
    let (rect, response) = ui.allocate_exact_size(
        egui::vec2(cell * n as f32, cell * n as f32),
        egui::Sense::hover(),
    );
    let painter = ui.painter_at(rect);
    for (i, row) in table.correlation.iter().enumerate() {
        for (j, c) in row.iter().enumerate() {
            let c = c.clamp(-1.0, 1.0) as f32;
            let fade = |v: f32| (255.0 * (1.0 - v.abs())) as u8;
            let colour = if c >= 0.0 {
                Color32::from_rgb(255, fade(c), fade(c))
            } else {
                Color32::from_rgb(fade(c), fade(c), 255)
            };
            let min = rect.min + egui::vec2(j as f32 * cell, i as f32 * cell);
            painter.rect_filled(
                egui::Rect::from_min_size(min, egui::vec2(cell, cell)),
                0.0,
                colour,
            );
        }
    }
    if let Some(pos) = response.hover_pos() {
        let j = ((pos.x - rect.min.x) / cell) as usize;
        let i = ((pos.y - rect.min.y) / cell) as usize;
        if let (Some(a), Some(b), Some(c)) = (
            table.rows.get(i),
            table.rows.get(j),
            table.correlation.get(i).and_then(|r| r.get(j)),
        ) {
            response.on_hover_text(format!("{} · {}: {c:+.3}", a.name, b.name));
        }
    }
}
