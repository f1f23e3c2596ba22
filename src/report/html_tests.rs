//! The report's section of the tests: per test its polar plots, its figures (the test list's),
//! its ISO 230-4 table and its diagnostics.

use std::fmt::Write as _;

use super::html::{ReportInputs, image};
use super::html_parts::{esc, figures_table};
use crate::evaluation::IterationSel;
use crate::measurement::Scheme;
use crate::measurement::plan::Direction;
use crate::report::fmt_1m;
use crate::study::Study;

pub(super) fn tests_part(h: &mut String, study: &Study, inputs: &ReportInputs, scheme: Scheme) {
    let _ = write!(
        h,
        "<section id=\"tests\">\n<h2>The tests: polar plots, ISO 230-4 and diagnostics</h2>\n<p>\
         Per test: {} alone at its own scale beside the test's set-up and its figures before \
         and after the calibration; the four schemes' jig tests at one scale (Fig. 6) beside \
         its ISO 230-4 figures and what makes up the uncalibrated error: each strut's \
         part of the radial deviation, from {}'s identification, and what the model leaves \
         unexplained, the parts summing to what was measured.</p>\n",
        scheme.label(),
        scheme.label()
    );
    for t in &inputs.tests {
        let _ = write!(
            h,
            "<article class=\"test\" id=\"test-{0}\">\n<h3>Test {0}</h3>\n<div class=\"pair\">",
            esc(&t.test)
        );
        image(h, &t.polar, "half");
        h.push_str("<div class=\"half\">");
        setup_table(h, study, &t.test);
        before_after(h, study, inputs, scheme, &t.test);
        h.push_str("</div></div>\n");
        h.push_str("<div class=\"pair\">");
        image(h, &t.schemes, "half");
        h.push_str("<div class=\"half\">");
        if let Ok(views) = study.trace_views(
            scheme,
            &t.test,
            &[Direction::Ccw, Direction::Cw],
            IterationSel::Last,
        ) {
            let paths: Vec<(Direction, &[f64], &[f64])> = [Direction::Ccw, Direction::Cw]
                .into_iter()
                .zip(&views)
                .map(|(d, v)| (d, &v.theta[..], &v.measured_um[..]))
                .collect();
            figures_table(h, &crate::report::iso_230_4(&paths, study.plan.radius_mm));
        }
        h.push_str("</div></div>\n");
        match crate::report::diagnostics(study, scheme, &t.test, Direction::Ccw) {
            Ok(d) => {
                let _ = writeln!(
                    h,
                    "<p>Its radial deviation, {} µm RMS {}, part by part: each strut's length \
                     and base joint together, and what the model leaves unexplained (the parts \
                     sum to the RMS, the shares to 100 %).</p>",
                    fmt_1m(d.measured_rms_um),
                    if d.of_measurement {
                        "as measured"
                    } else {
                        "as the model predicts it"
                    }
                );
                h.push_str(
                    "<table class=\"num diag\"><tr><th>part of</th><th>µm</th><th>share</th>\
                     <th>what it does</th></tr>\n",
                );
                for s in &d.struts {
                    let _ = writeln!(
                        h,
                        "<tr><td>strut {}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                        s.strut,
                        fmt_1m(s.part_um),
                        crate::report::fmt_pct(s.share_pct),
                        esc(&s.words)
                    );
                }
                let _ = writeln!(
                    h,
                    "<tr><td>unexplained</td><td>{}</td><td>{}</td><td>set-up, noise, ΔP \
                     and what the identification missed</td></tr>",
                    fmt_1m(d.unexplained_part_um),
                    crate::report::fmt_pct(d.unexplained_share_pct)
                );
                h.push_str("</table>");
            }
            Err(e) => {
                let _ = write!(h, "<p>No diagnostics: {}</p>", esc(&e.to_string()));
            }
        }
        h.push_str("\n</article>\n");
    }
    h.push_str("</section>\n");
}

