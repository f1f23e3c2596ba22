//! The workspace accuracy map of the selected scheme's model (Fig. 7 generalised): the tool
//! tip's position error after the work offset is zeroed, against the truth (simulated data) or
//! its ±1σ from the honest covariance (measured data), over the plan's tools and orientations:
//! every scheme's figures, the selected one's per tool and orientation, the offset each tool's
//! touch-off removes, and on each plane through the Z range every grid position coloured by
//! the worst over the tools and orientations there, with a colour bar
//! ([`crate::evaluation::workspace`]).

use egui::Color32;
use egui_plot::{MarkerShape, Points};

use super::plot;
use crate::app::HexacalApp;
use crate::measurement::Scheme;
use crate::report::fmt_1m;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let measured = app.study.measured.is_some();
    ui.label(if measured {
        "Workspace accuracy: ±1σ of the tool tip position (µm) after the work offset is zeroed, \
         from the identification's covariance and the platform joints' ΔP, over the plan's \
         tools and tool orientations"
    } else {
        "Workspace accuracy: the tool tip's position error against the truth (µm) after the \
         work offset is zeroed, when the controller runs each scheme's model, over the plan's \
         tools and tool orientations; ±1σ from each identification's covariance"
    });
    let cell = |v: Option<f64>| v.map_or("—".into(), fmt_1m);
    egui::Grid::new("workspace figures")
        .striped(true)
        .num_columns(4)
        .show(ui, |ui| {
            for h in ["µm", "worst", "RMS", "worst ±1σ"] {
                ui.strong(h);
            }
            ui.end_row();
            for s in Scheme::ALL {
                let Some(map) = app.workspace(s) else {
                    continue;
                };
                ui.label(s.label());
                ui.label(cell(map.worst_um));
                ui.label(cell(map.rms_um));
                ui.label(cell(map.worst_sigma_um));
                ui.end_row();
            }
        });
    let scheme = app.view.scheme;
    if scheme.ball_under_spindle() {
        ui.label(
            "Its ±1σ holds only the directions its tests see: the rigid motions of the base it \
             is blind to carry no σ (see Singular values).",
        );
    }
    let Some(map) = app.workspace(scheme) else {
        return;
    };
    // A control of the window: an exported image has none.
    if app.interactive {
        per_pose(ui, scheme, &map);
    }

    // One colour scale for the planes, from zero (as in the 3D view).
    let (Some((low, top)), Some(scale)) =
        (map.shown_range_um(measured), map.colour_scale_um(measured))
    else {
        return;
    };
    colour_bar(ui, scale, (low, top), app.interactive);
    let values = map.worst_per_position(measured);
    let planes = map.planes_z_mm.clone();
    let n = planes.len().max(1) as f32;
    let side = ((ui.available_width() - 16.0 * n) / n)
        .min(ui.available_height() - 40.0)
        .clamp(90.0, 360.0);
    let radius = (side / 22.0).clamp(2.5, 9.0);
    ui.horizontal_wrapped(|ui| {
        for z in planes {
            ui.vertical(|ui| {
                ui.label(format!("Z = {z:.0} mm"));
                plot(&format!("workspace {z}"))
                    .data_aspect(1.0)
                    .width(side)
                    .height(side)
                    .allow_drag(false)
                    .allow_zoom(false)
                    .allow_scroll(false)
                    // Room for "−200" beside a map of a narrow panel.
                    .y_axis_min_width(40.0)
                    .show(ui, |plot| {
                        for (xyz, v) in values.iter().filter(|(xyz, _)| xyz[2] == z) {
                            plot.points(
                                Points::new(format!("{} µm", fmt_1m(*v)), vec![[xyz[0], xyz[1]]])
                                    .shape(MarkerShape::Square)
                                    .radius(radius)
                                    .filled(true)
                                    .color(heat(v / scale)),
                            );
                        }
                    });
            });
        }
    });
}

