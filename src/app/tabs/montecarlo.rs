//! The Monte Carlo of the schemes as box plots: per scheme, a figure's distribution over random
//! truths (box 25–75 %, whiskers 5–95 %, the median marked), and Proposed over each
//! conventional scheme; the runs are computed off the UI thread on the study's machine, plan
//! and scenario ([`crate::study::montecarlo`]).

use egui_plot::{BoxElem, BoxPlot, BoxSpread};

use super::{plot, scheme_colour};
use crate::app::HexacalApp;
use crate::measurement::Scheme;
use crate::report::fmt_1;
use crate::study::montecarlo::FIGURES;

/// Run counts offered.
const RUNS: [usize; 4] = [20, 100, 200, 500];

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    if app.interactive {
        ui.horizontal_wrapped(|ui| {
            ui.label("random truths from the scenario's σ:");
            for n in RUNS {
                ui.selectable_value(&mut app.montecarlo_runs, n, format!("{n}"));
            }
            let busy = app.montecarlo_job.is_some();
            if ui
                .add_enabled(
                    !busy,
                    egui::Button::new(if busy { "running…" } else { "Run" }),
                )
                .clicked()
            {
                app.start_montecarlo();
            }
        });
        ui.horizontal_wrapped(|ui| {
            for (k, (name, _)) in FIGURES.iter().enumerate() {
                ui.selectable_value(
                    &mut app.montecarlo_figure,
                    k,
                    name.trim_end_matches("_um").replace('_', " "),
                );
            }
        });
    }
    let Some(mc) = app.montecarlo.clone() else {
        ui.label(
            "No Monte Carlo yet: choose a number of runs and Run (or `hexacal montecarlo`). Each \
             run draws a truth, set-up, jig and noise, and runs all four schemes.",
        );
        return;
    };
    let (name, _) = FIGURES[app.montecarlo_figure.min(FIGURES.len() - 1)];
    ui.label(format!(
        "{} runs from seed {} (σ ΔL {} µm, ΔQ {} µm, ΔP {} µm) · {}, µm: box 25–75 %, whiskers \
         5–95 %, line at the median",
        mc.runs.len(),
        mc.seed,
        mc.sigma_um[0],
        mc.sigma_um[1],
        mc.sigma_um[2],
        name.trim_end_matches("_um").replace('_', " ")
    ));
    let boxes: Vec<(Scheme, BoxElem)> = Scheme::ALL
        .into_iter()
        .enumerate()
        .filter_map(|(k, s)| {
            let d = mc.distribution(&format!("{}.{name}", s.key()))?;
            Some((
                s,
                BoxElem::new(
                    k as f64,
                    BoxSpread::new(d.p5, d.p25, d.median, d.p75, d.p95),
                )
                .name(s.label())
                .box_width(0.6)
                .fill(scheme_colour(s).gamma_multiply(0.4))
                .stroke(egui::Stroke::new(1.5, scheme_colour(s))),
            ))
        })
        .collect();
    let labels: Vec<&'static str> = Scheme::ALL.iter().map(|s| s.label()).collect();
    plot("montecarlo")
        .height((ui.available_height() - 150.0).clamp(160.0, 420.0))
        .x_axis_formatter(move |mark, _| {
            let k = mark.value.round();
            if (mark.value - k).abs() < 1e-6 && k >= 0.0 {
                labels
                    .get(k as usize)
                    .map(|s| s.to_string())
                    .unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_axis_label("µm")
        .show(ui, |plot| {
            for (s, b) in boxes {
                plot.box_plot(BoxPlot::new(s.label(), vec![b]).color(scheme_colour(s)));
            }
        });
    egui::Grid::new("montecarlo ratios")
        .striped(true)
        .show(ui, |ui| {
            ui.strong("Proposed ÷");
            ui.strong("median");
            ui.strong("5–95 %");
            ui.end_row();
            for other in [Scheme::ConvA, Scheme::ConvB] {
                let key = format!("proposed/{}.{}", other.key(), name.trim_end_matches("_um"));
                if let Some(d) = mc.distribution(&key) {
                    ui.label(other.label());
                    ui.label(format!("{:.2}", d.median));
                    ui.label(format!("{:.2} – {:.2}", d.p5, d.p95));
                    ui.end_row();
                }
            }
            ui.strong("µm");
            ui.strong("median");
            ui.strong("5–95 %");
            ui.end_row();
            for s in Scheme::ALL {
                if let Some(d) = mc.distribution(&format!("{}.{name}", s.key())) {
                    ui.label(s.label());
                    ui.label(fmt_1(d.median));
                    ui.label(format!("{} – {}", fmt_1(d.p5), fmt_1(d.p95)));
                    ui.end_row();
                }
            }
        });
}
