//! The polar error plot of the selected test (Fig. 6): the jig test in both directions with
//! the iteration's model, and optionally the calibration trace and the model's prediction.

use egui::Color32;
use egui_plot::HoverPosition;

use super::axes::{Mark, legend_row};
use super::{division_um, plot, scheme_entries, simplify_polyline};
use crate::app::HexacalApp;
use crate::app::curves::Curve;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let traces = app.traces();
    let schemes = app.polar_schemes.then(|| app.scheme_traces());
    if app.interactive {
        controls(app, ui);
    }
    let with_calibration = app.polar_calibration && schemes.is_none();
    let one_scale = app.polar_one_scale.then(|| app.uncalibrated_peak_um());
    let peak = match &schemes {
        Some(s) => s
            .iter()
            .flat_map(|(_, v)| &v.measured_um)
            .fold(0.0f64, |a, x| a.max(x.abs())),
        None => traces
            .iter()
            .flat_map(|(_, v)| {
                let predicted: &[f64] = if with_calibration {
                    &v.predicted_um
                } else {
                    &[]
                };
                let calibration: &[f64] = if with_calibration {
                    &v.calibration_um
                } else {
                    &[]
                };
                v.measured_um.iter().chain(predicted).chain(calibration)
            })
            .fold(0.0f64, |a, x| a.max(x.abs())),
    };
    // At one scale, stepping the iterations shows the error shrink instead of being rescaled.
    let div = app
        .polar_division_um
        .unwrap_or_else(|| division_um(one_scale.map_or(peak, |p| p.max(peak))));
    // The reference circle sits four divisions out, so that −4 div still plots inside.
    let r0 = 5.0 * div;
    ui.label(match &schemes {
        Some(_) => format!(
            "Test {} · the four schemes' jig tests (CCW, last iteration), as Fig. 6 — {div} µm \
             per division, reference circle at the bold ring",
            app.view.test
        ),
        None => format!(
            "Test {} · {} · iteration {} — {div} µm per division, reference circle at the bold \
             ring",
            app.view.test,
            app.view.scheme.label(),
            app.iteration()
        ),
    });
    if schemes.is_none() {
        ui.label(crate::app::panel::selected_test_figures(app));
    }
    if peak > 4.0 * div {
        ui.colored_label(
            ui.visuals().warn_fg_color,
            format!(
                "The trace reaches {:.1} µm: beyond the outer ring at this scale.",
                peak
            ),
        );
    }
    // 72 chords keep the outer ring within a fifth of a pixel of a circle on a plot of a few
    // hundred pixels; every vertex more is triangles a software rasteriser sets up each frame.
    let gpu = app.viewport.curve_gpu();
    // The reference ring in the strong text colour: it reads on a dark theme as on a light one.
    let strong = ui.visuals().strong_text_color();
    let ring = |r: f64| -> Vec<[f64; 2]> {
        (0..=72)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 72.0;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    };
    // The rings reach nine divisions out; egui_plot adds a margin. A trace is drawn through
    // the fewest of its points that keep it within a quarter of a pixel of every sample: a
    // software rasteriser pays for each short segment it sets up.
    // The legend row above the plot takes a line.
    let height = (ui.available_height() - 24.0).clamp(120.0, 520.0);
    let px_per_um = ui.available_width().min(height) / (22.0 * 1.1 * div as f32);
    let tolerance_um = 0.25 / f64::from(px_per_um.max(1e-6));
    let trace_points = |theta: &[f64], d: &[f64]| -> Vec<[f64; 2]> {
        let points: Vec<[f64; 2]> = theta
            .iter()
            .zip(d)
            .map(|(t, d)| [(r0 + d) * t.cos(), (r0 + d) * t.sin()])
            .collect();
        simplify_polyline(&points, tolerance_um)
    };
    let selected = app.view.scheme;
    let label_px = polar_label_px(ui.available_width());
    let labels = ring_labels(div);
    let ccw = Color32::from_rgb(20, 90, 230);
    let cw = Color32::from_rgb(30, 160, 70);
    let prediction = Color32::from_rgb(240, 110, 10);
    let calibration = Color32::from_rgb(130, 20, 150);
    let entries = match &schemes {
        Some(s) => scheme_entries(s.iter().map(|(s, _)| *s), Mark::Line),
        None => {
            let mut e = vec![
                (Mark::Line, ccw, "jig test, CCW".to_string()),
                (Mark::Line, cw, "jig test, CW".to_string()),
            ];
            if with_calibration {
                e.push((Mark::Line, calibration, "calibration trace".to_string()));
                e.push((
                    Mark::Line,
                    prediction,
                    "the model's prediction of it".to_string(),
                ));
            }
            e
        }
    };
    legend_row(ui, &entries);
    let response = plot("polar")
        .data_aspect(1.0)
        .show_axes(false)
        .show_grid(false)
        // In the plot's own terms, the angle and the deviation, not the plotted x and y.
        .label_formatter(move |pos| {
            let (name, p) = match pos {
                HoverPosition::NearDataPoint {
                    plot_name,
                    position,
                    ..
                } => (*plot_name, position),
                HoverPosition::Elsewhere { position } => ("", position),
            };
            let (angle, deviation) = polar_readout([p.x, p.y], r0);
            let at = format!("{angle:.1}°, {deviation:+.2} µm");
            Some(if name.is_empty() {
                at
            } else {
                format!("{name}\n{at}")
            })
        })
        .height(height)
        // Room for the angle labels outside the outer ring.
        .include_x(11.0 * div)
        .include_x(-11.0 * div)
        .include_y(11.0 * div)
        .include_y(-11.0 * div)
        .show(ui, |plot| {
            for k in 1..=9 {
                let r = f64::from(k) * div;
                let (w, c) = if k == 5 {
                    (1.8, strong)
                } else {
                    (0.6, Color32::from_gray(190))
                };
                plot.add(
                    Curve::new("", ring(r), gpu.clone())
                        .width(w)
                        .color(c)
                        .allow_hover(false),
                );
            }
            if let Some(schemes) = &schemes {
                for (scheme, v) in schemes.iter() {
                    plot.add(
                        Curve::new(
                            scheme.label(),
                            trace_points(&v.theta, &v.measured_um),
                            gpu.clone(),
                        )
                        .width(super::scheme_width(*scheme, selected))
                        .color(super::scheme_colour(*scheme)),
                    );
                }
                return;
            }
            for (d, v) in traces.iter() {
                let (name, colour) = match d {
                    crate::measurement::plan::Direction::Ccw => {
                        ("jig test with this model, CCW", ccw)
                    }
                    crate::measurement::plan::Direction::Cw => ("jig test with this model, CW", cw),
                };
                plot.add(
                    Curve::new(name, trace_points(&v.theta, &v.measured_um), gpu.clone())
                        // CCW is drawn first and wider: where the directions coincide it shows
                        // as CW's border instead of vanishing under it.
                        .width(match d {
                            crate::measurement::plan::Direction::Ccw => 4.0,
                            crate::measurement::plan::Direction::Cw => 1.8,
                        })
                        .color(colour),
                );
                // One legend entry for both directions of the same colour.
                if !v.predicted_um.is_empty() && with_calibration {
                    plot.add(
                        Curve::new(
                            "model prediction of the calibration trace",
                            trace_points(&v.calibration_theta, &v.predicted_um),
                            gpu.clone(),
                        )
                        .width(1.5)
                        .color(prediction),
                    );
                }
                if !v.calibration_um.is_empty() && with_calibration {
                    plot.add(
                        Curve::new(
                            "calibration trace",
                            trace_points(&v.calibration_theta, &v.calibration_um),
                            gpu.clone(),
                        )
                        .width(1.0)
                        .color(calibration),
                    );
                }
            }
        });
    // Drawn over the plot on a background of the panel's colour, so that neither a ring nor a
    // trace strikes through a label.
    let painter = ui.painter_at(response.response.rect);
    let fill = ui.visuals().panel_fill.gamma_multiply(0.85);
    let text = ui.visuals().text_color();
    for (at, label) in labels {
        let pos = response.transform.position_from_point(&at);
        let galley = painter.layout_no_wrap(label, egui::FontId::proportional(label_px), text);
        let rect = egui::Align2::CENTER_CENTER.anchor_size(pos, galley.size());
        painter.rect_filled(rect.expand(1.5), 2.0, fill);
        painter.galley(rect.min, galley, text);
    }
}

