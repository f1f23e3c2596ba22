//! Pieces of the HTML report: escaping, the ISO 230-4 table, the correlation colours, the
//! verdict and the one-sentence account of each blind direction.

use std::fmt::Write as _;

use crate::measurement::Scheme;
use crate::report::{IsoFigures, VerifyReport, fmt_1m};
use crate::study::Study;

/// `s` with HTML's special characters escaped (text and attribute values).
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The ISO 230-4 figures of one test as a table, a column per direction.
pub(super) fn figures_table(h: &mut String, iso: &IsoFigures) {
    h.push_str("<table class=\"num iso\"><tr><th>ISO 230-4, µm</th>");
    for d in &iso.directions {
        let _ = write!(h, "<th>{}</th>", d.direction.label());
    }
    h.push_str("</tr>\n");
    let rows: [(&str, crate::report::IsoField<f64>); 4] = [
        ("circular deviation G", |d| d.g_um),
        ("radial deviation F max", |d| d.f_max_um),
        ("radial deviation F min", |d| d.f_min_um),
        ("mean radial", |d| d.mean_radial_um),
    ];
    for (name, get) in rows {
        let _ = write!(h, "<tr><td>{name}</td>");
        for d in &iso.directions {
            let _ = write!(h, "<td>{}</td>", fmt_1m(get(d)));
        }
        h.push_str("</tr>\n");
    }
    let _ = writeln!(
        h,
        "<tr><td>bi-directional G(b)</td><td>{}</td></tr>\n<tr><td>circular hysteresis H</td>\
         <td>{}</td></tr></table>",
        iso.g_bidirectional_um.map_or("—".into(), fmt_1m),
        iso.hysteresis_um.map_or("—".into(), fmt_1m)
    );
}

