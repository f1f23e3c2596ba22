//! The calibration report as one self-contained HTML file: images embedded as data URIs, no
//! script or font fetched, A4 print CSS with a page per part. Summary first (machine, plan,
//! data sources with their SHA-256, date, version, command line, verdict), then Table III,
//! Fig. 7, each test's polar plots with its ISO 230-4 figures and ranked diagnostics, the 3D
//! views, the identification (convergence, parameters ± σ, correlations, singular values with
//! the blind directions explained) and the compensation sent to the controller. The study's
//! JSON (what `reproduce --json` prints) is embedded too, so a script reads the same figures.
//! Images are made elsewhere (the app's plots, the renderer's snapshots) and handed in.

use std::fmt::Write as _;

use base64::Engine as _;

use super::html_parts::{esc, heat_colour, verdict};
use super::html_tests::tests_part;
use crate::input::InputFile;
use crate::measurement::Scheme;
use crate::report::{VerifyReport, fmt_1m};
use crate::study::Study;

/// A PNG to embed.
#[derive(Clone, Debug)]
pub struct ReportImage {
    /// The PNG bytes.
    pub png: Vec<u8>,
    /// Width and height, pixels.
    pub size: (u32, u32),
    /// What it shows, in words (its alt text and caption).
    pub caption: String,
}

/// One test's plots.
#[derive(Clone, Debug)]
pub struct TestImages {
    /// Test name.
    pub test: String,
    /// Every scheme's jig test overlaid at one scale (Fig. 6).
    pub schemes: ReportImage,
    /// The report's scheme alone, scaled to what it shows.
    pub polar: ReportImage,
}

/// Everything the report is made of besides the study.
#[derive(Clone, Debug, Default)]
pub struct ReportInputs {
    /// The files the study was made from, with their SHA-256 (empty: all built-in).
    pub sources: Vec<(String, InputFile)>,
    /// The command line (or the app's action) that made the report.
    pub command: String,
    /// The date, UTC (`YYYY-MM-DD`).
    pub date: String,
    /// The scheme the report follows (its identification is the compensation).
    pub scheme: Option<Scheme>,
    /// Per-test plots.
    pub tests: Vec<TestImages>,
    /// 3D views.
    pub views: Vec<ReportImage>,
    /// RMS residual per iteration.
    pub convergence: Option<ReportImage>,
    /// Parameters ± σ.
    pub parameters: Option<ReportImage>,
    /// Singular values.
    pub singular: Option<ReportImage>,
    /// Fig. 7.
    pub flatness: Option<ReportImage>,
    /// The workspace accuracy map of the report's scheme.
    pub workspace: Option<ReportImage>,
    /// A designed plan and the Plan tab's picture of it.
    pub design: Option<(std::sync::Arc<crate::study::design::Design>, ReportImage)>,
    /// A Monte Carlo of the schemes and its box plot.
    pub montecarlo: Option<(
        std::sync::Arc<crate::study::montecarlo::MonteCarlo>,
        ReportImage,
    )>,
    /// The measurement after the compensation against the one before, when there is one.
    pub after: Option<VerifyReport>,
    /// The compensation as sent to the controller: (what it is, its text).
    pub compensation: Option<(String, String)>,
    /// The certificate's fields and tolerances (`report --meta`).
    pub meta: Option<super::ReportMeta>,
    /// The machine's records in its history, oldest first, and the history's file.
    pub history: Option<(Vec<crate::history::Record>, String)>,
    /// The study as JSON.
    pub json: String,
}

/// The report's scheme: the one asked for, the measured scheme of measured data, or Proposed.
pub fn report_scheme(study: &Study, asked: Option<Scheme>) -> Scheme {
    asked
        .or_else(|| study.measured.as_ref().map(|m| m.scheme))
        .unwrap_or(Scheme::Proposed)
}

