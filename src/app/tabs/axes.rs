//! What every plot's axes and legend share: ticks in round 1-2-5 steps, each one labelled and
//! far enough apart to be read (egui_plot's own spacer fades the labels of its finer steps, and
//! a narrow plot was left with one tick); log axes labelled in the plotted unit; and a legend
//! row above the plot, off the data, that draws each series' own mark.

use egui::{Color32, Stroke};
use egui_plot::{GridInput, GridMark};

use crate::report::round_up_1_2_5;

/// The least distance between two labelled ticks, pixels: an X label is a number's width, a Y
/// label a line's height.
const X_TICK_PX: f64 = 56.0;
const Y_TICK_PX: f64 = 34.0;

/// egui_plot's `base_step_size` is the plot span of this many pixels (`plot()`'s smallest grid
/// spacing), which gives the pixels per unit.
const BASE_SPACING_PX: f64 = 40.0;

/// Round steps on an X axis.
pub(super) fn linear_x(input: GridInput) -> Vec<GridMark> {
    linear(input, X_TICK_PX)
}

/// Round steps on a Y axis.
pub(super) fn linear_y(input: GridInput) -> Vec<GridMark> {
    linear(input, Y_TICK_PX)
}

/// How near an end of its axis a tick may be, pixels: its label is centred on it, and half a
/// label past the plot's edge is cut off.
const X_END_PX: f64 = 16.0;
const Y_END_PX: f64 = 8.0;

/// Whole numbers (an iteration, an index) on an X axis, in round steps.
pub(super) fn integers_x(input: GridInput) -> Vec<GridMark> {
    steps(input, X_TICK_PX, 1.0)
}

/// Multiples of the smallest 1-2-5 step at least `min_px` apart (on an X axis when `min_px`
/// is a label's width or more, else on a Y axis).
pub(super) fn linear(input: GridInput, min_px: f64) -> Vec<GridMark> {
    steps(input, min_px, 0.0)
}

/// Multiples of the smallest 1-2-5 step at least `min_px` apart and at least `min_step`, none
/// so near an end that its label would be cut.
fn steps(input: GridInput, min_px: f64, min_step: f64) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    if !(lo.is_finite() && hi.is_finite() && hi > lo && input.base_step_size > 0.0) {
        return Vec::new();
    }
    let per_px = input.base_step_size / BASE_SPACING_PX;
    let step = round_up_1_2_5(per_px * min_px).max(min_step);
    let end = per_px
        * if min_px > Y_TICK_PX {
            X_END_PX
        } else {
            Y_END_PX
        };
    let first = ((lo + end) / step).ceil() as i64;
    let last = ((hi - end) / step).floor() as i64;
    if last - first > 1000 {
        return Vec::new();
    }
    (first..=last)
        .map(|k| GridMark {
            value: k as f64 * step,
            step_size: step,
        })
        .collect()
}

/// A tick's number with the decimals its step needs and a true minus sign.
pub(super) fn tick_label(mark: GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    let decimals = (-mark.step_size.log10().floor()).max(0.0) as usize;
    let v = if mark.value.abs() < mark.step_size * 1e-6 {
        0.0
    } else {
        mark.value
    };
    format!("{v:.decimals$}").replacen('-', "−", 1)
}

/// Ticks on an axis that plots log₁₀ of its quantity: 1, 2 and 5 of every decade where they
/// are far enough apart, else every decade, else every other.
pub(super) fn log_y(input: GridInput) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    if !(lo.is_finite() && hi.is_finite() && hi > lo && input.base_step_size > 0.0) {
        return Vec::new();
    }
    let px_per_decade = BASE_SPACING_PX / input.base_step_size;
    // 2 is 0.30 of a decade above 1, and 5 is 0.30 below 10.
    // A log axis's labels are short: 24 px apart reads.
    let (mantissas, every, step): (&[f64], i32, f64) = if 0.301 * px_per_decade >= 24.0 {
        (&[1.0, 2.0, 5.0], 1, 0.301)
    } else if px_per_decade >= Y_TICK_PX {
        (&[1.0], 1, 1.0)
    } else {
        let every = (Y_TICK_PX / px_per_decade).ceil() as i32;
        (&[1.0], every, f64::from(every))
    };
    let (first, last) = (lo.floor() as i32, hi.ceil() as i32);
    if last - first > 400 {
        return Vec::new();
    }
    (first..=last)
        .filter(|d| d.rem_euclid(every) == 0)
        .flat_map(|d| mantissas.iter().map(move |m| f64::from(d) + m.log10()))
        .filter(|v| (lo..=hi).contains(v))
        .map(|value| GridMark {
            value,
            step_size: step,
        })
        .collect()
}

/// A log₁₀ tick as the number it stands for: 0.5, 1, 20, 200.
pub(super) fn log_label(mark: GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    let v = 10f64.powf(mark.value);
    let decimals = (-(v.log10() + 1e-9).floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// A log₁₀ tick as a power of ten: 1, 10⁻¹, 10⁻², …
pub(super) fn power_label(mark: GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    let k = mark.value.round() as i32;
    if (mark.value - f64::from(k)).abs() > 1e-6 {
        return String::new();
    }
    if k == 0 {
        return "1".into();
    }
    const SUPERSCRIPT: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits: String = k
        .unsigned_abs()
        .to_string()
        .chars()
        .filter_map(|c| c.to_digit(10).map(|d| SUPERSCRIPT[d as usize]))
        .collect();
    format!("10{}{digits}", if k < 0 { "⁻" } else { "" })
}

/// How a series is drawn, as its legend entry shows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mark {
    /// A line.
    Line,
    /// A line through dots.
    LineDots,
    /// A filled dot.
    Dot,
    /// A bar filled solid.
    FilledBar,
    /// A hollow diamond.
    HollowDiamond,
    /// A filled bar with a border.
    Bar,
    /// A horizontal error bar.
    Whisker,
}

/// The legend as a row above the plot: each entry's own mark and its name, in the order given
/// (the schemes' order where it lists schemes), wrapping to a second line when narrow.
pub(super) fn legend_row(ui: &mut egui::Ui, entries: &[(Mark, Color32, String)]) {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        for (mark, colour, name) in entries {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(22.0, 14.0), egui::Sense::hover());
            draw_mark(ui.painter(), rect, *mark, *colour);
            ui.label(name.as_str());
            ui.add_space(8.0);
        }
    });
}

