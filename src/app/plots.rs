//! The plots beside the 3D view: polar error plot (Fig. 6), convergence, identified
//! parameters, singular values, Table III and Fig. 7.

use egui::Color32;
use egui_plot::{Bar, BarChart, HoverPosition, Legend, Line, Plot, Points};

use super::curves::Curve;
use super::{HexacalApp, PlotTab};
use crate::measurement::Scheme;
use crate::model::params::{PARAM_COUNT, param_name};

fn scheme_colour(s: Scheme) -> Color32 {
    match s {
        Scheme::Default => Color32::from_rgb(120, 120, 120),
        Scheme::ConvA => Color32::from_rgb(220, 120, 20),
        Scheme::ConvB => Color32::from_rgb(150, 60, 170),
        Scheme::Proposed => Color32::from_rgb(20, 90, 220),
    }
}

/// A plot without its own background (the window behind is already that colour) and with
/// grid lines no closer than 40 px: on a software rasteriser every blended layer and every
/// long faint line is paid for pixel by pixel, each frame.
fn plot(id: &str) -> Plot<'static> {
    Plot::new(id)
        .show_background(false)
        .grid_spacing(egui::Rangef::new(40.0, 300.0))
}

/// A legend without a filled box: the box is a large blended area, paid for pixel by pixel on
/// a software rasteriser, and the text reads well over the thin lines behind it.
fn legend() -> Legend {
    Legend::default().background_alpha(0.0)
}

/// The right panel.
pub fn plot_panel(app: &mut HexacalApp, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        for (tab, label) in [
            (PlotTab::Polar, "Polar"),
            (PlotTab::Convergence, "Convergence"),
            (PlotTab::Parameters, "Parameters"),
            (PlotTab::Singular, "Singular values"),
            (PlotTab::Table, "Table III"),
            (PlotTab::Flatness, "Flatness · parallelity"),
        ] {
            ui.selectable_value(&mut app.tab, tab, label);
        }
    });
    super::panel::section_gap(ui);
    match app.tab {
        PlotTab::Polar => polar(app, ui),
        PlotTab::Convergence => convergence(app, ui),
        PlotTab::Parameters => parameters(app, ui),
        PlotTab::Singular => singular(app, ui),
        PlotTab::Table => table(app, ui),
        PlotTab::Flatness => flatness(app, ui),
    }
}

/// A round µm-per-division for a peak deviation.
pub fn division_um(peak_um: f64) -> f64 {
    let target = (peak_um / 3.0).max(0.5);
    let mut best = 0.5;
    for exp in -1..5 {
        for base in [1.0, 2.0, 5.0] {
            let v = base * 10f64.powi(exp);
            if (v - target).abs() < (best - target).abs() {
                best = v;
            }
        }
    }
    best
}

/// The fewest of `points` (first and last kept) whose polyline stays within `tolerance` of
/// every one of them (Douglas–Peucker).
pub(crate) fn simplify_polyline(points: &[[f64; 2]], tolerance: f64) -> Vec<[f64; 2]> {
    if points.len() < 3 {
        return points.to_vec();
    }
    let distance = |p: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
    };
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    let mut spans = vec![(0, points.len() - 1)];
    while let Some((i, j)) = spans.pop() {
        let (mut worst, mut at) = (0.0, i);
        for k in i + 1..j {
            let d = distance(points[k], points[i], points[j]);
            if d > worst {
                (worst, at) = (d, k);
            }
        }
        if worst > tolerance {
            keep[at] = true;
            spans.push((i, at));
            spans.push((at, j));
        }
    }
    points
        .iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

fn polar(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let traces = app.traces();
    ui.horizontal(|ui| {
        ui.checkbox(
            &mut app.polar_calibration,
            "calibration trace and the model's prediction of it",
        );
    });
    let with_calibration = app.polar_calibration;
    let peak = traces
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
        .fold(0.0f64, |a, x| a.max(x.abs()));
    let div = division_um(peak);
    // The reference circle sits four divisions out, so that −4 div still plots inside.
    let r0 = 5.0 * div;
    ui.label(format!(
        "Test {} · {} · iteration {} — {div} µm per division, reference circle at the bold ring",
        app.view.test,
        app.view.scheme.label(),
        app.iteration()
    ));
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
    let height = ui.available_height().min(520.0);
    let px_per_um = ui.available_width().min(height) / (18.0 * 1.1 * div as f32);
    let tolerance_um = 0.25 / f64::from(px_per_um.max(1e-6));
    let trace_points = |theta: &[f64], d: &[f64]| -> Vec<[f64; 2]> {
        let points: Vec<[f64; 2]> = theta
            .iter()
            .zip(d)
            .map(|(t, d)| [(r0 + d) * t.cos(), (r0 + d) * t.sin()])
            .collect();
        simplify_polyline(&points, tolerance_um)
    };
    plot("polar")
        .data_aspect(1.0)
        .show_axes(false)
        .show_grid(false)
        .legend(legend())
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
            for (d, v) in traces.iter() {
                let (name, colour) = match d {
                    crate::measurement::plan::Direction::Ccw => (
                        "jig test with this model, CCW",
                        Color32::from_rgb(20, 90, 230),
                    ),
                    crate::measurement::plan::Direction::Cw => (
                        "jig test with this model, CW",
                        Color32::from_rgb(0, 170, 200),
                    ),
                };
                plot.add(
                    Curve::new(name, trace_points(&v.theta, &v.measured_um), gpu.clone())
                        .width(2.0)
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
                        .color(Color32::from_rgb(240, 110, 10)),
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
                        .color(Color32::from_rgb(130, 20, 150)),
                    );
                }
            }
        });
}

