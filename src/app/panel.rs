//! The study panel: files, tests at a glance, scheme, iteration stepper, magnification,
//! layers, and the what-if scenario editor.

use super::{Command, HexacalApp, PlotTab};
use crate::measurement::Scheme;
use crate::measurement::plan::Direction;
use crate::scene::{IterationSel, MAGNIFICATION_RANGE, StrutColouring};

/// Title, status and errors.
pub fn top_bar(app: &mut HexacalApp, ui: &mut egui::Ui) {
    egui::Panel::top("top")
        .frame(super::style::panel_frame(ui.style()))
        .show_separator_line(false)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.heading("hexacal");
                let what = match &app.study.measured {
                    Some(m) => format!("measured: {}", m.source),
                    None => format!("scenario {}", app.study.scenario.name),
                };
                ui.label(format!(
                    "{} · {} · {what}",
                    app.study.machine.name, app.study.plan.name
                ));
                ui.separator();
                ui.label(format!(
                    "Test {} · {} · iteration {} of {}",
                    app.view.test,
                    app.view.scheme.label(),
                    app.iteration(),
                    app.iterations()
                ));
                ui.separator();
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    // In a page the API was chosen at start from what the browser has.
                    #[cfg(target_arch = "wasm32")]
                    ui.label(&app.drawn_with).on_hover_text(
                        "what the page draws with: WebGPU where the browser has it, else WebGL2",
                    );
                    if let Some(ms) = app.frame_times.quantile(0.5) {
                        ui.label(format!(
                            "frame {ms:.0} ms · 3D {:.1} ms",
                            app.viewport.draw_ms
                        ))
                        .on_hover_text(format!(
                            "median time between frames while the window repaints, and the time \
                         to record the 3D view's last redraw (drawn with {})",
                            app.drawn_with
                        ));
                    }
                    let demo = if app.play.demo { "Stop demo" } else { "Demo" };
                    if ui.button(demo).clicked() {
                        app.push(Command::ToggleDemo);
                    }
                    // The status and the error share this line, so that neither moves the
                    // window's layout when it appears: a long error is cut, whole on hover.
                    ui.with_layout(egui::Layout::left_to_right(egui::Align::Center), |ui| {
                        if let Some(e) = app.error.clone() {
                            if ui.small_button("dismiss").clicked() {
                                app.push(Command::DismissError);
                            }
                            ui.add(
                                egui::Label::new(
                                    egui::RichText::new(format!("Error: {e}"))
                                        .color(egui::Color32::from_rgb(190, 30, 30)),
                                )
                                .truncate(),
                            )
                            .on_hover_text(e);
                        } else if let Some(p) = app.worker.progress() {
                            // A measured study takes seconds: its stage, and a bar that moves
                            // only when a stage ends (no animation, see below).
                            ui.add(
                                egui::ProgressBar::new(p.fraction)
                                    .desired_width(160.0)
                                    .show_percentage(),
                            );
                            ui.add(egui::Label::new(format!("{}…", p.stage)).truncate());
                        } else if app.worker.busy() {
                            // No spinner: it repaints the window as fast as it can, which on a
                            // software rasteriser takes the cores from the study being computed.
                            ui.label("recomputing…");
                        } else if !app.status.is_empty() {
                            ui.add(egui::Label::new(&app.status).truncate());
                        }
                    });
                });
            });
        });
}

/// Circularity and centre deviation of every test's jig test under the scheme at the iteration
/// shown ([`crate::study::Study::test_figures`], what every view shows), computed once per
/// study, scheme and iteration.
pub(super) fn test_summary(app: &mut HexacalApp) -> Vec<super::TestSummary> {
    let key = (app.study_key(), app.view.scheme, app.view.iteration);
    if app.cache.summary.0 == Some(key) {
        return app.cache.summary.1.clone();
    }
    let rows: Vec<super::TestSummary> =
        match app.study.test_figures(app.view.scheme, app.view.iteration) {
            Ok(figures) => figures
                .into_iter()
                .map(|(name, f)| match f {
                    Some(f) => (name, f.circularity_um, f.center_deviation_um),
                    None => (name, f64::NAN, f64::NAN),
                })
                .collect(),
            Err(_) => app
                .study
                .plan
                .tests
                .iter()
                .map(|t| (t.name.clone(), f64::NAN, f64::NAN))
                .collect(),
        };
    app.cache.summary = (Some(key), rows.clone());
    rows
}

