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
         scale, its ISO 230-4 figures, and the parameters that drive the uncalibrated error, \
         largest first (each one's contribution to the radial deviation, from {}'s \
         identification).</p>\n",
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
                h.push_str(
                    "<table class=\"num diag\"><tr><th>parameter</th><th>RMS µm</th>\
                     <th>centre</th><th>form</th><th>share</th></tr>\n",
                );
                for c in d.contributions.iter().take(6) {
                    let _ = writeln!(
                        h,
                        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.0} %</td></tr>",
                        esc(&c.parameter),
                        fmt_1(c.rms_um),
                        fmt_1(c.centre_um),
                        fmt_1(c.form_um),
                        c.share_pct
                    );
                }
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