/// The angle (degrees, 0–360) and the deviation from the reference circle (µm) of a point of
/// the polar plot, whose reference circle has the radius `r0_um`.
fn polar_readout(p: [f64; 2], r0_um: f64) -> (f64, f64) {
    let angle = p[1].atan2(p[0]).to_degrees().rem_euclid(360.0);
    (angle, p[0].hypot(p[1]) - r0_um)
}

fn convergence(app: &mut HexacalApp, ui: &mut egui::Ui) {
    ui.label("RMS residual per iteration (log₁₀ µm); the selected iteration is marked.");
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

/// The scheme's identification, or a line saying that it has none (Default).
fn identification_or_say<'a>(
    study: &'a crate::study::Study,
    scheme: Scheme,
    ui: &mut egui::Ui,
) -> Option<&'a crate::calibration::Identification> {
    let id = study.result(scheme).and_then(|r| r.identification.as_ref());
    if id.is_none() {
        ui.label("Default identifies nothing: choose Conv-A, Conv-B or Proposed.");
    }
    id
}

fn parameters(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    let Some(id) = identification_or_say(&study, app.view.scheme, ui) else {
        return;
    };
    let i = app.iteration().min(id.iterations());
    let k = id.history[i].params.to_vector();
    let truth = study.scenario.truth.to_vector();
    ui.label(format!(
        "{} at iteration {i}: identified (bars, ±1σ), true injected values (red dots), µm",
        app.view.scheme.label()
    ));
    let bars: Vec<Bar> = (0..PARAM_COUNT)
        .map(|j| {
            Bar::new(j as f64, k[j] * 1e3)
                .name(param_name(j))
                .width(0.7)
        })
        .collect();
    plot("parameters")
        .legend(legend())
        .x_axis_formatter(|mark, _| {
            let j = mark.value.round() as usize;
            if (mark.value - j as f64).abs() < 1e-6 && j < PARAM_COUNT {
                param_name(j)
            } else {
                String::new()
            }
        })
        .height(ui.available_height().min(420.0))
        .show(ui, |plot| {
            plot.bar_chart(BarChart::new("identified", bars).color(scheme_colour(app.view.scheme)));
            for j in 0..PARAM_COUNT {
                let s = id.uncertainty.std_um[j];
                if s > 0.0 {
                    let y = k[j] * 1e3;
                    plot.line(
                        Line::new("±1σ", vec![[j as f64, y - s], [j as f64, y + s]])
                            .color(Color32::BLACK)
                            .width(1.5),
                    );
                }
            }
            let t: Vec<[f64; 2]> = (0..PARAM_COUNT)
                .map(|j| [j as f64, truth[j] * 1e3])
                .collect();
            plot.points(
                Points::new("true", t)
                    .radius(3.5)
                    .color(Color32::from_rgb(220, 30, 30)),
            );
        });
}

fn singular(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    let Some(id) = identification_or_say(&study, app.view.scheme, ui) else {
        return;
    };
    let o = &id.observability;
    ui.label(format!(
        "{}: rank {} of {} · condition number {:.3e} · σ_min {:.3e} · noise amplification σ_min²/σ_max {:.3e}",
        app.view.scheme.label(),
        o.rank,
        o.free,
        o.condition_number,
        o.min_singular_value,
        o.noise_amplification
    ));
    let max = o
        .singular_values
        .iter()
        .cloned()
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let bars: Vec<Bar> = o
        .singular_values
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let v = (s / max).max(1e-18).log10();
            let bar = Bar::new(i as f64, v).width(0.7);
            if s / max < o.relative_threshold {
                bar.fill(Color32::from_rgb(220, 40, 40))
            } else {
                bar
            }
        })
        .collect();
    plot("singular")
        .y_axis_label("log₁₀ σ / σ_max")
        .height((ui.available_height() - 120.0).clamp(160.0, 360.0))
        .show(ui, |plot| {
            plot.bar_chart(
                BarChart::new("singular values", bars).color(scheme_colour(app.view.scheme)),
            );
            let t = o.relative_threshold.log10();
            plot.line(
                Line::new(
                    "threshold",
                    vec![[-0.5, t], [o.singular_values.len() as f64, t]],
                )
                .color(Color32::RED),
            );
        });
    ui.strong("Blind directions");
    if o.blind_directions.is_empty() {
        ui.label("none: every free parameter is observable");
    }
    for b in &o.blind_directions {
        ui.label(format!("• {}", b.name));
    }
}