/// The selected test's circularity and centre deviation as the test list shows them, in words
/// (what the plots of the test say beside their own figures).
pub(super) fn selected_test_figures(app: &mut HexacalApp) -> String {
    let test = app.view.test.clone();
    let zero = app
        .study
        .plan
        .evaluation
        .positions
        .first()
        .cloned()
        .unwrap_or_else(|| "—".into());
    match test_summary(app).into_iter().find(|(n, _, _)| *n == test) {
        Some((_, circ, cd)) if circ.is_finite() => format!(
            "centre deviation {cd:.1} µm, circularity {circ:.1} µm (both directions, work offset zeroed at {zero})"
        ),
        _ => "no figures for this test".into(),
    }
}

/// The left panel.
pub fn study_panel(app: &mut HexacalApp, ui: &mut egui::Ui) {
    egui::ScrollArea::vertical().show(ui, |ui| {
        ui.collapsing("Files", |ui| {
            for (i, label) in ["Machine", "Plan", "Scenario", "Traces"].iter().enumerate() {
                ui.horizontal(|ui| {
                    ui.label(format!("{label}:"));
                    ui.add(
                        egui::TextEdit::singleline(&mut app.paths[i])
                            .hint_text(if i == 3 { "none: simulated" } else { "built-in" })
                            .desired_width(160.0),
                    );
                    let what = ["machine file", "test plan", "scenario", "measurement folder"][i];
                    if ui
                        .button("…")
                        .on_hover_text(format!("choose the {what}"))
                        .clicked()
                    {
                        app.push(Command::OpenDialog(super::dialogs::DialogPurpose::Open(i)));
                    }
                });
            }
            ui.horizontal(|ui| {
                if ui.button("Open").clicked() {
                    app.push(Command::OpenFiles);
                }
                if ui.button("Built-ins").clicked() {
                    app.push(Command::BuiltIns);
                }
                if ui.button("Save scenario…").clicked() {
                    app.push(Command::SaveScenario);
                }
            });
            ui.horizontal(|ui| {
                if ui
                    .add_enabled(app.report_job.is_none(), egui::Button::new("Export report…"))
                    .on_hover_text("the calibration report: one printable HTML file with every plot and table")
                    .clicked()
                {
                    app.push(Command::ExportReport);
                }
                if ui
                    .button("Certificate…")
                    .on_hover_text("the report's certificate fields and tolerances (TOML, as report --meta)")
                    .clicked()
                {
                    app.push(Command::OpenDialog(super::dialogs::DialogPurpose::Certificate));
                }
            });
            if let Some((path, _)) = &app.report_meta {
                let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
                ui.label(format!("certificate: {name}"));
            }
            ui.label("Or drop machine, plan or scenario files, or a measurement folder, on the window.");
        });
        section_gap(ui);
        ui.strong("Scheme");
        ui.horizontal_wrapped(|ui| {
            for (k, s) in Scheme::ALL.iter().enumerate() {
                let r = ui.selectable_label(app.view.scheme == *s, format!("{} {}", k + 1, s.label()));
                if r.clicked() {
                    app.push(Command::SelectScheme(*s));
                }
            }
        });
        section_gap(ui);
        ui.strong("Iteration");
        ui.horizontal(|ui| {
            if ui.button("<").on_hover_text("previous (left arrow)").clicked() {
                app.push(Command::StepIteration(-1));
            }
            let n = app.iterations();
            let mut i = app.iteration();
            let slider = ui.add_enabled(
                n > 0,
                egui::Slider::new(&mut i, 0..=n.max(1)).integer().text("step"),
            );
            if slider.changed() {
                app.push(Command::SetIteration(if i >= n {
                    IterationSel::Last
                } else {
                    IterationSel::Index(i)
                }));
            }
            if ui.button(">").on_hover_text("next (right arrow)").clicked() {
                app.push(Command::StepIteration(1));
            }
            let play = if app.play.playing { "Pause" } else { "Play" };
            if ui.button(play).on_hover_text("space").clicked() {
                app.push(Command::TogglePlay);
            }
        });
        ui.label(format!("iteration {} of {}", app.iteration(), app.iterations()));
        if app.iteration_is_weighted() {
            ui.label("the step weighted by the uncertainty budget")
                .on_hover_text(
                    "generalised least squares from the ordinary solution: a test's set-up errors \
                     weigh as what they are, so the residual can grow while the parameters come \
                     nearer the truth",
                );
        }
        section_gap(ui);
        ui.strong("Magnification");
        ui.add(
            egui::Slider::new(
                &mut app.view.magnification,
                MAGNIFICATION_RANGE.0..=MAGNIFICATION_RANGE.1,
            )
            .logarithmic(true)
            .prefix("×")
            .text("errors"),
        );
        ui.horizontal(|ui| {
            ui.label("Trace:");
            ui.selectable_value(&mut app.view.direction, Direction::Ccw, "CCW");
            ui.selectable_value(&mut app.view.direction, Direction::Cw, "CW");
            ui.separator();
            ui.checkbox(&mut app.play.playing_motion, "move round the circle");
        });
        ui.add(egui::Slider::new(&mut app.view.angle_deg, 0.0..=360.0).text("angle °"));
        section_gap(ui);
        ui.strong("Tests");
        ui.label(
            egui::RichText::new(format!(
                "jig test with {} at iteration {}, work offset zeroed at {}",
                app.view.scheme.label(),
                app.iteration(),
                app.study
                    .plan
                    .evaluation
                    .positions
                    .first()
                    .map_or("—", String::as_str)
            ))
            .small(),
        );
        let summary = test_summary(app);
        // No stripes: fifteen blended row-wide fills cost more than all the text in the panel.
        egui::Grid::new("tests").show(ui, |ui| {
            ui.label("");
            ui.label("circularity, µm");
            ui.label("centre dev., µm");
            ui.end_row();
            for (name, circ, cd) in summary {
                let selected = name == app.view.test;
                if ui.selectable_label(selected, format!("test {name}")).clicked() {
                    app.push(Command::SelectTest(name.clone()));
                }
                ui.label(format!("{circ:.1}"));
                ui.label(format!("{cd:.1}"));
                ui.end_row();
            }
        });
        section_gap(ui);
        ui.collapsing("Layers", |ui| {
            let l = &mut app.view.layers;
            ui.checkbox(&mut l.machine, "machine");
            ui.checkbox(&mut l.jig, "table, jig and balls");
            ui.checkbox(&mut l.ballbar, "ball bar");
            ui.checkbox(&mut l.reference_circle, "reference circle");
            ui.checkbox(&mut l.trajectory, "jig test with this model");
            ui.checkbox(&mut l.predicted, "model prediction of the calibration trace");
            ui.checkbox(&mut l.measured, "calibration trace");
            ui.checkbox(&mut l.centre_arrow, "centre deviation arrow");
            ui.checkbox(&mut l.base_corrections, "base-joint corrections");
            ui.checkbox(&mut l.workspace, "workspace accuracy map");
            ui.checkbox(&mut l.triad, "axis triad");
            ui.checkbox(&mut l.scale_bar, "scale bar");
            ui.checkbox(&mut l.labels, "labels");
            ui.horizontal(|ui| {
                ui.label("struts by");
                ui.selectable_value(&mut app.view.colouring, StrutColouring::StrokeUse, "stroke use");
                ui.selectable_value(&mut app.view.colouring, StrutColouring::LengthError, "|ΔL|");
            });
        });
        ui.collapsing("Scenario (what-if)", |ui| what_if(app, ui));
        section_gap(ui);
        ui.small("Keys: Left/Right iteration · Up/Down test · Space play · 1-4 scheme · F frame · S snapshot");
        if app.tab == PlotTab::Polar {
            ui.small("Drag to orbit, right-drag to pan, wheel to zoom; hover struts and joints.");
        }
    });
}

