//! The plan designer's tab: N tests picked by observability from every reachable bore × Z
//! level × A, B ([`crate::study::design`]), drawn on the jig plate from above (every candidate
//! bore, each chosen test as an arrow of its tool tilt, coloured by Z level), the index against
//! the number of tests, and each parameter's predicted σ beside the study's own plan's.

use egui::Color32;
use egui_plot::{Arrows, Bar, BarChart, Line, Points};

use super::axes::{Mark, legend_row};
use super::plot;
use crate::app::HexacalApp;
use crate::model::params::{PARAM_COUNT, param_name};
use crate::study::design::Criterion;

/// Colours of Z levels 1, 2, 3.
const LEVEL_COLOURS: [Color32; 3] = [
    Color32::from_rgb(30, 120, 200),
    Color32::from_rgb(230, 140, 20),
    Color32::from_rgb(170, 40, 150),
];

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    if app.interactive {
        ui.horizontal_wrapped(|ui| {
            ui.label("tests:");
            ui.add(egui::DragValue::new(&mut app.design_tests).range(1..=30));
            for (c, name) in [
                (Criterion::D, "D (log det)"),
                (Criterion::E, "E (σ min)"),
                (Criterion::Cond, "1/condition"),
            ] {
                ui.selectable_value(&mut app.design_criterion, c, name);
            }
            if ui.button("Design").clicked() {
                app.run_design();
            }
            if app.design.is_some() && ui.button("Save plan…").clicked() {
                app.push(crate::app::Command::OpenDialog(
                    crate::app::dialogs::DialogPurpose::SavePlan,
                ));
            }
        });
    }
    let Some(d) = app.design.clone() else {
        ui.label(
            "No design yet: choose the number of tests and the index, then Design (or `hexacal \
             plan design`). Every bore × Z level × A, B the machine reaches all round the circle \
             is a candidate.",
        );
        return;
    };
    let signed = |v: f64| format!("{v:.3}").replacen('-', "−", 1);
    ui.label(format!(
        "{} tests for {} from {} candidates · rank {} (this study's plan, {} tests: {}) · index \
         {} (theirs {})",
        d.chosen.len(),
        d.scheme.label(),
        d.candidates.len(),
        d.rank,
        app.study.plan.tests.len(),
        d.reference_rank,
        signed(d.criterion_final),
        signed(d.criterion_reference)
    ));
    let half = (ui.available_width() / 2.0 - 8.0).max(120.0);
    let height = ((ui.available_height() - 40.0) / 2.0).clamp(140.0, 320.0);
    ui.horizontal(|ui| {
        // The jig from above: candidate bores, and each chosen test's tilt as an arrow (the
        // tool axis's horizontal part, 10° drawn 40 mm), coloured by its Z level.
        let plan = &d.plan;
        let edge = plan.jig.size_mm / 2.0;
        ui.vertical(|ui| {
            let mut entries = vec![(Mark::Dot, Color32::GRAY, "bores".to_string())];
            entries.extend(
                LEVEL_COLOURS
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (Mark::Line, *c, format!("Z level {}", k + 1))),
            );
            ui.set_width(half);
            legend_row(ui, &entries);
            plot("design jig")
                .data_aspect(1.0)
                .include_x(-edge)
                .include_x(edge)
                .include_y(-edge)
                .include_y(edge)
                .width(half)
                .height(height)
                .show(ui, |p| {
                    let bores: Vec<[f64; 2]> = plan.jig.bores.iter().map(|b| b.xy_mm).collect();
                    p.points(Points::new("bores", bores).radius(5.0).color(Color32::GRAY));
                    for (k, colour) in LEVEL_COLOURS.iter().enumerate() {
                        let level = k as u32 + 1;
                        let (mut from, mut to) = (Vec::new(), Vec::new());
                        for t in plan.tests.iter().filter(|t| t.z_level == level) {
                            let Some(b) = plan.jig.bores.iter().find(|b| b.number == t.bore) else {
                                continue;
                            };
                            // A tilts the tool about X (its tip towards −Y for +A), B about Y.
                            let (dx, dy) = (t.b_deg * 4.0, -t.a_deg * 4.0);
                            from.push([b.xy_mm[0], b.xy_mm[1]]);
                            to.push([b.xy_mm[0] + dx, b.xy_mm[1] + dy]);
                        }
                        if !from.is_empty() {
                            p.arrows(
                                Arrows::new(format!("Z level {level}"), from, to)
                                    .color(*colour)
                                    .tip_length(8.0),
                            );
                        }
                    }
                });
        });
        // The index as the greedy start adds tests, the study's plan's beside it.
        let curve: Vec<[f64; 2]> = d
            .criterion_by_tests
            .iter()
            .enumerate()
            .map(|(k, v)| [(k + 1) as f64, *v])
            .collect();
        let n = curve.len() as f64;
        ui.vertical(|ui| {
            ui.set_width(half);
            legend_row(
                ui,
                &[
                    (
                        Mark::Line,
                        Color32::from_rgb(20, 90, 220),
                        "index, greedy".to_string(),
                    ),
                    (
                        Mark::Line,
                        Color32::from_gray(140),
                        "this study's plan".to_string(),
                    ),
                ],
            );
            plot("design index")
                .width(half)
                .height(height)
                .x_axis_label("tests")
                .show(ui, |p| {
                    p.line(Line::new("index, greedy", curve).color(Color32::from_rgb(20, 90, 220)));
                    p.line(
                        Line::new(
                            "this study's plan",
                            vec![
                                [1.0, d.criterion_reference],
                                [n.max(2.0), d.criterion_reference],
                            ],
                        )
                        .color(Color32::from_gray(140)),
                    );
                });
        });
    });
    ui.label("Predicted σ per µm of reading noise, µm: the design (blue) beside this study's plan (grey)");
    let bars = |values: &[f64], offset: f64, colour: Color32, name: &str| {
        BarChart::new(
            name,
            (0..PARAM_COUNT)
                .map(|i| {
                    Bar::new(i as f64 + offset, values[i].min(1e3))
                        .width(0.38)
                        .name(param_name(i))
                        .fill(colour)
                })
                .collect(),
        )
        .color(colour)
    };
    let names: Vec<String> = (0..PARAM_COUNT).map(param_name).collect();
    legend_row(
        ui,
        &[
            (
                Mark::FilledBar,
                Color32::from_rgb(20, 90, 220),
                "designed".to_string(),
            ),
            (
                Mark::FilledBar,
                Color32::from_gray(150),
                "this study's plan".to_string(),
            ),
        ],
    );
    plot("design sigma")
        .height((ui.available_height() - 30.0).clamp(120.0, 300.0))
        // Every other parameter named: a name is wider than one bar pair.
        .x_grid_spacer(|input| super::axes::linear(input, 44.0))
        .x_axis_formatter(move |mark, _| {
            let k = mark.value.round();
            if (mark.value - k).abs() < 1e-6 && k >= 0.0 {
                names.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .show(ui, |p| {
            p.bar_chart(bars(
                &d.sigma_um,
                -0.2,
                Color32::from_rgb(20, 90, 220),
                "designed",
            ));
            p.bar_chart(bars(
                &d.reference_sigma_um,
                0.2,
                Color32::from_gray(150),
                "this study's plan",
            ));
        });
}
