//! What is laid over the machine: the reference circle, the magnified trajectories, the
//! centre-deviation arrow, base-joint corrections, the axis triad, the scale bar, the title and
//! the legend.

use glam::{Vec2, Vec3};

use super::{
    Anchor, Label, LineStrip, Scene, ScreenRect, StripKind, StrutColouring, TraceView, ViewState,
    srgb_u8, stroke_colour,
};
use crate::measurement::ResolvedTest;
use crate::measurement::circle::fit_circle;
use crate::model::STRUTS;
use crate::study::Study;

/// Trajectory colours (linear RGBA).
pub const TRAJECTORY_COLOUR: [f32; 4] = [0.02, 0.30, 0.95, 1.0];
/// The model's prediction.
pub const PREDICTED_COLOUR: [f32; 4] = [0.95, 0.40, 0.02, 1.0];
/// The raw measurement.
pub const MEASURED_COLOUR: [f32; 4] = [0.50, 0.08, 0.60, 1.0];
/// The reference circle.
pub const REFERENCE_COLOUR: [f32; 4] = [0.08, 0.08, 0.08, 1.0];
/// The centre deviation arrow.
pub const ARROW_COLOUR: [f32; 4] = [0.85, 0.02, 0.10, 1.0];
/// Base-joint corrections.
pub const CORRECTION_COLOUR: [f32; 4] = [0.55, 0.05, 0.75, 1.0];

/// Points of a trajectory magnified `m` times about `center`: at angle θ the point sits at
/// radius `R̂ + m·ΔR(θ)`, in the horizontal plane of the centre, mm.
pub fn trajectory_points(
    center: Vec3,
    radius_mm: f64,
    theta: &[f64],
    deviation_um: &[f64],
    m: f32,
) -> Vec<Vec3> {
    let mut pts: Vec<Vec3> = theta
        .iter()
        .zip(deviation_um)
        .map(|(th, d)| {
            let r = (radius_mm + f64::from(m) * d * 1e-3) as f32;
            center + Vec3::new(r * th.cos() as f32, r * th.sin() as f32, 0.0)
        })
        .collect();
    if let Some(first) = pts.first().copied() {
        pts.push(first);
    }
    pts
}

/// The round length (µm) whose magnified image is closest to `target_mm` on screen.
pub fn nice_scale_um(m: f32, target_mm: f32) -> f32 {
    crate::report::round_1_2_5(f64::from(target_mm) * 1e3 / f64::from(m).max(1e-6)) as f32
}

/// Arrow: shaft plus a two-stroke head in the plane spanned by the shaft and `side`.
fn arrow(
    from: Vec3,
    to: Vec3,
    side: Vec3,
    color: [f32; 4],
    width: f32,
    kind: StripKind,
) -> Vec<LineStrip> {
    let d = to - from;
    let len = d.length();
    let mut out = vec![LineStrip {
        points: vec![from, to],
        color,
        width_px: width,
        on_top: true,
        kind,
    }];
    if len > 1e-6 {
        let dir = d / len;
        let s = (side - dir * side.dot(dir)).normalize_or_zero();
        let head = (len * 0.3).clamp(4.0, 30.0);
        out.push(LineStrip {
            points: vec![
                to - dir * head + s * head * 0.5,
                to,
                to - dir * head - s * head * 0.5,
            ],
            color,
            width_px: width,
            on_top: true,
            kind,
        });
    }
    out
}

