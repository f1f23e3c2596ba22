//! The workspace accuracy map of the selected scheme's model (Fig. 7 generalised): on each plane
//! through the Z range, every grid point coloured by the tool tip's position error against the
//! truth (simulated data) or by its ±1σ from the covariance (measured data), with every
//! scheme's worst and RMS error beside it ([`crate::evaluation::workspace`]).

use egui::Color32;
use egui_plot::{MarkerShape, Points};

use super::plot;
use crate::app::HexacalApp;
use crate::measurement::Scheme;
use crate::report::fmt_1;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let measured = app.study.measured.is_some();
    ui.label(if measured {
        "Workspace accuracy: ±1σ of the tool tip position (µm) from the identification's \
         covariance, reference tool, A = B = 0"
    } else {
        "Workspace accuracy: the tool tip's position error against the truth (µm) when the \
         controller runs each scheme's model, reference tool, A = B = 0"
    });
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
                let cell = |v: Option<f64>| v.map_or("—".into(), fmt_1);
                ui.label(s.label());
                ui.label(cell(map.worst_um));
                ui.label(cell(map.rms_um));
                ui.label(cell(map.worst_sigma_um));
                ui.end_row();
            }
        });
    let Some(map) = app.workspace(app.view.scheme) else {
        return;
    };
    // One colour scale for the planes (the scheme shown's range, as in the 3D view).
    let Some((low, top)) = map.shown_range_um(measured) else {
        return;
    };
    let span = (top - low).max(1e-6);
    ui.label(format!(
        "{} · colour from {} µm (blue) to {} µm (red) · one plot per plane, X and Y in mm; \
         hover a point for its value",
        app.view.scheme.label(),
        fmt_1(low),
        fmt_1(top)
    ));
    let planes = map.planes_z_mm.clone();
    let n = planes.len().max(1) as f32;
    let side = ((ui.available_width() - 16.0 * n) / n)
        .min(ui.available_height() - 40.0)
        .clamp(90.0, 360.0);
    let height = side;
    let radius = (side / 22.0).clamp(2.5, 9.0);
    ui.horizontal_wrapped(|ui| {
        for z in planes {
            ui.vertical(|ui| {
                ui.label(format!("Z = {z:.0} mm"));
                plot(&format!("workspace {z}"))
                    .data_aspect(1.0)
                    .width(height)
                    .height(height)
                    .allow_drag(false)
                    .allow_zoom(false)
                    .allow_scroll(false)
                    .show(ui, |plot| {
                        for p in map.points.iter().filter(|p| p.xyz_mm[2] == z) {
                            let Some(v) = p.shown_um(measured) else {
                                continue;
                            };
                            plot.points(
                                Points::new(
                                    format!("{} µm", fmt_1(v)),
                                    vec![[p.xyz_mm[0], p.xyz_mm[1]]],
                                )
                                .shape(MarkerShape::Square)
                                .radius(radius)
                                .filled(true)
                                .color(heat((v - low) / span)),
                            );
                        }
                    });
            });
        }
    });
}

/// The map's colour of `t`, as the 3D view's tiles have it.
fn heat(t: f64) -> Color32 {
    let [r, g, b] = crate::scene::heat_srgb(t as f32).map(|c| (c * 255.0).round() as u8);
    Color32::from_rgb(r, g, b)
}
