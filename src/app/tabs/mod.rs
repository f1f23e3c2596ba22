//! The plots beside the 3D view, one file per tab: polar error plot (Fig. 6), convergence,
//! identified parameters, singular values, Table III and Fig. 7. A tab formats what
//! [`crate::report`] and the study hold; it computes no figure of its own. A new tab is one
//! new file here, a [`PlotTab`] variant and its line in [`plot_panel`].

pub(super) mod axes;
mod convergence;
mod fig7;
pub(super) mod history;
mod iso;
mod measured;
mod montecarlo;
mod parameters;
mod plan;
mod polar;
pub use polar::polar_label_px;
mod singular;
mod table3;
mod workspace;

use egui::Color32;
use egui_plot::Plot;

use super::{HexacalApp, PlotTab};
use crate::measurement::Scheme;

pub(super) fn scheme_colour(s: Scheme) -> Color32 {
    match s {
        // A mid grey reads on the dark theme as on the light one.
        Scheme::Default => Color32::from_rgb(135, 135, 135),
        Scheme::ConvA => Color32::from_rgb(220, 120, 20),
        Scheme::ConvB => Color32::from_rgb(150, 60, 170),
        Scheme::Proposed => Color32::from_rgb(20, 90, 220),
    }
}

/// The width of a scheme's line where every scheme is drawn (in `Scheme::ALL` order): Conv-A
/// and Conv-B often coincide, so Conv-A is drawn wide under Conv-B and shows as its border; the
/// selected scheme is bolder.
pub(super) fn scheme_width(s: Scheme, selected: Scheme) -> f32 {
    let base = match s {
        Scheme::ConvA => 4.5,
        Scheme::Default => 2.0,
        _ => 1.5,
    };
    if s == selected { base + 1.0 } else { base }
}

/// A plot without its own background (the window behind is already that colour) and with
/// grid lines no closer than 40 px: on a software rasteriser every blended layer and every
/// long faint line is paid for pixel by pixel, each frame.
pub(super) fn plot(id: &str) -> Plot<'static> {
    Plot::new(id)
        .show_background(false)
        .grid_spacing(egui::Rangef::new(40.0, 300.0))
        // Every tick the spacers give is labelled at full strength.
        .custom_x_axes(vec![
            egui_plot::AxisHints::new_x().label_spacing(egui::Rangef::new(30.0, 40.0)),
        ])
        .custom_y_axes(vec![
            egui_plot::AxisHints::new_y().label_spacing(egui::Rangef::new(14.0, 20.0)),
        ])
        .x_grid_spacer(axes::linear_x)
        .y_grid_spacer(axes::linear_y)
        .x_axis_formatter(axes::tick_label)
        .y_axis_formatter(axes::tick_label)
}

/// A long table: in the window it scrolls; in an exported image it is laid out whole (the image
/// grows to hold it), so that no row is cut off.
pub(super) fn long_table(
    interactive: bool,
    ui: &mut egui::Ui,
    id: &str,
    add: impl FnOnce(&mut egui::Ui),
) {
    if interactive {
        egui::ScrollArea::vertical().id_salt(id).show(ui, add);
    } else {
        add(ui);
    }
}

/// Every scheme's legend entry, in the schemes' order, drawn as `mark`.
pub(super) fn scheme_entries(
    schemes: impl IntoIterator<Item = Scheme>,
    mark: axes::Mark,
) -> Vec<(axes::Mark, Color32, String)> {
    let mut s: Vec<Scheme> = schemes.into_iter().collect();
    s.sort_by_key(|s| s.index());
    s.into_iter()
        .map(|s| (mark, scheme_colour(s), s.label().to_string()))
        .collect()
}

/// The tabs, row by row.
pub const TAB_ROWS: [&[(PlotTab, &str)]; 3] = [
    &[
        (PlotTab::Polar, "Polar"),
        (PlotTab::Convergence, "Convergence"),
        (PlotTab::Parameters, "Parameters"),
        (PlotTab::Singular, "Singular values"),
    ],
    &[
        (PlotTab::Table, "Table III"),
        (PlotTab::Flatness, "Fig. 7"),
        (PlotTab::Iso, "ISO 230-4"),
        (PlotTab::Workspace, "Workspace"),
    ],
    &[
        (PlotTab::MonteCarlo, "Monte Carlo"),
        (PlotTab::Plan, "Plan designer"),
        (PlotTab::Measured, "Measured fit"),
        (PlotTab::History, "History"),
    ],
];

/// The right panel's width for a window `width` px wide: fixed for a window size, whatever the
/// tab shows (a tab's content wraps or scrolls inside it).
pub fn plot_panel_width(width: f32) -> f32 {
    (width * 0.36).clamp(460.0, 760.0)
}