/// A test's set-up, as the operator mounts and runs it.
fn setup_table(h: &mut String, study: &Study, test: &str) {
    let plan = &study.plan;
    let Some(r) = plan.resolve(test) else {
        return;
    };
    let directions: Vec<&str> = plan.directions.iter().map(|d| d.label()).collect();
    let signed = fmt_1m;
    let rows = [
        (
            "bore",
            format!(
                "{} at X {} Y {} mm",
                r.bore,
                signed(r.center_mm[0]),
                signed(r.center_mm[1])
            ),
        ),
        (
            "Z level",
            format!(
                "{} (fixed ball at Z {} mm)",
                r.z_level,
                signed(r.center_mm[2])
            ),
        ),
        ("holder", r.holder.clone()),
        ("tool", format!("{} mm", fmt_1m(r.tool_length_mm))),
        (
            "A / B",
            format!(
                "{}° / {}°",
                signed(r.orientation_deg[0]),
                signed(r.orientation_deg[1])
            ),
        ),
        ("radius", format!("{} mm", plan.radius_mm)),
        ("feed", format!("{} mm/min", plan.feed_mm_per_min)),
        (
            "sampling",
            format!(
                "{} samples a circle; raw captures at {} Hz",
                plan.samples_per_circle, plan.ballbar_sample_rate_hz
            ),
        ),
        ("directions", directions.join(", ")),
    ];
    h.push_str("<table class=\"facts setup\"><tr><th colspan=\"2\">set-up</th></tr>\n");
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><th>{k}</th><td>{}</td></tr>", esc(&v));
    }
    h.push_str("</table>\n");
}

/// A test's figures before the calibration and after it, µm: the uncalibrated machine and
/// `scheme`'s last iteration; with a measurement after the compensation, both measured and the
/// prediction beside them.
fn before_after(h: &mut String, study: &Study, inputs: &ReportInputs, scheme: Scheme, test: &str) {
    let figure = |s: Scheme| {
        study
            .test_figure(s, test, IterationSel::Last)
            .ok()
            .flatten()
    };
    let measured = inputs
        .after
        .as_ref()
        .and_then(|a| a.rows.iter().find(|r| r.test == test));
    let rows: Vec<(&str, f64, f64, Option<f64>)> = match measured {
        Some(r) => vec![
            (
                "centre deviation",
                r.before.center_deviation_um,
                r.after.center_deviation_um,
                r.predicted.as_ref().map(|p| p.center_deviation_um),
            ),
            (
                "circularity G",
                r.before.circularity_um,
                r.after.circularity_um,
                r.predicted.as_ref().map(|p| p.circularity_um),
            ),
            (
                "mean radial",
                r.before.mean_radial_um,
                r.after.mean_radial_um,
                r.predicted.as_ref().map(|p| p.mean_radial_um),
            ),
        ],
        None => match (figure(Scheme::Default), figure(scheme)) {
            (Some(b), Some(a)) => vec![
                (
                    "centre deviation",
                    b.center_deviation_um,
                    a.center_deviation_um,
                    None,
                ),
                ("circularity G", b.circularity_um, a.circularity_um, None),
                ("mean radial", b.mean_radial_um, a.mean_radial_um, None),
            ],
            _ => return,
        },
    };
    let after_label = match measured {
        Some(_) => "after, measured".to_string(),
        None if study.measured.is_some() => format!("after {}, predicted", scheme.label()),
        None => format!("after {}", scheme.label()),
    };
    let _ = writeln!(
        h,
        "<table class=\"num before-after\"><tr><th>µm</th><th>before</th><th>{}</th>{}</tr>",
        esc(&after_label),
        if measured.is_some() {
            "<th>predicted</th>"
        } else {
            ""
        }
    );
    for (name, b, a, p) in rows {
        let _ = write!(
            h,
            "<tr><td>{name}</td><td>{}</td><td>{}</td>",
            fmt_1m(b),
            fmt_1m(a)
        );
        if measured.is_some() {
            let _ = write!(h, "<td>{}</td>", p.map_or("—".into(), fmt_1m));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}