/// The size of the polar plot's ring and angle labels, pixels, for a plot `width` pixels wide:
/// a fixed share of the plot, so that a printed plot's labels keep their size on the page.
pub fn polar_label_px(width: f32) -> f32 {
    (width / 34.0).clamp(10.0, 18.0)
}

/// Every other ring named by its deviation from the reference circle (at 298°, between two
/// angle labels and away from the legend's corner), and the angle round the circle from +X counter-clockwise outside the outer
/// ring: (where, what).
fn ring_labels(div: f64) -> Vec<(egui_plot::PlotPoint, String)> {
    let at = |r: f64, deg: f64| {
        let a = deg.to_radians();
        egui_plot::PlotPoint::new(r * a.cos(), r * a.sin())
    };
    let mut labels: Vec<(egui_plot::PlotPoint, String)> = (1..=9)
        .step_by(2)
        .map(|k| {
            let value = f64::from(k - 5) * div;
            // A true minus sign, as a printed scale has it.
            let text = match k {
                5 => "0 µm".to_string(),
                _ if value < 0.0 => format!("−{} µm", -value),
                _ => format!("+{value} µm"),
            };
            (at(f64::from(k) * div, 298.0), text)
        })
        .collect();
    labels.extend(
        (0..360)
            .step_by(45)
            .map(|deg| (at(10.0 * div, f64::from(deg)), format!("{deg}°"))),
    );
    labels
}