pub(super) fn add_overlays(
    scene: &mut Scene,
    study: &Study,
    test: &ResolvedTest,
    t: &TraceView,
    view: &ViewState,
) {
    let m = view.magnification;
    let radius = study.plan.radius_mm;
    let c = test.commanded_center_mm();
    let center = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32);
    scene.facts.circle_center = center;
    let layers = view.layers;
    let circle_theta: Vec<f64> = (0..360).map(|k| f64::from(k).to_radians()).collect();
    // A trace drawn about the circle centre at ×M, over the machine.
    let magnified = |theta: &[f64], deviation_um: &[f64], (color, width_px, kind)| LineStrip {
        points: trajectory_points(center, radius, theta, deviation_um, m),
        color,
        width_px,
        on_top: true,
        kind,
    };
    if layers.reference_circle {
        scene.lines.push(magnified(
            &circle_theta,
            &[0.0; 360],
            (REFERENCE_COLOUR, 1.5, StripKind::ReferenceCircle),
        ));
    }
    scene.facts.iteration = t.iteration;
    scene.facts.iterations = t.iterations;
    scene.facts.peak_error_um = t.measured_um.iter().fold(0.0f64, |a, v| a.max(v.abs())) as f32;
    scene.facts.center_deviation_um = study
        .test_figure(view.scheme, &test.name, view.iteration)
        .ok()
        .flatten()
        .map_or(f32::NAN, |f| f.center_deviation_um as f32);
    let pts2: Vec<[f64; 2]> = t
        .theta
        .iter()
        .zip(&t.measured_um)
        .map(|(th, d)| {
            let r = radius + d * 1e-3;
            [r * th.cos(), r * th.sin()]
        })
        .collect();
    if let Some(fit) = fit_circle(&pts2) {
        scene.facts.center_offset_um =
            Vec2::new((fit.center[0] * 1e3) as f32, (fit.center[1] * 1e3) as f32);
    }
    if layers.measured && !t.calibration_um.is_empty() {
        scene.lines.push(magnified(
            &t.calibration_theta,
            &t.calibration_um,
            (MEASURED_COLOUR, 1.5, StripKind::Measured),
        ));
    }
    if layers.predicted && !t.predicted_um.is_empty() {
        scene.lines.push(magnified(
            &t.calibration_theta,
            &t.predicted_um,
            (PREDICTED_COLOUR, 2.0, StripKind::Predicted),
        ));
    }
    if layers.trajectory {
        scene.lines.push(magnified(
            &t.theta,
            &t.measured_um,
            (TRAJECTORY_COLOUR, 3.0, StripKind::Trajectory),
        ));
    }
    if layers.centre_arrow {
        let off = scene.facts.center_offset_um * 1e-3 * m;
        let tip = center + off.extend(0.0);
        scene.lines.extend(arrow(
            center,
            tip,
            Vec3::new(-off.y, off.x, 0.0),
            ARROW_COLOUR,
            3.0,
            StripKind::CentreArrow,
        ));
    }
    if layers.base_corrections {
        for i in 0..STRUTS {
            let q = super::v3(&study.machine.base_joints[i]);
            let dq = super::v3(&nalgebra::Vector3::from(t.params.dq_mm[i]));
            scene.lines.extend(arrow(
                q,
                q + dq * m,
                Vec3::Z,
                CORRECTION_COLOUR,
                3.0,
                StripKind::BaseCorrection,
            ));
        }
    }
    // Drawn in the picture's corner by the renderer, turned with the camera.
    scene.triad = layers.triad;
    let scale_um = nice_scale_um(m, 50.0);
    if layers.scale_bar {
        let len = m * scale_um * 1e-3;
        let y = center.y - radius as f32 - 45.0;
        let a = Vec3::new(center.x - len / 2.0, y, center.z);
        let b = Vec3::new(center.x + len / 2.0, y, center.z);
        scene.lines.push(LineStrip {
            points: vec![a, b],
            color: REFERENCE_COLOUR,
            width_px: 3.0,
            on_top: true,
            kind: StripKind::ScaleBar,
        });
        for e in [a, b] {
            scene.lines.push(LineStrip {
                points: vec![e - Vec3::Y * 8.0, e + Vec3::Y * 8.0],
                color: REFERENCE_COLOUR,
                width_px: 2.0,
                on_top: true,
                kind: StripKind::ScaleBar,
            });
        }
    }
    if layers.labels {
        add_text(scene, study, test, t, view, scale_um);
    }
}

/// `v` rounded with its sign, the minus a true minus sign.
fn signed(v: f64) -> String {
    let r = v.round();
    if r < 0.0 {
        format!("−{}", -r)
    } else {
        format!("+{r}")
    }
}

