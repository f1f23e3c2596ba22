//! What every table, plot and report shows, built once from a [`crate::study::Study`] as data:
//! Table III beside the paper with the best values marked, Fig. 7, the identified parameters
//! with their uncertainty and correlations, and the round scales the plots use. The command
//! line, the app's tabs (and the HTML report) only format these; none of them computes a
//! figure of its own.
//!
//! A new section is one new file here with a builder from the study, and a formatter where it
//! is shown.

pub mod certificate;
pub mod demo;
pub mod diagnostics;
pub mod fig7;
pub mod html;
mod html_certificate;
mod html_history;
mod html_parts;
mod html_tests;
pub mod iso;
pub mod json;
pub mod parameters;
pub mod scale;
pub mod table3;
pub mod verify;

pub use certificate::{Judgement, ReportMeta, judge};
pub use diagnostics::{Contribution, Diagnostics, DiagnosticsError, diagnostics};
pub use fig7::{Fig7, fig7};
pub use html::{ReportImage, ReportInputs, TestImages, document, report_scheme};
pub use html_parts::blind_sentence;
pub use iso::{IsoDirection, IsoField, IsoFigures, iso_230_4};
pub use parameters::{ParameterRow, ParameterTable, budget_summary, parameter_table};
pub use scale::{round_1_2_5, round_up_1_2_5};
pub use table3::{Cell, Table3, Table3Row, Table3Section, table3};
pub use verify::{Figures, VerifyReport, VerifyRow, verify};

/// [`fmt_1`] with a true minus sign (−), as printed figures have it: for pages and images,
/// not for text a script parses.
pub fn fmt_1m(v: f64) -> String {
    fmt_1(v).replacen('-', "−", 1)
}

/// A share in per cent, whole, with a true minus sign and never "−0".
pub fn fmt_pct(v: f64) -> String {
    let r = v.round();
    format!("{:.0} %", if r == 0.0 { 0.0 } else { r }).replacen('-', "−", 1)
}

/// `v` with one decimal, never "-0.0" (a value that rounds to zero reads 0.0).
pub fn fmt_1(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let r = (v * 10.0).round() / 10.0;
    format!("{:.1}", if r == 0.0 { 0.0 } else { r })
}