/// The colour bar from 0 to `scale` µm with round ticks under it, and what the points span.
fn colour_bar(ui: &mut egui::Ui, scale: f64, (low, top): (f64, f64), interactive: bool) {
    let width = (ui.available_width() - 24.0).clamp(160.0, 320.0);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width + 24.0, 34.0), egui::Sense::hover());
    let bar = egui::Rect::from_min_size(rect.min + egui::vec2(12.0, 0.0), egui::vec2(width, 14.0));
    let painter = ui.painter();
    let steps = 40;
    for k in 0..steps {
        let t0 = k as f32 / steps as f32;
        let t1 = (k + 1) as f32 / steps as f32;
        let r = egui::Rect::from_x_y_ranges(
            bar.left() + bar.width() * t0..=bar.left() + bar.width() * t1,
            bar.y_range(),
        );
        painter.rect_filled(r, 0.0, heat(f64::from(0.5 * (t0 + t1))));
    }
    // Ticks every fifth of the scale (0, 20, 40 … of a 100 µm scale: round as the scale is).
    let text = ui.visuals().text_color();
    let font = egui::FontId::proportional(12.0);
    for k in 0..=5 {
        let x = bar.left() + bar.width() * k as f32 / 5.0;
        painter.line_segment(
            [
                egui::pos2(x, bar.bottom()),
                egui::pos2(x, bar.bottom() + 4.0),
            ],
            egui::Stroke::new(1.0, text),
        );
        let v = scale * f64::from(k) / 5.0;
        let label = if k == 5 {
            format!("{v} µm")
        } else {
            format!("{v}")
        };
        painter.text(
            egui::pos2(x, bar.bottom() + 5.0),
            egui::Align2::CENTER_TOP,
            label,
            font.clone(),
            text,
        );
    }
    ui.label(format!(
        "The scale starts at 0 µm; the points span {}–{} µm (the worst over the tools and \
         orientations at each point). X and Y in mm{}.",
        fmt_1m(low),
        fmt_1m(top),
        if interactive {
            "; hover a point for its value"
        } else {
            ""
        }
    ));
}

/// The map's colour of `t`, as the 3D view's tiles have it.
fn heat(t: f64) -> Color32 {
    let [r, g, b] = crate::scene::heat_srgb(t as f32).map(|c| (c * 255.0).round() as u8);
    Color32::from_rgb(r, g, b)
}

/// The selected scheme's figures per tool and orientation, and the offset each tool's touch-off
/// removes, behind a header that opens them.
fn per_pose(ui: &mut egui::Ui, scheme: Scheme, map: &crate::evaluation::workspace::WorkspaceMap) {
    let cell = |v: Option<f64>| v.map_or("—".into(), fmt_1m);
    ui.collapsing(
        format!("{} per tool and orientation", scheme.label()),
        |ui| {
            egui::Grid::new("workspace per pose")
                .striped(true)
                .show(ui, |ui| {
                    for h in ["tool, mm", "A, B °", "worst", "RMS", "worst ±1σ"] {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for &tool in &map.tools_mm {
                        for ab in &map.orientations_deg {
                            let [w, r, s] = map.figures_of(tool, *ab);
                            ui.label(format!("{tool:.0}"));
                            ui.label(format!("{:+.0}, {:+.0}", ab[0], ab[1]));
                            ui.label(cell(w));
                            ui.label(cell(r));
                            ui.label(cell(s));
                            ui.end_row();
                        }
                    }
                });
            for o in &map.offsets {
                let xyz = |v: Option<[f64; 3]>| {
                    v.map_or("—".into(), |v| {
                        format!("{}, {}, {}", fmt_1m(v[0]), fmt_1m(v[1]), fmt_1m(v[2]))
                    })
                };
                ui.label(format!(
                    "tool {:.0} mm, zeroed at test {}: offset removed {} µm, of which the blind \
                 directions {} µm",
                    o.tool_mm,
                    o.reference,
                    xyz(o.offset_um),
                    xyz(o.blind_um)
                ));
            }
        },
    );
}