/// The report of `study`.
pub fn document(study: &Study, inputs: &ReportInputs) -> String {
    let scheme = report_scheme(study, inputs.scheme);
    let mut h = String::with_capacity(1 << 20);
    let title = format!("hexacal calibration report — {}", study.machine.name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta \
         name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n\
         <style>{CSS}</style>\n</head>\n<body>\n",
        esc(&title)
    );
    summary(&mut h, study, inputs, scheme, &title);
    table3_part(&mut h, study);
    flatness_part(&mut h, study, inputs);
    workspace_part(&mut h, study, inputs);
    montecarlo_part(&mut h, inputs);
    super::html_parts::design_part(&mut h, inputs);
    tests_part(&mut h, study, inputs, scheme);
    views_part(&mut h, inputs);
    identification_part(&mut h, study, inputs, scheme);
    compensation_part(&mut h, inputs);
    if let Some((records, file)) = &inputs.history {
        super::html_history::history_part(&mut h, records, file);
    }
    // The figures as data, as `reproduce --json` prints them ("</" is escaped so that no value
    // can close the element).
    let _ = write!(
        h,
        "<script type=\"application/json\" id=\"hexacal-data\">{}</script>\n</body>\n</html>\n",
        inputs.json.replace("</", "<\\/")
    );
    h
}

pub(super) fn image(h: &mut String, img: &ReportImage, class: &str) {
    let data = base64::engine::general_purpose::STANDARD.encode(&img.png);
    let _ = writeln!(
        h,
        "<figure class=\"{class}\"><img src=\"data:image/png;base64,{data}\" width=\"{}\" \
         height=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
        img.size.0,
        img.size.1,
        esc(&img.caption),
        esc(&img.caption)
    );
}