pub(super) fn save_scenario(app: &mut HexacalApp, path: &std::path::Path) {
    if path.exists() {
        app.error = Some(format!("{}: file exists; not overwritten", path.display()));
        return;
    }
    match app.study.scenario.to_toml() {
        Ok(text) => match std::fs::write(path, text) {
            Ok(()) => app.status = format!("saved {}", path.display()),
            Err(e) => app.error = Some(format!("{}: {e}", path.display())),
        },
        Err(e) => app.error = Some(format!("scenario: {e}")),
    }
}

/// Every injected error of the scenario, editable; a change recomputes the study off the UI
/// thread.
fn what_if(app: &mut HexacalApp, ui: &mut egui::Ui) {
    if app.study.measured.is_some() {
        ui.label("A measured study has no scenario to edit: its truth is unknown, and what it predicts comes from the identified model.");
        return;
    }
    let edited = app.inputs.scenario_override.is_some();
    if ui
        .add_enabled(edited, egui::Button::new("Reset what-if"))
        .on_hover_text("back to the scenario file (or the built-in scenario)")
        .clicked()
    {
        app.push(Command::ResetWhatIf);
    }
    let study_scenario = app.study.scenario.clone();
    let s = app.scenario_edit.get_or_insert(study_scenario);
    let mut changed = false;
    let mut um = |ui: &mut egui::Ui, v: &mut f64, range: std::ops::RangeInclusive<f64>| {
        let mut x = *v * 1e3;
        let r = ui.add(
            egui::DragValue::new(&mut x)
                .speed(1.0)
                .range(range)
                .suffix(" µm"),
        );
        if r.changed() {
            *v = x * 1e-3;
            changed = true;
        }
    };
    ui.label("True ΔL");
    egui::Grid::new("dl").show(ui, |ui| {
        for i in 0..6 {
            ui.label(format!("dL{}", i + 1));
            um(ui, &mut s.truth.dl_mm[i], -2000.0..=2000.0);
            if i % 2 == 1 {
                ui.end_row();
            }
        }
    });
    ui.label("True ΔQ (x, y, z)");
    egui::Grid::new("dq").show(ui, |ui| {
        for i in 0..6 {
            ui.label(format!("dQ{}", i + 1));
            for k in 0..3 {
                um(ui, &mut s.truth.dq_mm[i][k], -2000.0..=2000.0);
            }
            ui.end_row();
        }
    });
    ui.label("Unmodelled ΔP (x, y, z)");
    egui::Grid::new("dp").show(ui, |ui| {
        for i in 0..6 {
            ui.label(format!("dP{}", i + 1));
            for k in 0..3 {
                um(ui, &mut s.platform_errors.dp_mm[i][k], -500.0..=500.0);
            }
            ui.end_row();
        }
    });
    let mut plain = |ui: &mut egui::Ui, label: &str, v: &mut f64, max: f64| {
        ui.horizontal(|ui| {
            ui.label(label);
            if ui
                .add(
                    egui::DragValue::new(v)
                        .speed(0.05)
                        .range(0.0..=max)
                        .suffix(" µm"),
                )
                .changed()
            {
                changed = true;
            }
        });
    };
    plain(ui, "ball-bar noise σ", &mut s.ballbar.noise_sigma_um, 50.0);
    plain(ui, "resolution", &mut s.ballbar.resolution_um, 10.0);
    plain(ui, "bar length error", &mut s.ballbar.length_error_um, 50.0);
    plain(
        ui,
        "fixed-ball shift σ (Conv)",
        &mut s.setup.fixed_ball_shift_sigma_um,
        500.0,
    );
    plain(
        ui,
        "moving-ball offset σ (Conv)",
        &mut s.setup.moving_ball_offset_sigma_um,
        500.0,
    );
    plain(
        ui,
        "set-up measurement (Conv-B)",
        &mut s.setup.measurement_uncertainty_um,
        100.0,
    );
    for holder in ["short", "long"] {
        if let Some(v) = s.jig_repeatability_um.get_mut(holder) {
            plain(ui, &format!("jig repeatability, {holder} holder"), v, 100.0);
        }
    }
    ui.horizontal(|ui| {
        ui.label("seed");
        if ui.add(egui::DragValue::new(&mut s.seed)).changed() {
            changed = true;
        }
    });
    if changed {
        let scenario = Box::new(s.clone());
        app.push(Command::WhatIf(scenario));
    }
}

/// Space between the panel's sections. Not a separator line: a thin feathered line is many
/// narrow triangles, which a software rasteriser sets up and shades block by block each frame.
pub(crate) fn section_gap(ui: &mut egui::Ui) {
    ui.add_space(10.0);
}
