//! Page one's certificate: the fields of `report --meta`, and every given tolerance judged per
//! test and overall, PASS or FAIL with the value and the limit.

use std::fmt::Write as _;

use super::certificate::{Judged, Judgement, ReportMeta, judge};
use super::html::ReportInputs;
use super::html_parts::esc;
use crate::measurement::Scheme;
use crate::report::fmt_1m;
use crate::study::Study;

pub(super) fn certificate_part(
    h: &mut String,
    study: &Study,
    inputs: &ReportInputs,
    scheme: Scheme,
) {
    let Some(meta) = &inputs.meta else {
        return;
    };
    fields(h, meta);
    if !meta.tolerance.any() {
        h.push_str("<p class=\"note\">No tolerance was given: the report judges nothing.</p>\n");
        return;
    }
    let j = judge(study, scheme, inputs.after.as_ref(), meta);
    overall(h, &j);
    verdict_table(h, &j);
}

fn fields(h: &mut String, meta: &ReportMeta) {
    let c = &meta.certificate;
    let ballbar = match (&c.ballbar_model, &c.ballbar_serial) {
        (Some(m), Some(n)) => Some(format!("{m}, serial {n}")),
        (Some(m), None) => Some(m.clone()),
        (None, Some(n)) => Some(format!("serial {n}")),
        (None, None) => None,
    };
    let rows: Vec<(&str, String)> = [
        ("Customer", c.customer.clone()),
        ("Site", c.site.clone()),
        ("Machine serial", c.machine_serial.clone()),
        ("Controller", c.controller.clone()),
        ("Operator", c.operator.clone()),
        ("Ball bar", ballbar),
        ("Ball bar calibrated", c.ballbar_calibrated.clone()),
        (
            "Ball bar uncertainty",
            c.ballbar_uncertainty_um.map(|u| format!("{u} µm")),
        ),
        (
            "Temperature",
            c.temperature_c.map(|t| format!("{} °C", fmt_1m(t))),
        ),
        ("Measured on", c.measured_on.clone()),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.map(|v| (k, v)))
    .collect();
    if rows.is_empty() {
        return;
    }
    h.push_str("<table class=\"facts certificate\">\n");
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><th>{k}</th><td>{}</td></tr>", esc(&v));
    }
    h.push_str("</table>\n");
}

fn word(pass: bool) -> &'static str {
    if pass { "PASS" } else { "FAIL" }
}

fn overall(h: &mut String, j: &Judgement) {
    let Some(pass) = j.overall() else {
        h.push_str("<p class=\"overall\">Nothing could be judged.</p>\n");
        return;
    };
    let n = j.rows.len();
    let detail = if pass {
        format!("all {n} figures judged are within their limits")
    } else {
        format!(
            "{} of {n} figures judged are over their limits",
            j.failures()
        )
    };
    let _ = writeln!(
        h,
        "<p class=\"overall {}\">Overall: <b>{}</b> — {detail}; the values are {}.</p>",
        word(pass).to_lowercase(),
        word(pass),
        esc(&j.basis)
    );
}

fn cell(h: &mut String, r: Option<&Judged>) {
    match r {
        Some(r) => {
            let _ = write!(
                h,
                "<td>{}</td><td>{}</td><td class=\"{}\">{}{}</td>",
                fmt_1m(r.value_um),
                fmt_1m(r.limit_um),
                word(r.pass).to_lowercase(),
                word(r.pass),
                if r.marginal { "*" } else { "" }
            );
        }
        None => h.push_str("<td></td><td></td><td></td>"),
    }
}

fn verdict_table(h: &mut String, j: &Judgement) {
    let has = |f: &str| j.rows.iter().any(|r| r.test.is_some() && r.figure == f);
    let columns: Vec<&str> = ["centre deviation", "circularity"]
        .into_iter()
        .filter(|f| has(f))
        .collect();
    if !columns.is_empty() {
        h.push_str("<table class=\"num verdicts\"><tr><th rowspan=\"2\">test</th>");
        for c in &columns {
            let _ = write!(h, "<th colspan=\"3\">{c}, µm</th>");
        }
        h.push_str("</tr>\n<tr>");
        for _ in &columns {
            h.push_str("<th>value</th><th>limit</th><th></th>");
        }
        h.push_str("</tr>\n");
        let mut tests: Vec<&str> = Vec::new();
        for r in &j.rows {
            if let Some(t) = r.test.as_deref().filter(|t| !tests.contains(t)) {
                tests.push(t);
            }
        }
        for t in tests {
            let _ = write!(h, "<tr><td>{}</td>", esc(t));
            for c in &columns {
                cell(
                    h,
                    j.rows
                        .iter()
                        .find(|r| r.test.as_deref() == Some(t) && r.figure == *c),
                );
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
    let machine: Vec<&Judged> = j.rows.iter().filter(|r| r.test.is_none()).collect();
    if !machine.is_empty() {
        h.push_str(
            "<table class=\"num verdicts\"><tr><th>figure, µm</th><th>value</th><th>limit</th>\
             <th></th></tr>\n",
        );
        for r in machine {
            let _ = write!(h, "<tr><td>{}</td>", r.figure);
            cell(h, Some(r));
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
    if j.rows.iter().any(|r| r.marginal) {
        h.push_str(
            "<p class=\"note\">* within the ball bar's stated uncertainty of the limit: the \
             verdict rests on the instrument's own error.</p>\n",
        );
    }
    for n in &j.not_judged {
        let _ = writeln!(h, "<p class=\"note\">Not judged: {}.</p>", esc(n));
    }
}