/// What the polar plot shows and at which scale.
fn controls(app: &mut HexacalApp, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut app.polar_schemes, "the four schemes (Fig. 6)");
        ui.add_enabled(
            !app.polar_schemes,
            egui::Checkbox::new(
                &mut app.polar_calibration,
                "calibration trace and the model's prediction of it",
            ),
        );
        ui.checkbox(
            &mut app.polar_one_scale,
            "one scale for every iteration and scheme",
        );
        division_choice(ui, &mut app.polar_division_um);
    });
}

/// The µm-per-division choice: automatic, or a round value by hand.
fn division_choice(ui: &mut egui::Ui, division: &mut Option<f64>) {
    const CHOICES: [f64; 11] = [
        0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0,
    ];
    let text = division.map_or("auto".to_string(), |d| format!("{d} µm"));
    egui::ComboBox::from_label("per division")
        .selected_text(text)
        .show_ui(ui, |ui| {
            ui.selectable_value(division, None, "auto");
            for c in CHOICES {
                ui.selectable_value(division, Some(c), format!("{c} µm"));
            }
        });
}

/// The angle (degrees, 0–360) and the deviation from the reference circle (µm) of a point of
/// the polar plot, whose reference circle has the radius `r0_um`.
fn polar_readout(p: [f64; 2], r0_um: f64) -> (f64, f64) {
    let angle = p[1].atan2(p[0]).to_degrees().rem_euclid(360.0);
    (angle, p[0].hypot(p[1]) - r0_um)
}

#[cfg(test)]
mod tests {
    use super::polar_readout;

    #[test]
    fn the_polar_readout_is_the_angle_and_the_deviation() {
        let r0 = 25.0;
        // 3 µm outside the reference circle at 120°.
        let a = 120f64.to_radians();
        let (angle, dev) = polar_readout([(r0 + 3.0) * a.cos(), (r0 + 3.0) * a.sin()], r0);
        assert!((angle - 120.0).abs() < 1e-9 && (dev - 3.0).abs() < 1e-9);
        // Below the x axis the angle goes on past 180°, inside the circle the deviation is
        // negative.
        let (angle, dev) = polar_readout([0.0, -(r0 - 2.0)], r0);
        assert!((angle - 270.0).abs() < 1e-9 && (dev + 2.0).abs() < 1e-9);
    }
}