fn draw_mark(painter: &egui::Painter, rect: egui::Rect, mark: Mark, colour: Color32) {
    let c = rect.center();
    let line = [egui::pos2(rect.left(), c.y), egui::pos2(rect.right(), c.y)];
    let diamond = |r: f32| {
        vec![
            c + egui::vec2(0.0, -r),
            c + egui::vec2(r, 0.0),
            c + egui::vec2(0.0, r),
            c + egui::vec2(-r, 0.0),
        ]
    };
    match mark {
        Mark::Line => {
            painter.line_segment(line, Stroke::new(2.5, colour));
        }
        Mark::LineDots => {
            painter.line_segment(line, Stroke::new(2.0, colour));
            painter.circle_filled(c, 3.5, colour);
        }
        Mark::Dot => {
            painter.circle_filled(c, 4.0, colour);
        }
        Mark::FilledBar => {
            painter.rect_filled(rect.shrink2(egui::vec2(3.0, 2.0)), 0.0, colour);
        }
        Mark::HollowDiamond => {
            painter.add(egui::Shape::closed_line(
                diamond(5.0),
                Stroke::new(1.5, colour),
            ));
        }
        Mark::Bar => {
            painter.rect(
                rect.shrink2(egui::vec2(3.0, 2.0)),
                0.0,
                colour.gamma_multiply(0.35),
                Stroke::new(1.0, colour),
                egui::StrokeKind::Inside,
            );
        }
        Mark::Whisker => {
            painter.line_segment(line, Stroke::new(1.5, colour));
            for x in [rect.left(), rect.right()] {
                painter.line_segment(
                    [egui::pos2(x, c.y - 4.0), egui::pos2(x, c.y + 4.0)],
                    Stroke::new(1.5, colour),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(lo: f64, hi: f64, px: f64) -> GridInput {
        GridInput {
            bounds: (lo, hi),
            base_step_size: (hi - lo) / px * BASE_SPACING_PX,
        }
    }

    #[test]
    fn linear_ticks_are_round_labelled_and_far_enough_apart() {
        // −20–217 µm over 300 px: steps of 50 (56 px need ≥ 44 µm).
        let marks = linear_x(input(-20.0, 217.0, 300.0));
        let values: Vec<f64> = marks.iter().map(|m| m.value).collect();
        assert_eq!(values, vec![0.0, 50.0, 100.0, 150.0, 200.0]);
        let labels: Vec<String> = marks.iter().map(|m| tick_label(*m, &(0.0..=1.0))).collect();
        assert_eq!(labels, ["0", "50", "100", "150", "200"]);
        // No tick so near an end that its label would be cut.
        let values: Vec<f64> = linear_x(input(-3.0, 217.0, 300.0))
            .iter()
            .map(|m| m.value)
            .collect();
        assert_eq!(values, vec![50.0, 100.0, 150.0, 200.0]);
        // An iteration axis never has a fractional tick.
        let marks = integers_x(input(-0.2, 4.2, 800.0));
        let values: Vec<f64> = marks.iter().map(|m| m.value).collect();
        assert_eq!(values, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        // Small steps keep their decimals, and a negative value its true minus.
        let marks = linear_y(input(-1.3, 1.3, 300.0));
        let labels: Vec<String> = marks.iter().map(|m| tick_label(*m, &(0.0..=1.0))).collect();
        assert!(labels.contains(&"−1.0".to_string()) && labels.contains(&"0.5".to_string()));
        assert!(marks.len() >= 3, "{labels:?}");
    }

    #[test]
    fn a_log_axis_is_labelled_in_its_unit() {
        // 0.3 µm to 300 µm (log₁₀ −0.5 to 2.5) over 400 px: 133 px a decade, so 1, 2, 5.
        let marks = log_y(input(-0.5, 2.5, 400.0));
        let labels: Vec<String> = marks.iter().map(|m| log_label(*m, &(0.0..=1.0))).collect();
        assert_eq!(
            labels,
            ["0.5", "1", "2", "5", "10", "20", "50", "100", "200"]
        );
        // Squeezed to 200 px: decades only.
        let marks = log_y(input(-0.5, 2.5, 200.0));
        let labels: Vec<String> = marks.iter().map(|m| log_label(*m, &(0.0..=1.0))).collect();
        assert_eq!(labels, ["1", "10", "100"]);
        let p: Vec<String> = log_y(input(-7.5, 0.2, 400.0))
            .iter()
            .map(|m| power_label(*m, &(0.0..=1.0)))
            .filter(|s| !s.is_empty())
            .collect();
        assert!(
            p.contains(&"1".to_string()) && p.contains(&"10⁻⁷".to_string()),
            "{p:?}"
        );
    }
}