/// A correlation coefficient as a colour: white at 0, red towards +1, blue towards −1.
pub(super) fn heat_colour(c: f64) -> String {
    let t = c.clamp(-1.0, 1.0).abs();
    let fade = |full: f64| (255.0 - (255.0 - full) * t).round() as u8;
    let (r, g, b) = if c >= 0.0 {
        (fade(200.0), fade(40.0), fade(40.0))
    } else {
        (fade(40.0), fade(80.0), fade(200.0))
    };
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// The verdict, a sentence a line: what the calibration achieved, and (with an
/// after-measurement) what the compensation did on the machine.
pub(super) fn verdict(study: &Study, scheme: Scheme, after: Option<&VerifyReport>) -> Vec<String> {
    let mut out = Vec::new();
    let eval = |s: Scheme| study.result(s).map(|r| &r.evaluation);
    if let (Some(before), Some(with)) = (eval(Scheme::Default), eval(scheme)) {
        out.push(format!(
            "{} calibration takes the mean centre deviation of the jig tests from {} µm \
             (uncalibrated) to {} µm, and the mean circularity from {} to {} µm{}.",
            scheme.label(),
            fmt_1m(before.mean_center_deviation_um()),
            fmt_1m(with.mean_center_deviation_um()),
            fmt_1m(before.mean_circularity_um()),
            fmt_1m(with.mean_circularity_um()),
            if study.measured.is_some() {
                " (the calibrated figures are the model's prediction for the compensated machine)"
            } else {
                ""
            }
        ));
    }
    let others: Vec<String> = Scheme::ALL
        .into_iter()
        .filter(|s| *s != scheme && *s != Scheme::Default)
        .filter_map(|s| {
            let e = eval(s)?;
            Some(format!(
                "{} {} µm",
                s.label(),
                fmt_1m(e.mean_center_deviation_um())
            ))
        })
        .collect();
    // A measured study measured one scheme: the others are only predictions.
    if !others.is_empty() && study.measured.is_none() {
        out.push(format!(
            "The other schemes reach a mean centre deviation of {}.",
            others.join(", ")
        ));
    }
    if let Some(id) = study.result(scheme).and_then(|r| r.identification.as_ref())
        && !id.converged
    {
        out.push(format!(
            "Warning: the {} identification did not converge; its figures are not final.",
            scheme.label()
        ));
    }
    if let Some(m) = &study.measured {
        out.push(format!(
            "Measured data: leave-one-test-out, the model predicts a held-out test to {} µm \
             RMS.",
            fmt_1m(m.validation.rms_um)
        ));
    }
    if let Some(v) = after {
        let (b, a, p) = v.mean_center_deviation_um;
        let (cb, ca, cp) = v.mean_circularity_um;
        let predicted =
            |x: Option<f64>| x.map_or(String::new(), |x| format!(", predicted {}", fmt_1m(x)));
        out.push(format!(
            "Measured again after the compensation: the mean centre deviation went from {} to {} \
             µm{}, the mean circularity from {} to {} µm{}.",
            fmt_1m(b),
            fmt_1m(a),
            predicted(p),
            fmt_1m(cb),
            fmt_1m(ca),
            predicted(cp)
        ));
        let (n, m) = v.within_noise;
        if m > 0 {
            out.push(format!(
                "{n} of {m} tests' centres are where the model predicted within the noise (95 % \
                 of the set-up's own scatter: the fixed balls seated again and the moving ball \
                 mounted again, as the plan states them){}",
                if n == m {
                    "."
                } else {
                    "; the others point to an error the model does not hold."
                }
            ));
        }
        out.push(if a < b {
            let off = p.map_or(String::new(), |p| {
                format!(
                    ", {} µm from the prediction on the mean",
                    fmt_1m((a - p).abs())
                )
            });
            format!(
                "The compensation reduced the mean centre deviation {:.0}-fold{off}.",
                b / a.max(1e-9)
            )
        } else {
            "The compensation did not reduce the centre deviation: check that the controller \
             runs the exported model."
                .to_string()
        });
    }
    out
}

/// Why `scheme` cannot see the blind direction `name`, in one sentence.
pub fn blind_sentence(scheme: Scheme, name: &str) -> String {
    let conventional = scheme.ball_under_spindle();
    if name.starts_with("common Z shift") {
        "Raising or lowering the whole base moves every circle along Z, across the bar, which \
         lies in the circle's plane: its length changes only to second order, so no reading \
         changes."
            .into()
    } else if name.starts_with("common") && conventional {
        "Shifting the whole base moves every circle with it, and the conventional set-up puts \
         the fixed ball where the machine itself centres the circle: ball and circle move \
         together and the bar reads the same."
            .into()
    } else if name.starts_with("common") {
        "Shifting the whole base moves every circle by the same amount, which these tests \
         cannot tell apart from the fixed balls' positions."
            .into()
    } else if name.starts_with("rigid rotation") && conventional {
        "Turning the whole base turns every circle with it, and the conventional set-up puts \
         the fixed ball where the machine itself centres the circle: ball and circle turn \
         together and the bar reads the same."
            .into()
    } else if name.starts_with("rigid rotation") {
        "Turning the whole base turns every circle with it, and these tests hold no reference \
         that fixes the turn."
            .into()
    } else {
        "This combination of parameters changes no reading of these tests to first order: they \
         cannot tell it from zero."
            .into()
    }
}

/// A designed plan: its tests, and each parameter's predicted σ beside the study's plan's.
pub(super) fn design_part(h: &mut String, inputs: &super::ReportInputs) {
    let Some((d, img)) = &inputs.design else {
        return;
    };
    let _ = write!(
        h,
        "<section id=\"design\">\n<h2>A designed plan</h2>\n<p>{} tests for {} picked from {} \
         candidates (every bore × Z level × A, B reachable all round the circle) by a greedy start \
         and exchange on the D-optimal index of the column-scaled sensitivity: rank {} (this \
         study's plan: {}).</p>\n",
        d.chosen.len(),
        d.scheme.label(),
        d.candidates.len(),
        d.rank,
        d.reference_rank
    );
    super::html::image(h, img, "wide");
    h.push_str("<table class=\"num\"><tr><th>test</th><th>bore</th><th>Z level</th><th>A °</th><th>B °</th></tr>\n");
    for t in &d.plan.tests {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:+.0}</td><td>{:+.0}</td></tr>",
            esc(&t.name),
            t.bore,
            t.z_level,
            t.a_deg,
            t.b_deg
        );
    }
    h.push_str("</table>\n<table class=\"num\"><tr><th>σ per µm of noise</th><th>designed</th><th>this study's plan</th></tr>\n");
    for (i, (s, r)) in d.sigma_um.iter().zip(&d.reference_sigma_um).enumerate() {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{s:.3}</td><td>{r:.3}</td></tr>",
            crate::model::params::param_name(i)
        );
    }
    h.push_str("</table>\n</section>\n");
}
