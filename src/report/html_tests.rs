//! The report's section of the tests: per test its polar plots, its figures (the test list's),
//! its ISO 230-4 table and its diagnostics.

use std::fmt::Write as _;

use super::html::{ReportInputs, image};
use super::html_parts::{esc, figures_table};
use crate::evaluation::IterationSel;
use crate::measurement::Scheme;
use crate::measurement::plan::Direction;
use crate::report::fmt_1;
use crate::study::Study;

pub(super) fn tests_part(h: &mut String, study: &Study, inputs: &ReportInputs, scheme: Scheme) {
    let _ = write!(
        h,
        "<section id=\"tests\">\n<h2>The tests: polar plots, ISO 230-4 and diagnostics</h2>\n<p>\
         Per test: the four schemes' jig tests at one scale (Fig. 6), {} alone at its own \
         scale, its ISO 230-4 figures, and what makes up the uncalibrated error: each strut's \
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
        image(h, &t.schemes, "half");
        image(h, &t.polar, "half");
        if let Ok(Some(f)) = study.test_figure(scheme, &t.test, IterationSel::Last) {
            let _ = write!(
                h,
                "</div>\n<p>{}, last iteration: centre deviation {} µm, circularity {} µm (both \
                 directions, work offset zeroed at the first position; the test list's figures)</p>",
                scheme.label(),
                fmt_1(f.center_deviation_um),
                fmt_1(f.circularity_um)
            );
        } else {
            h.push_str("</div>\n");
        }
        h.push_str("<div class=\"pair\">");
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
        match crate::report::diagnostics(study, scheme, &t.test, Direction::Ccw) {
            Ok(d) => {
                let _ = writeln!(
                    h,
                    "<p>Its radial deviation, {} µm RMS {}, part by part: each strut's length \
                     and base joint together, and what the model leaves unexplained (the parts \
                     sum to the RMS, the shares to 100 %).</p>",
                    fmt_1(d.measured_rms_um),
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
                        "<tr><td>strut {}</td><td>{}</td><td>{:.0} %</td><td>{}</td></tr>",
                        s.strut,
                        fmt_1(s.part_um),
                        s.share_pct,
                        esc(&s.words)
                    );
                }
                let _ = writeln!(
                    h,
                    "<tr><td>unexplained</td><td>{}</td><td>{:.0} %</td><td>set-up, noise, ΔP \
                     and what the identification missed</td></tr>",
                    fmt_1(d.unexplained_part_um),
                    d.unexplained_share_pct
                );
                h.push_str("</table>");
            }
            Err(e) => {
                let _ = write!(h, "<p>No diagnostics: {}</p>", esc(&e.to_string()));
            }
        }
        h.push_str("</div>\n</article>\n");
    }
    h.push_str("</section>\n");
}
