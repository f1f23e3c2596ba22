//! The report as a calibration certificate: `report --meta FILE` puts the certificate's fields
//! and every tolerance's PASS or FAIL on page one, and the report prints to A4 in Chromium with
//! no page under a quarter full, no heading at a page's foot, each test whole on one page and
//! the polar plots' labels at 7 pt or more. The printed pages are read back with Debian's
//! `poppler-utils` (`pdftotext`, `pdftoppm`, `pdfimages`), as a person would read the paper.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

mod common;
use common::browser::Browser;

use hexacal::evaluation::IterationSel;
use hexacal::measurement::Scheme;

fn hexacal(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(args)
        .output()
        .expect("running hexacal")
}

fn tool(program: &str, args: &[&str]) -> Vec<u8> {
    let out = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "{program} must be installed (Debian's `poppler-utils`; .ci/run installs it): {e}"
            )
        });
    assert!(
        out.status.success(),
        "{program} {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// One printed page as `pdftotext -bbox-layout` reads it: its height and its lines (bottom
/// edge in points from the top, text), top to bottom.
struct Page {
    height: f64,
    lines: Vec<(f64, String)>,
}

fn attr(tag: &str, name: &str) -> f64 {
    let key = format!("{name}=\"");
    tag.split(&key)
        .nth(1)
        .and_then(|r| r.split('"').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

fn pages_of(bbox: &str) -> Vec<Page> {
    bbox.split("<page ")
        .skip(1)
        .map(|p| {
            let height = attr(p, "height");
            let mut lines: Vec<(f64, String)> = p
                .split("<line ")
                .skip(1)
                .map(|l| {
                    let y = attr(l, "yMax");
                    let words: Vec<&str> = l
                        .split("<word ")
                        .skip(1)
                        .filter_map(|w| w.split('>').nth(1)?.split('<').next())
                        .collect();
                    let text = words
                        .join(" ")
                        .replace("&apos;", "'")
                        .replace("&quot;", "\"")
                        .replace("&lt;", "<")
                        .replace("&gt;", ">")
                        .replace("&amp;", "&");
                    (y, text)
                })
                .collect();
            lines.sort_by(|a, b| a.0.total_cmp(&b.0));
            Page { height, lines }
        })
        .collect()
}

/// The lowest inked row of each page as a fraction of the page's height, from the pages
/// rendered grey at 20 dpi (text, tables and images alike).
fn ink_bottoms(pdf: &Path, dir: &Path) -> Vec<f64> {
    let prefix = dir.join("page");
    tool(
        "pdftoppm",
        &[
            "-r",
            "20",
            "-gray",
            pdf.to_str().expect("path"),
            prefix.to_str().expect("path"),
        ],
    );
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("pages")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "pgm"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|f| {
            let bytes = std::fs::read(f).expect("a page");
            // P5, width, height, maximum, then the pixels.
            let mut fields = Vec::new();
            let mut at = 0;
            while fields.len() < 4 {
                while bytes[at].is_ascii_whitespace() {
                    at += 1;
                }
                let start = at;
                while !bytes[at].is_ascii_whitespace() {
                    at += 1;
                }
                fields.push(String::from_utf8_lossy(&bytes[start..at]).into_owned());
            }
            let w: usize = fields[1].parse().expect("width");
            let h: usize = fields[2].parse().expect("height");
            let pixels = &bytes[at + 1..];
            let lowest = (0..h)
                .rev()
                .find(|&y| pixels[y * w..(y + 1) * w].iter().any(|&v| v < 200))
                .unwrap_or(0);
            (lowest + 1) as f64 / h as f64
        })
        .collect()
}

#[test]
fn the_certificate_prints_its_verdicts_on_page_one_and_paginates_cleanly() {
    let dir = tempfile::tempdir().expect("temp dir");
    // Limits at the median centre deviation: some tests pass, some fail.
    let study = common::builtin_study();
    let figures = study
        .test_figures(Scheme::Proposed, IterationSel::Last)
        .expect("figures");
    let mut centres: Vec<f64> = figures
        .iter()
        .filter_map(|(_, f)| f.as_ref().map(|f| f.center_deviation_um))
        .collect();
    centres.sort_by(f64::total_cmp);
    let limit = (centres[centres.len() / 2] * 10.0).round() / 10.0;
    let meta = dir.path().join("meta.toml");
    std::fs::write(
        &meta,
        format!(
            "[certificate]\ncustomer = \"Acme Aerospace\"\nsite = \"Hall 3\"\nmachine_serial = \
             \"PM600-0042\"\ncontroller = \"LinuxCNC 2.9\"\noperator = \"J. Doe\"\nballbar_model \
             = \"QC20-W\"\nballbar_serial = \"BB-1234\"\nballbar_calibrated = 2026-06-01\n\
             ballbar_uncertainty_um = 0.5\ntemperature_c = 20.4\nmeasured_on = \"2026-12-18\"\n\n\
             [tolerance]\ncentre_deviation_um = {limit}\ncircularity_um = 50\n\
             parallelity_um = 1000\n"
        ),
    )
    .expect("meta");
    let report = dir.path().join("report.html");
    let out = hexacal(&[
        "report",
        "--cpu",
        "--meta",
        meta.to_str().expect("path"),
        "--out",
        report.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "report: {}",
        String::from_utf8_lossy(&out.stderr)
    );

    let mut b = Browser::start(&dir.path().join("profile"));
    b.open(&format!("file://{}", report.display()));
    // The verdict table as shown: every row's word agrees with its value and limit.
    let rows = b.evaluate(
        "Array.from(document.querySelectorAll('table.verdicts tr')).map(r => \
         Array.from(r.cells).map(c => c.innerText.trim()))",
    );
    let rows = rows.as_array().expect("rows");
    let mut words = Vec::new();
    for r in rows.iter().filter_map(Value::as_array) {
        let cells: Vec<&str> = r.iter().filter_map(Value::as_str).collect();
        // test, then (value, limit, verdict) per figure.
        for triple in cells.get(1..).unwrap_or(&[]).chunks(3) {
            let [v, l, w] = triple else { continue };
            let (Ok(v), Ok(l)) = (v.parse::<f64>(), l.parse::<f64>()) else {
                continue;
            };
            let w = w.trim_end_matches('*');
            assert_eq!(w, if v <= l { "PASS" } else { "FAIL" }, "row {cells:?}");
            words.push(w.to_string());
        }
    }
    // 15 tests × 2 figures, and parallelity.
    assert_eq!(words.len(), 31, "judged figures: {rows:?}");
    assert!(words.iter().any(|w| w == "PASS") && words.iter().any(|w| w == "FAIL"));
    let overall = b.evaluate("document.querySelector('p.overall').innerText");
    assert!(
        overall
            .as_str()
            .is_some_and(|t| t.contains("Overall: FAIL")),
        "{overall}"
    );
    let headings = b.evaluate(
        "Array.from(document.querySelectorAll('h1, h2, h3')).map(h => h.innerText.trim())",
    );
    let headings: Vec<String> = headings
        .as_array()
        .expect("headings")
        .iter()
        .filter_map(|h| {
            h.as_str()
                .map(|s| s.split_whitespace().collect::<Vec<_>>().join(" "))
        })
        .collect();
    let pdf = b.print_pdf();
    let problems = b.problems();
    assert!(problems.is_empty(), "console errors: {problems:?}");
    drop(b);
    let pdf_path = dir.path().join("report.pdf");
    std::fs::write(&pdf_path, &pdf).expect("writing the PDF");
    let bbox_path = dir.path().join("bbox.html");
    tool(
        "pdftotext",
        &[
            "-bbox-layout",
            pdf_path.to_str().expect("path"),
            bbox_path.to_str().expect("path"),
        ],
    );
    let pages = pages_of(&std::fs::read_to_string(&bbox_path).expect("bbox"));
    assert!(!pages.is_empty(), "no page read back");

    // Page one: the certificate's fields and the verdict.
    let one: String = pages[0]
        .lines
        .iter()
        .map(|(_, t)| t.as_str())
        .collect::<Vec<_>>()
        .join("\n");
    for field in [
        "Acme Aerospace",
        "Hall 3",
        "PM600-0042",
        "LinuxCNC 2.9",
        "J. Doe",
        "QC20-W, serial BB-1234",
        "2026-06-01",
        "0.5 µm",
        "20.4 °C",
        "2026-12-18",
        "Overall: FAIL",
        "PASS",
    ] {
        assert!(one.contains(field), "page one lacks `{field}`:\n{one}");
    }

    // No heading is a page's last line.
    for (k, p) in pages.iter().enumerate() {
        let Some((_, last)) = p.lines.last() else {
            continue;
        };
        let last = last.trim();
        assert!(
            !headings
                .iter()
                .any(|h| h == last || (last.contains(' ') && h.ends_with(last))),
            "page {} ends with the heading `{last}`",
            k + 1
        );
    }

    // Each test whole on one page: its heading, its set-up and its diagnostics' last row.
    let tests = study.plan.test_names();
    for t in &tests {
        let heading = format!("Test {t}");
        let on: Vec<usize> = pages
            .iter()
            .enumerate()
            .filter(|(_, p)| p.lines.iter().any(|(_, l)| l.trim() == heading))
            .map(|(k, _)| k)
            .collect();
        assert_eq!(on.len(), 1, "`{heading}` on pages {on:?}");
        let p = &pages[on[0]];
        for part in ["set-up", "ISO 230-4", "unexplained"] {
            assert!(
                p.lines.iter().any(|(_, l)| l.contains(part)),
                "`{part}` of {heading} is not on its page"
            );
        }
    }

    // No page under a quarter full (the page's printable height, 14 mm margins top and
    // bottom), and the page count what the content needs: a page per test and few more.
    let bottoms = ink_bottoms(&pdf_path, dir.path());
    assert_eq!(bottoms.len(), pages.len());
    let margin = 14.0 / 297.0;
    let fills: Vec<f64> = bottoms
        .iter()
        .map(|b| (b - margin) / (1.0 - 2.0 * margin))
        .collect();
    for (k, f) in fills.iter().enumerate() {
        assert!(*f >= 0.25, "page {} is {:.0} % full", k + 1, f * 100.0);
    }
    let mean = fills.iter().sum::<f64>() / fills.len() as f64;
    assert!(mean >= 0.7, "pages {:.0} % full on average", mean * 100.0);
    assert!(
        pages.len() <= tests.len() + 12,
        "{} pages for {} tests",
        pages.len(),
        tests.len()
    );

    // The polar plots' labels at 7 pt or more as printed: the label's pixels at the image's
    // printed resolution.
    let list = String::from_utf8_lossy(&tool(
        "pdfimages",
        &["-list", pdf_path.to_str().expect("path")],
    ))
    .into_owned();
    let mut polar = 0;
    for line in list.lines().skip(2) {
        let f: Vec<&str> = line.split_whitespace().collect();
        // page num type width height color comp bpc enc interp object ID x-ppi y-ppi …
        if f.len() < 14 || f[2] != "image" {
            continue;
        }
        let page: usize = f[0].parse().expect("page");
        let (w, ppi): (f32, f32) = (f[3].parse().expect("width"), f[12].parse().expect("ppi"));
        let on_test_page = pages[page - 1]
            .lines
            .iter()
            .any(|(_, l)| l.starts_with("Test ") && l.len() <= 8);
        if !on_test_page || w != 560.0 {
            continue;
        }
        polar += 1;
        let px = hexacal::app::polar_label_px(w - 2.0 * hexacal::app::PLOT_MARGIN_PX);
        let pt = px * 72.0 / ppi;
        assert!(
            pt >= 7.0,
            "page {page}: polar labels at {pt:.1} pt ({ppi} ppi)"
        );
    }
    assert_eq!(polar, 2 * tests.len(), "polar images found:\n{list}");
    assert!(pages.iter().all(|p| p.height > 800.0));
}

#[test]
fn a_meta_file_with_an_unknown_key_or_a_wrong_unit_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("report.html");
    for (text, expected) in [
        ("[certificate]\ncolour = \"red\"\n", "colour"),
        ("[tolerance]\nroundness_um = 3\n", "roundness_um"),
        ("[certficate]\ncustomer = \"Acme\"\n", "certficate"),
        ("[certificate]\ntemperature_c = 68\n", "°C"),
        (
            "[certificate]\nmeasured_on = \"2026-13-01\"\n",
            "YYYY-MM-DD",
        ),
        ("[certificate]\nballbar_calibrated = 2026-02-30\n", "date"),
        (
            "[certificate]\nmeasured_on = 2026-12-18T10:00:00\n",
            "YYYY-MM-DD",
        ),
        ("[tolerance]\ncircularity_um = 0.01\n", "mm?"),
    ] {
        let meta = dir.path().join("meta.toml");
        std::fs::write(&meta, text).expect("meta");
        let r = hexacal(&[
            "report",
            "--cpu",
            "--meta",
            meta.to_str().expect("path"),
            "--out",
            out.to_str().expect("path"),
        ]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{text}: accepted");
        assert!(
            stderr.contains("meta.toml") && stderr.contains(expected),
            "{text}: {stderr}"
        );
        assert!(!out.exists(), "{text}: a report was written");
    }
}