fn summary(h: &mut String, study: &Study, inputs: &ReportInputs, scheme: Scheme, title: &str) {
    let _ = write!(h, "<section id=\"summary\">\n<h1>{}</h1>\n", esc(title));
    let data = match &study.measured {
        Some(m) => format!("measured: {}", m.source),
        None => format!(
            "simulated: scenario {} ({})",
            study.scenario.name, study.scenario.description
        ),
    };
    let rows = [
        ("Machine", study.machine.name.clone()),
        ("Test plan", study.plan.name.clone()),
        ("Data", data),
        ("Identification followed", scheme.label().to_string()),
        ("Date (UTC)", inputs.date.clone()),
        ("hexacal", env!("CARGO_PKG_VERSION").to_string()),
        ("Command", inputs.command.clone()),
    ];
    h.push_str("<table class=\"facts\">\n");
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><th>{k}</th><td>{}</td></tr>", esc(&v));
    }
    h.push_str("</table>\n");
    super::html_certificate::certificate_part(h, study, inputs, scheme);
    h.push_str("<h2>Verdict</h2>\n");
    for line in verdict(study, scheme, inputs.after.as_ref()) {
        let _ = writeln!(h, "<p class=\"verdict\">{}</p>", esc(&line));
    }
    if let Some(after) = &inputs.after {
        h.push_str("<h3>Before and after the compensation</h3>\n");
        h.push_str(
            "<table class=\"num\"><tr><th>test</th><th>centre before</th><th>centre after</th>\
             <th>predicted</th><th>G before</th><th>G after</th><th>predicted</th></tr>\n",
        );
        for r in &after.rows {
            let p = |f: fn(&crate::report::Figures) -> f64| {
                r.predicted.as_ref().map_or("—".into(), |x| fmt_1m(f(x)))
            };
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&r.test),
                fmt_1m(r.before.center_deviation_um),
                fmt_1m(r.after.center_deviation_um),
                p(|x| x.center_deviation_um),
                fmt_1m(r.before.circularity_um),
                fmt_1m(r.after.circularity_um),
                p(|x| x.circularity_um),
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Data sources</h2>\n");
    if inputs.sources.is_empty() {
        h.push_str("<p>Built-in machine, plan and scenario: no file was read.</p>\n");
    } else {
        h.push_str(
            "<table class=\"sources\"><tr><th>role</th><th>file</th><th>SHA-256</th></tr>\n",
        );
        for (role, f) in &inputs.sources {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td class=\"hash\">{}</td></tr>",
                esc(role),
                esc(&f.file),
                esc(&f.sha256)
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("</section>\n");
}

fn table3_part(h: &mut String, study: &Study) {
    let t = crate::report::table3(study);
    h.push_str(
        "<section id=\"table3\">\n<h2>Table III: the jig tests after each scheme's calibration</h2>\n\
         <p>µm; each cell is this study's value, the paper's beside it in grey; ★ marks the \
         best of its row at the shown precision (ties all marked).</p>\n",
    );
    let _ = writeln!(h, "<p>{}</p>", esc(&t.note()));
    for s in &t.sections {
        let _ = write!(
            h,
            "<h3>{}</h3>\n<table class=\"num t3\"><tr><th>pos</th>",
            esc(s.title)
        );
        for col in 0..t.schemes.len() {
            let _ = write!(h, "<th>{}</th>", esc(&t.heading(col)));
        }
        h.push_str("</tr>\n");
        for row in s.rows.iter().chain([&s.mean, &s.max]) {
            let cls = if row.label == "mean" || row.label == "max" {
                " class=\"sum\""
            } else {
                ""
            };
            let _ = write!(h, "<tr{cls}><td>{}</td>", esc(&row.label));
            for c in &row.cells {
                let v = c.value_um.map_or("—".into(), fmt_1m);
                let star = if c.best { "★" } else { "" };
                let paper = c.paper_um.map_or("—".into(), fmt_1m);
                let _ = write!(
                    h,
                    "<td><span class=\"v\">{v}</span>{star} <span class=\"paper\">{paper}</span></td>"
                );
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
    h.push_str("</section>\n");
}

fn flatness_part(h: &mut String, study: &Study, inputs: &ReportInputs) {
    let fig = crate::report::fig7(study);
    h.push_str("<section id=\"fig7\">\n<h2>Fig. 7: flatness and parallelity</h2>\n");
    if let Some(img) = &inputs.flatness {
        image(h, img, "wide");
    }
    h.push_str("<table class=\"num\"><tr><th>µm (paper)</th>");
    for s in &fig.schemes {
        let _ = write!(h, "<th>{}</th>", s.scheme.label());
    }
    h.push_str("</tr>\n");
    for (name, get) in [
        (
            "flatness",
            (|s: &crate::report::fig7::Fig7Scheme| (s.flatness_um, s.paper_flatness_um))
                as fn(&crate::report::fig7::Fig7Scheme) -> (f64, Option<f64>),
        ),
        ("parallelity", |s| {
            (s.parallelity_um, s.paper_parallelity_um)
        }),
    ] {
        let _ = write!(h, "<tr><td>{name}</td>");
        for s in &fig.schemes {
            let (v, p) = get(s);
            let _ = write!(
                h,
                "<td>{} <span class=\"paper\">{}</span></td>",
                fmt_1m(v),
                p.map_or("—".into(), fmt_1m)
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n</section>\n");
}

fn workspace_part(h: &mut String, study: &Study, inputs: &ReportInputs) {
    h.push_str(
        "<section id=\"workspace\">\n<h2>Workspace accuracy</h2>\n<p>The tool tip's position and \
         orientation error over the workspace (a grid on three planes through the Z range, every \
         tool of the plan, A and B at the extremes of its range) when the controller runs each \
         scheme's model, after the work offset is zeroed at each tool's first test: Fig. 7 \
         generalised. Against the truth for simulated data; ±1σ from the identification's \
         covariance and the platform joints' ΔP for any (for Conv-A and Conv-B only in the \
         directions their tests see).</p>\n<table class=\"num\"><tr><th>scheme</th><th>worst µm</th>\
         <th>RMS µm</th><th>worst µrad</th><th>RMS µrad</th><th>worst ±1σ µm</th>\
         <th>offset zeroed µm (blind part)</th></tr>\n",
    );
    for s in Scheme::ALL {
        let Some(m) = crate::report::json::workspace_of(study, s) else {
            continue;
        };
        let c = |v: Option<f64>| v.map_or("—".into(), fmt_1m);
        let offsets: Vec<String> = m
            .offsets
            .iter()
            .map(|o| {
                let z = |v: Option<[f64; 3]>| c(v.map(|v| v[2]));
                format!(
                    "tool {:.0}: Z {} ({})",
                    o.tool_mm,
                    z(o.offset_um),
                    z(o.blind_um)
                )
            })
            .collect();
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            s.label(),
            c(m.worst_um),
            c(m.rms_um),
            c(m.worst_orientation_urad),
            c(m.rms_orientation_urad),
            c(m.worst_sigma_um),
            esc(&offsets.join("; "))
        );
    }
    h.push_str("</table>\n");
    if let Some(img) = &inputs.workspace {
        image(h, img, "wide");
    }
    h.push_str("</section>\n");
}

fn montecarlo_part(h: &mut String, inputs: &ReportInputs) {
    let Some((mc, img)) = &inputs.montecarlo else {
        return;
    };
    let _ = write!(
        h,
        "<section id=\"montecarlo\">\n<h2>Monte Carlo of the schemes</h2>\n<p>{} random truths \
         (σ ΔL {} µm, ΔQ {} µm, ΔP {} µm, seed {}), each with its own set-up, jig and noise \
         draws, through all four schemes: the median and 5–95 % of each figure, µm.</p>\n",
        mc.runs.len(),
        mc.sigma_um[0],
        mc.sigma_um[1],
        mc.sigma_um[2],
        mc.seed
    );
    image(h, img, "wide");
    h.push_str(
        "<table class=\"num\"><tr><th>figure</th><th>median</th><th>5 %</th><th>95 %</th></tr>\n",
    );
    for d in &mc.distributions {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
            esc(&d.figure),
            d.median,
            d.p5,
            d.p95
        );
    }
    h.push_str("</table>\n</section>\n");
}

fn views_part(h: &mut String, inputs: &ReportInputs) {
    if inputs.views.is_empty() {
        return;
    }
    h.push_str("<section id=\"views\">\n<h2>The machine and the error trajectories</h2>\n");
    for v in &inputs.views {
        image(h, v, "wide");
    }
    h.push_str("</section>\n");
}

fn identification_part(h: &mut String, study: &Study, inputs: &ReportInputs, scheme: Scheme) {
    let Some(id) = study.result(scheme).and_then(|r| r.identification.as_ref()) else {
        return;
    };
    let _ = write!(
        h,
        "<section id=\"identification\">\n<h2>Identification ({})</h2>\n<p>{} iterations, {}; \
         residual σ {} µm over {} samples; rank {} of {} free parameters.</p>\n",
        scheme.label(),
        id.iterations(),
        if id.converged {
            "converged"
        } else {
            "not converged"
        },
        fmt_1m(id.uncertainty.residual_sigma_um),
        id.samples,
        id.observability.rank,
        id.observability.free
    );
    if let Some(img) = &inputs.convergence {
        image(h, img, "half");
    }
    if let Some(img) = &inputs.parameters {
        image(h, img, "wide");
    }
    let truth = study.measured.is_none().then_some(&study.scenario.truth);
    let table = crate::report::parameter_table(id, id.iterations(), truth);
    let _ = write!(
        h,
        "<h3>Parameters ± σ</h3>\n<p>{}</p>\n",
        esc(&crate::report::budget_summary(&id.uncertainty))
    );
    if let Some(w) = &table.warning {
        let _ = writeln!(h, "<p><strong>Warning:</strong> {}</p>", esc(w));
    }
    h.push_str("<table class=\"num params\"><tr><th>parameter</th><th>identified µm</th><th>± σ µm</th><th>noise only ± µm</th><th>largest source</th>");
    if truth.is_some() {
        h.push_str("<th>truth µm</th><th>its observable part µm</th>");
    }
    h.push_str("</tr>\n");
    for r in &table.rows {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td>",
            esc(&r.name),
            fmt_1m(r.value_um),
            fmt_1m(r.std_um),
            r.noise_only_std_um,
            esc(&r.main_source_label())
        );
        if let (Some(t), Some(o)) = (r.true_um, r.observable_true_um) {
            let _ = write!(h, "<td>{}</td><td>{}</td>", fmt_1m(t), fmt_1m(o));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    if truth.is_some() {
        h.push_str(
            "<p>The identification recovers the truth's observable part; what differs from the \
             raw truth lies along the blind directions below, which no test of this scheme \
             sees.</p>\n",
        );
    }
    h.push_str("<h3>Correlations</h3>\n<table class=\"heat\"><tr><th></th>");
    for r in &table.rows {
        let _ = write!(h, "<th>{}</th>", esc(&r.name));
    }
    h.push_str("</tr>\n");
    for (i, row) in table.correlation.iter().enumerate() {
        let name = table.rows.get(i).map_or("", |r| r.name.as_str());
        let _ = write!(h, "<tr><th>{}</th>", esc(name));
        for c in row {
            let _ = write!(
                h,
                "<td style=\"background:{}\" title=\"{c:.2}\">{}</td>",
                heat_colour(*c),
                if c.abs() >= 0.5 {
                    format!("{:.0}", c * 10.0)
                } else {
                    String::new()
                }
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str(
        "</table>\n<p class=\"note\">Correlation coefficients, red positive and blue negative; \
         the number is the coefficient × 10 where it is 0.5 or more in magnitude.</p>\n",
    );
    h.push_str("<h3>Singular values and blind directions</h3>\n");
    if let Some(img) = &inputs.singular {
        image(h, img, "half");
    }
    for r in &study.results {
        let Some(id) = &r.identification else {
            continue;
        };
        let o = &id.observability;
        let _ = write!(
            h,
            "<p><b>{}</b>: rank {} of {}, condition number {:.0}.",
            r.scheme.label(),
            o.rank,
            o.free,
            o.condition_number
        );
        if o.blind_directions.is_empty() {
            h.push_str(" No blind direction.</p>\n");
            continue;
        }
        h.push_str("</p>\n<ul>\n");
        for b in &o.blind_directions {
            let _ = writeln!(
                h,
                "<li><b>{}</b>: {}</li>",
                esc(&b.name),
                esc(&super::html_parts::blind_sentence(r.scheme, &b.name))
            );
        }
        h.push_str("</ul>\n");
    }
    h.push_str("</section>\n");
}

fn compensation_part(h: &mut String, inputs: &ReportInputs) {
    let Some((what, text)) = &inputs.compensation else {
        return;
    };
    let _ = write!(
        h,
        "<section id=\"compensation\">\n<h2>The compensation</h2>\n<p>{}</p>\n<pre>{}</pre>\n</section>\n",
        esc(what),
        esc(text)
    );
}

const CSS: &str = "
@page { size: A4; margin: 14mm 12mm; }
body { font-family: 'DejaVu Sans', 'Liberation Sans', Arial, sans-serif; font-size: 10pt;
  color: #1a1a1a; max-width: 190mm; margin: 0 auto; padding: 8px; }
h1 { font-size: 18pt; margin: 0 0 8px; }
h2 { font-size: 14pt; border-bottom: 1px solid #999; margin-top: 18px; }
h3 { font-size: 11pt; margin: 12px 0 4px; }
table { border-collapse: collapse; margin: 6px 0; }
th, td { padding: 2px 6px; border-bottom: 1px solid #ddd; text-align: left; }
table.num td { text-align: right; font-variant-numeric: tabular-nums; }
table.num td:first-child { text-align: left; }
tr.sum td { font-weight: bold; }
table.diag td:nth-child(-n+3) { white-space: nowrap; }
table.diag td:last-child { text-align: left; }
.paper { color: #888; font-size: 8.5pt; }
.hash { font-family: monospace; font-size: 7.5pt; word-break: break-all; }
.verdict { font-size: 11pt; }
.overall { font-size: 13pt; padding: 4px 8px; border: 2px solid; }
.overall.pass, td.pass { color: #0a6b2a; }
.overall.fail, td.fail { color: #b00020; }
td.pass, td.fail { font-weight: bold; }
figure { margin: 6px 0; }
figure img { max-width: 100%; height: auto; display: block; }
figcaption { font-size: 8.5pt; color: #555; }
figure.half { display: inline-block; width: 49%; vertical-align: top; }
figure.wide { width: 100%; }
.pair { display: flex; gap: 12px; align-items: flex-start; }
.pair > div.half { flex: 1 1 0; min-width: 0; }
table.setup th { font-weight: normal; color: #555; }
table.heat { font-size: 6.5pt; }
table.heat td { width: 14px; height: 14px; padding: 0; text-align: center; border: 1px solid #fff; }
table.heat th { padding: 0 2px; font-weight: normal; }
pre { font-size: 7.5pt; background: #f4f4f4; padding: 6px; white-space: pre-wrap; }
.note { font-size: 8.5pt; color: #555; }
/* The parts flow on from one another (a forced break leaves a part's last page nearly empty);
   a test is kept whole, and no heading is left at the foot of a page. */
article.test { break-inside: avoid; page-break-inside: avoid; }
figure, table, p { break-inside: avoid; }
h1, h2, h3 { break-after: avoid; page-break-after: avoid; }
@media print { body { max-width: none; padding: 0; } }
";
