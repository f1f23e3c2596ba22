//! The report's machine history: the machine's earlier records, each calibration's parameters
//! side by side with their σ, and the last two calibrations compared in units of their
//! combined σ. Shown when the machine has a history (`report --history`).

use std::fmt::Write as _;

use super::html_parts::esc;
use crate::history::compare::{SIGNIFICANT_SIGMAS, compare};
use crate::history::{Kind, Record, compensation_note};
use crate::report::fmt_1m;

/// The section, given the machine's records (oldest first); nothing when there are none.
pub(super) fn history_part(h: &mut String, records: &[Record], file: &str) {
    if records.is_empty() {
        return;
    }
    let _ = writeln!(
        h,
        "<h2>Machine history</h2>\n<p>{} records of this machine in {}, oldest first.</p>",
        records.len(),
        esc(file)
    );
    h.push_str("<table><tr><th>id</th><th>date</th><th>kind</th><th>scheme</th><th>serial</th><th>compensation</th><th>note</th></tr>\n");
    for r in records {
        let d = &r.data;
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            r.id,
            esc(&d.date),
            d.kind.as_str(),
            esc(&d.scheme),
            esc(&d.serial),
            esc(&compensation_note(records, r)),
            esc(&d.note)
        );
    }
    h.push_str("</table>\n");
    verifications_part(h, records);
    let calibrations: Vec<&Record> = records
        .iter()
        .filter(|r| r.data.kind == Kind::Calibration && !r.data.parameters.is_empty())
        .collect();
    if calibrations.is_empty() {
        return;
    }
    h.push_str("<h3>Parameters over the calibrations, µm (± σ)</h3>\n<table class=\"num long\"><tr><th>parameter</th>");
    for r in &calibrations {
        let _ = write!(h, "<th>{} · {}</th>", r.id, esc(&r.data.date));
    }
    h.push_str("</tr>\n");
    for p in &calibrations[0].data.parameters {
        let _ = write!(h, "<tr><td>{}</td>", esc(&p.name));
        for r in &calibrations {
            match r.data.parameters.iter().find(|q| q.name == p.name) {
                Some(q) if q.std_um.is_finite() => {
                    let _ = write!(h, "<td>{} ± {}</td>", fmt_1m(q.value_um), fmt_1m(q.std_um));
                }
                Some(q) => {
                    let _ = write!(h, "<td>{}</td>", fmt_1m(q.value_um));
                }
                None => h.push_str("<td>—</td>"),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    let [.., a, b] = calibrations.as_slice() else {
        return;
    };
    match compare(a, b, file) {
        Ok(c) => {
            let names: Vec<String> = c
                .significant()
                .map(|ch| {
                    format!(
                        "{} ({} µm, {:.1}σ)",
                        ch.name,
                        fmt_1m(ch.delta_um),
                        ch.sigmas
                    )
                })
                .collect();
            let _ = writeln!(
                h,
                "<p class=\"verdict\">From record {} to {}: {}.</p>",
                c.before,
                c.after,
                if names.is_empty() {
                    format!(
                        "no parameter changed by more than {SIGNIFICANT_SIGMAS}σ of the two calibrations combined: they agree within their uncertainty"
                    )
                } else {
                    format!(
                        "changed beyond {SIGNIFICANT_SIGMAS}σ of the two calibrations combined: {}",
                        names.join(", ")
                    )
                }
            );
        }
        Err(e) => {
            let _ = writeln!(h, "<p>{}</p>", esc(&e.to_string()));
        }
    }
}

/// Whether each compensation held: every verification's mean centre deviation and
/// circularity before, after and as predicted, µm.
fn verifications_part(h: &mut String, records: &[Record]) {
    let verifications: Vec<&Record> = records
        .iter()
        .filter(|r| r.data.kind == Kind::Verification)
        .collect();
    if verifications.is_empty() {
        return;
    }
    h.push_str(
        "<h3>Verifications: what each compensation did, µm</h3>\n<p>Before → after (as predicted), the mean over the tests.</p>\n<table><tr><th>id</th><th>date</th><th>compensation</th><th>centre deviation</th><th>circularity</th></tr>\n",
    );
    for r in verifications {
        let figure = |name: &str| {
            r.data
                .figures
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| *v)
        };
        let change = |what: &str| {
            let v = |when: &str| figure(&format!("mean_{what}_{when}_um")).map(fmt_1m);
            let predicted = v("predicted")
                .map(|p| format!(" ({p})"))
                .unwrap_or_default();
            format!(
                "{} → {}{predicted}",
                v("before").unwrap_or_else(|| "—".into()),
                v("after").unwrap_or_else(|| "—".into())
            )
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td style=\"white-space: nowrap\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            r.id,
            esc(&r.data.date),
            esc(&compensation_note(records, r)),
            change("centre_deviation"),
            change("circularity")
        );
    }
    h.push_str("</table>\n");
}