/// The right panel.
pub fn plot_panel(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let measured = app.study.measured.is_some();
    // A measured study's own tab; a simulated study has none to show.
    if app.tab == PlotTab::Measured && !measured {
        app.tab = PlotTab::Polar;
    }
    // Three fixed rows: a row never rewraps, whatever the tab shows or the panel's width, so
    // a click lands on the tab it was aimed at.
    for row in TAB_ROWS {
        ui.horizontal(|ui| {
            for &(tab, label) in row {
                // Every tab is always listed (greyed where it has nothing to show), so that the
                // rows never change when a measurement is opened.
                let enabled = tab != PlotTab::Measured || measured;
                let r = ui
                    .add_enabled(enabled, egui::Button::selectable(app.tab == tab, label))
                    .on_disabled_hover_text("open a measurement folder to see its fit");
                if r.clicked() {
                    app.tab = tab;
                    // The history may have been written since (another process, the CLI).
                    app.history.stale();
                }
            }
        });
    }
    super::panel::section_gap(ui);
    let tab = app.tab;
    // The 3D view draws the designed plan on the jig while its tab is shown.
    app.view.plan = if tab == PlotTab::Plan {
        app.design_overlay.clone()
    } else {
        None
    };
    // Wider content (a table of many columns) scrolls inside the panel instead of widening
    // it; plots and text fit its width.
    egui::ScrollArea::horizontal()
        .auto_shrink([false, true])
        .show(ui, |ui| {
            // A plot's Y-axis label is drawn a few pixels left of the plot: room for it.
            egui::Frame::NONE
                .inner_margin(egui::Margin {
                    left: 6,
                    ..Default::default()
                })
                .show(ui, |ui| show_tab(app, ui, tab));
        });
}

/// One tab's contents.
pub(super) fn show_tab(app: &mut HexacalApp, ui: &mut egui::Ui, tab: PlotTab) {
    // The schemes it shows are computed before its frame is drawn (see
    // `HexacalApp::complete_for_view`); a pass laid out before that says so.
    if app.shows_pending() {
        ui.label(match app.completion_gave_up() {
            true => "the other schemes could not be computed (see the error above)",
            false => "computing the other schemes…",
        });
        return;
    }
    match tab {
        PlotTab::Polar => polar::show(app, ui),
        PlotTab::Convergence => convergence::show(app, ui),
        PlotTab::Parameters => parameters::show(app, ui),
        PlotTab::Singular => singular::show(app, ui),
        PlotTab::Table => table3::show(app, ui),
        PlotTab::Flatness => fig7::show(app, ui),
        PlotTab::Measured => measured::show(app, ui),
        PlotTab::Iso => iso::show(app, ui),
        PlotTab::Workspace => workspace::show(app, ui),
        PlotTab::MonteCarlo => montecarlo::show(app, ui),
        PlotTab::Plan => plan::show(app, ui),
        PlotTab::History => history::show(app, ui),
    }
}

impl PlotTab {
    /// Whether the tab compares every scheme (else it shows the selected one).
    pub(super) fn shows_every_scheme(self) -> bool {
        matches!(
            self,
            PlotTab::Convergence | PlotTab::Table | PlotTab::Flatness | PlotTab::Workspace
        )
    }
}

impl HexacalApp {
    /// The schemes whose results the window shows now: the selected one (and the one the
    /// ISO tab diagnoses with), or every scheme where a tab or the polar plot's Fig. 6
    /// compares them. The uncalibrated machine's jig views, every view's reference, need no
    /// result. A what-if edit computes these first.
    pub(crate) fn schemes_shown(&self) -> Vec<Scheme> {
        // The demo's story tells every scheme's figures.
        let every = self.tab.shows_every_scheme()
            || (self.tab == PlotTab::Polar && self.polar_schemes)
            || self.play.demo;
        let diagnosed = (self.tab == PlotTab::Iso).then(|| iso::diagnosing_scheme(self));
        Scheme::ALL
            .into_iter()
            .filter(|s| every || *s == self.view.scheme || Some(*s) == diagnosed)
            .collect()
    }
}

/// A round µm-per-division for a peak deviation: the rings reach ±4 divisions about the
/// reference circle, so the smallest round division that keeps the peak inside them (no trace
/// leaves the outer ring or crosses the centre).
pub fn division_um(peak_um: f64) -> f64 {
    crate::report::round_up_1_2_5((peak_um / 4.0).max(0.5))
}

/// The fewest of `points` (first and last kept) whose polyline stays within `tolerance` of
/// every one of them (Douglas–Peucker).
pub(super) fn simplify_polyline(points: &[[f64; 2]], tolerance: f64) -> Vec<[f64; 2]> {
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

/// The scheme's identification, or a line saying that it has none (Default).
pub(super) fn identification_or_say<'a>(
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

#[cfg(test)]
mod tests {
    use super::simplify_polyline;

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
