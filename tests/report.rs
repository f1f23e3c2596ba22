//! The HTML report in a real browser: `hexacal report` on the built-in study, opened in headless
//! Chromium over the DevTools protocol. No console error, every image decoded, a screenshot, a
//! print to PDF with A4 pages, the embedded figures equal to `reproduce --json`, and the file
//! within 5 MB. Without Chromium the test fails: `.ci/run` installs it.

use std::process::Command;

use base64::Engine as _;
use serde_json::{Value, json};

mod common;
use common::browser::Browser;

/// Where two JSON documents first differ (numbers compared as the doubles a browser reads; a
/// whole number is the same whether written `-260` or `-260.0`).
fn first_difference(a: &Value, b: &Value, at: &str) -> Option<String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            (x.as_f64() != y.as_f64()).then(|| format!("{at}: {x} against {y}"))
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Some(format!("{at}: {} items against {}", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (x, y))| first_difference(x, y, &format!("{at}[{i}]")))
        }
        (Value::Object(x), Value::Object(y)) => {
            if x.len() != y.len() {
                return Some(format!("{at}: {} keys against {}", x.len(), y.len()));
            }
            x.iter().find_map(|(k, v)| match y.get(k) {
                Some(w) => first_difference(v, w, &format!("{at}.{k}")),
                None => Some(format!("{at}.{k}: missing")),
            })
        }
        _ => (a != b).then(|| format!("{at}: {a} against {b}")),
    }
}

fn hexacal(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(args)
        .output()
        .expect("running hexacal");
    assert!(
        out.status.success(),
        "hexacal {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn the_report_opens_in_a_real_browser_prints_to_a4_and_holds_the_reproduced_figures() {
    let dir = tempfile::tempdir().expect("temp dir");
    let report = dir.path().join("report.html");
    let report_s = report.to_str().expect("path");
    hexacal(&["report", "--cpu", "--out", report_s]);
    let html = std::fs::read_to_string(&report).expect("the report");
    assert!(html.len() <= 5_000_000, "{} bytes", html.len());
    // Self-contained: nothing is fetched.
    for outside in [
        "src=\"http",
        "href=\"http",
        "src=\"//",
        "@import",
        "url(http",
    ] {
        assert!(
            !html.contains(outside),
            "the report refers outside: {outside}"
        );
    }
    let reproduced: Value =
        serde_json::from_slice(&hexacal(&["reproduce", "--json"]).stdout).expect("reproduce JSON");

    let mut b = Browser::start(&dir.path().join("profile"));
    b.open(&format!("file://{report_s}"));

    // Every image decoded.
    let images = b.evaluate(
        "Promise.all(Array.from(document.images).map(i => i.decode().then(() => \
         [i.naturalWidth, i.naturalHeight], () => [0, 0])))",
    );
    let images = images.as_array().expect("image list");
    let in_file = html.matches("<img ").count();
    assert_eq!(images.len(), in_file);
    // Two polar plots per test, the 3D views and the study's plots.
    assert!(images.len() >= 2 * 15 + 2, "{} images", images.len());
    for (k, wh) in images.iter().enumerate() {
        assert!(
            wh[0].as_u64().unwrap_or(0) > 0 && wh[1].as_u64().unwrap_or(0) > 0,
            "image {k} not decoded: {wh}"
        );
    }

    // The embedded figures are reproduce's, and the page shows them; beside them, the input
    // files that remake the study.
    let mut embedded =
        b.evaluate("JSON.parse(document.getElementById('hexacal-data').textContent)");
    let bundle = embedded
        .as_object_mut()
        .and_then(|m| m.remove("study_bundle"))
        .expect("the report carries its study");
    assert_eq!(bundle["format"], json!("hexacal-study-1"));
    if let Some(at) = first_difference(&embedded, &reproduced, "") {
        panic!("the report's figures differ from reproduce --json at {at}");
    }
    let proposed = reproduced["schemes"]
        .as_array()
        .and_then(|s| s.iter().find(|x| x["scheme"] == json!("proposed")))
        .expect("proposed");
    let mean = proposed["mean_center_deviation_um"].as_f64().expect("mean");
    let text = b.evaluate("document.body.innerText");
    let text = text.as_str().expect("text");
    assert!(
        text.contains(&format!("to {} µm", hexacal::report::fmt_1(mean))),
        "the verdict does not give Proposed's mean centre deviation {mean:.1}"
    );
    for heading in [
        "Table III",
        "Fig. 7",
        "ISO 230-4",
        "Parameters ± σ",
        "Correlations",
        "blind directions",
        "The compensation",
        "Workspace accuracy",
        "Data sources",
    ] {
        assert!(text.contains(heading), "no `{heading}` in the report");
    }

    // A screenshot of the page as shown, and the print.
    let shot = b.call("Page.captureScreenshot", json!({"format": "png"}));
    let shot = base64::engine::general_purpose::STANDARD
        .decode(shot["data"].as_str().expect("data"))
        .expect("base64");
    let shot = image::load_from_memory(&shot).expect("a PNG").to_rgb8();
    let first = shot.get_pixel(0, 0);
    assert!(
        shot.pixels().filter(|p| *p != first).count() > 1000,
        "the screenshot is blank"
    );
    let pdf = b.print_pdf();
    std::fs::write(dir.path().join("report.pdf"), &pdf).expect("writing the PDF");
    let pdf_text = String::from_utf8_lossy(&pdf);
    let pages = pdf_text
        .match_indices("/Type /Page")
        .filter(|(i, _)| !pdf_text[i + 11..].starts_with('s'))
        .count();
    // Each of the eight parts starts a page; the fifteen tests take at least a page for two.
    assert!((8 + 15 / 2..=60).contains(&pages), "{pages} pages");
    // A4: 595 × 842 points.
    let boxes: Vec<Vec<f64>> = pdf_text
        .match_indices("/MediaBox [")
        .map(|(i, _)| {
            let rest = &pdf_text[i + 11..];
            let end = rest.find(']').unwrap_or(0);
            rest[..end]
                .split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect()
        })
        .collect();
    assert!(boxes.len() >= pages, "{} page boxes", boxes.len());
    for b in &boxes {
        assert!(
            b.len() == 4 && (b[2] - 595.3).abs() < 1.5 && (b[3] - 841.9).abs() < 1.5,
            "not A4: {b:?}"
        );
    }

    // No console message, error or exception from the page.
    let problems = b.problems();
    assert!(problems.is_empty(), "console errors: {problems:?}");
}