fn table(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    ui.label("Table III after each scheme's calibration (µm); the best per row is marked ★.");
    for (title, get) in [
        (
            "(a) centre deviation",
            (|p: &crate::evaluation::PositionResult| p.center_deviation_um) as fn(&_) -> f64,
        ),
        ("(b) mean radial error", |p| p.mean_radial_um),
        ("(c) circularity", |p| p.circularity_um),
    ] {
        ui.strong(title);
        egui::Grid::new(title).show(ui, |ui| {
            ui.label("pos");
            for s in Scheme::ALL {
                let text = egui::RichText::new(s.label());
                ui.label(if s == app.view.scheme {
                    text.strong().underline()
                } else {
                    text
                });
            }
            ui.end_row();
            for name in &study.plan.evaluation.positions {
                ui.label(name);
                let values: Vec<f64> = study
                    .results
                    .iter()
                    .map(|r| {
                        r.evaluation
                            .positions
                            .iter()
                            .find(|p| &p.test == name)
                            .map_or(f64::NAN, get)
                    })
                    .collect();
                let best = values
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                    .map(|(i, _)| i);
                for (i, v) in values.iter().enumerate() {
                    let mut text = egui::RichText::new(format!("{v:.1}"));
                    if Some(i) == best {
                        text = egui::RichText::new(format!("★ {v:.1}"))
                            .color(Color32::from_rgb(20, 130, 40))
                            .strong();
                    }
                    if study
                        .results
                        .get(i)
                        .is_some_and(|r| r.scheme == app.view.scheme)
                    {
                        text = text.underline();
                    }
                    ui.label(text);
                }
                ui.end_row();
            }
        });
    }
}

fn flatness(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let study = app.study.clone();
    ui.label(
        "Fig. 7: parallelity along +X (µm against X, mm) and flatness (max − min of 8 points)",
    );
    plot("parallelity")
        .legend(legend())
        .x_axis_label("X, mm")
        .y_axis_label("Z deviation, µm")
        .height(ui.available_height().min(300.0))
        .show(ui, |plot| {
            for r in &study.results {
                let pts: Vec<[f64; 2]> = r.evaluation.parallelity.deviations_um.clone();
                plot.line(
                    Line::new(r.scheme.label(), pts)
                        .color(scheme_colour(r.scheme))
                        .width(if r.scheme == app.view.scheme {
                            3.0
                        } else {
                            1.5
                        }),
                );
            }
        });
    egui::Grid::new("fig7").show(ui, |ui| {
        ui.label("");
        for r in &study.results {
            ui.label(r.scheme.label());
        }
        ui.end_row();
        ui.label("flatness");
        for r in &study.results {
            ui.label(format!("{:.1} µm", r.evaluation.flatness.flatness_um));
        }
        ui.end_row();
        ui.label("parallelity");
        for r in &study.results {
            ui.label(format!("{:.1} µm", r.evaluation.parallelity.parallelity_um));
        }
        ui.end_row();
    });
}

#[cfg(test)]
mod tests {
    use super::{polar_readout, simplify_polyline};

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

    fn distance_to_polyline(p: [f64; 2], line: &[[f64; 2]]) -> f64 {
        line.windows(2)
            .map(|s| {
                let (a, b) = (s[0], s[1]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy))
                    .clamp(0.0, 1.0);
                (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_smooth_curve_keeps_few_points_within_the_tolerance() {
        // A circle of radius 100 with a small third harmonic, sampled every degree.
        let points: Vec<[f64; 2]> = (0..=360)
            .map(|k| {
                let a = f64::from(k).to_radians();
                let r = 100.0 + 2.0 * (3.0 * a).cos();
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let tolerance = 0.05;
        let simple = simplify_polyline(&points, tolerance);
        // A chord of 3.6° stays within 0.05 of a circle of radius 100: about a hundred points.
        assert!(
            simple.len() < points.len() / 2,
            "{} points kept",
            simple.len()
        );
        assert_eq!(simple.first(), points.first());
        assert_eq!(simple.last(), points.last());
        for p in &points {
            assert!(distance_to_polyline(*p, &simple) <= tolerance + 1e-12);
        }
    }

    #[test]
    fn a_spike_is_kept() {
        let mut points: Vec<[f64; 2]> = (0..100).map(|k| [f64::from(k), 0.0]).collect();
        points[40][1] = 3.0;
        let simple = simplify_polyline(&points, 0.5);
        assert!(simple.contains(&[40.0, 3.0]));
        assert!(simple.len() <= 5, "{simple:?}");
    }
}