fn fmt_um(v: f32) -> String {
    if v >= 10.0 || v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

fn add_text(
    scene: &mut Scene,
    study: &Study,
    test: &ResolvedTest,
    t: &TraceView,
    view: &ViewState,
    scale_um: f32,
) {
    let m = view.magnification;
    let dark = [25, 28, 32, 255];
    let grey = [70, 74, 80, 255];
    let iteration = if view.scheme == crate::measurement::Scheme::Default {
        "uncalibrated".to_string()
    } else {
        format!("iteration {} of {}", t.iteration, t.iterations)
    };
    let lines = [
        (
            format!(
                "Test {} · {} · {}",
                test.name,
                view.scheme.label(),
                iteration
            ),
            22.0,
            dark,
        ),
        (
            format!(
                "bore {}, Z level {} ({} holder) · R {} mm",
                test.bore, test.z_level, test.holder, study.plan.radius_mm
            ),
            15.0,
            grey,
        ),
        (
            format!(
                "A {}°, B {}° · {} · errors ×{}",
                signed(test.orientation_deg[0]),
                signed(test.orientation_deg[1]),
                view.direction.as_str().to_uppercase(),
                fmt_um(m)
            ),
            15.0,
            grey,
        ),
        (
            format!(
                "centre deviation {:.1} µm · peak |ΔR| {:.1} µm",
                scene.facts.center_deviation_um, scene.facts.peak_error_um,
            ),
            15.0,
            grey,
        ),
        (
            format!(
                "(jig test, CCW + CW, work offset zeroed at {})",
                study
                    .plan
                    .evaluation
                    .positions
                    .first()
                    .map_or("—", String::as_str),
            ),
            15.0,
            grey,
        ),
    ];
    // Each line is short enough (≤ 52 characters at 15 px, about 400 px) for the narrowest 3D
    // view, 1280 px wide with both panels, so the card never cuts one. A caption (the demo's
    // story, its lines as short) takes the card's place, in larger type.
    let lines: Vec<(String, f32, [u8; 4])> = match &view.caption {
        Some(caption) => caption
            .iter()
            .enumerate()
            .map(|(k, l)| {
                (
                    l.clone(),
                    if k == 0 { 26.0 } else { 18.0 },
                    if k == 0 { dark } else { grey },
                )
            })
            .collect(),
        None => lines.into_iter().collect(),
    };
    let mut y = 14.0;
    for (text, size, color) in lines {
        scene.labels.push(Label {
            text,
            anchor: Anchor::Screen(Vec2::new(16.0, y)),
            size_px: size,
            color,
            occlusion_margin_mm: None,
        });
        y += size + 8.0;
    }
    // Legend, bottom left: curves, then the strut colour scale.
    let mut entries: Vec<([f32; 4], String)> = Vec::new();
    if view.layers.trajectory {
        entries.push((
            TRAJECTORY_COLOUR,
            "jig test measured with this model".into(),
        ));
    }
    if view.layers.predicted && !t.predicted_um.is_empty() {
        entries.push((
            PREDICTED_COLOUR,
            "model's prediction of the calibration trace".into(),
        ));
    }
    if view.layers.measured && !t.calibration_um.is_empty() {
        entries.push((MEASURED_COLOUR, "calibration trace".into()));
    }
    if view.layers.centre_arrow {
        entries.push((
            ARROW_COLOUR,
            "least-squares centre of the shown direction".into(),
        ));
    }
    if view.layers.reference_circle {
        entries.push((REFERENCE_COLOUR, "reference circle".into()));
    }
    let mut yb = 20.0;
    if view.layers.scale_bar {
        scene.labels.push(Label {
            text: format!(
                "scale bar under the circle: {} µm at ×{}",
                fmt_um(scale_um),
                fmt_um(m)
            ),
            anchor: Anchor::ScreenBottom(Vec2::new(16.0, yb)),
            size_px: 14.0,
            color: dark,
            occlusion_margin_mm: None,
        });
        yb += 22.0;
    }
    if view.layers.machine {
        let (title, lo, hi) = match view.colouring {
            StrutColouring::StrokeUse => ("strut stroke use", "0 %", "100 %"),
            StrutColouring::LengthError => ("strut |ΔL| identified", "0", "200 µm"),
        };
        let steps = 24;
        for k in 0..steps {
            let t = k as f32 / (steps - 1) as f32;
            let c = match view.colouring {
                StrutColouring::StrokeUse => stroke_colour(t),
                StrutColouring::LengthError => [0.55 + 0.40 * t, 0.55 - 0.15 * t, 0.58 - 0.48 * t],
            };
            scene.rects.push(ScreenRect {
                min: Vec2::new(16.0 + k as f32 * 6.0, yb),
                size: Vec2::new(6.0, 12.0),
                color: srgb_u8(c, 255),
                from_bottom: true,
            });
        }
        scene.labels.push(Label {
            text: format!("{title}: {lo} → {hi}"),
            anchor: Anchor::ScreenBottom(Vec2::new(16.0, yb + 16.0)),
            size_px: 13.0,
            color: dark,
            occlusion_margin_mm: None,
        });
        yb += 40.0;
    }
    for (colour, text) in entries.into_iter().rev() {
        scene.rects.push(ScreenRect {
            min: Vec2::new(16.0, yb + 5.0),
            size: Vec2::new(22.0, 4.0),
            color: srgb_u8([colour[0], colour[1], colour[2]], 255),
            from_bottom: true,
        });
        scene.labels.push(Label {
            text,
            anchor: Anchor::ScreenBottom(Vec2::new(46.0, yb)),
            size_px: 14.0,
            color: dark,
            occlusion_margin_mm: None,
        });
        yb += 20.0;
    }
}
