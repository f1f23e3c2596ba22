//! The headless plots read as a person reads them, on the light theme and on the dark one.
//!
//! - By OCR: each `hexacal plot` image is read with Debian's `tesseract-ocr` (`.ci/run`
//!   installs it), and its labels and numbers must be found. Tesseract misses lone digits (an
//!   iteration axis's 0 1 2 3 4), so the ticks are checked from the layout too.
//! - From the plot's own layout (every text egui draws, where, and what it is clipped to): at
//!   least two numeric ticks on each axis where an axis puts them (a row of numbers under the
//!   plot, a column beside it), and no text cut off by its clip or by the image's edge, at a
//!   report's size and at the narrowest right panel the window gives.

use std::path::Path;
use std::process::Command;

/// One word tesseract read: its box (pixels) and its text.
#[derive(Clone, Debug)]
struct Word {
    left: i32,
    top: i32,
    width: i32,
    height: i32,
    text: String,
}

/// The words of `png`, read at twice its size (tesseract reads a 12 px digit unreliably; a
/// person at a screen reads it at once), boxes in the image's own pixels.
fn ocr(png: &Path) -> Vec<Word> {
    let img = image::open(png).expect("the plot").to_rgb8();
    let (w, h) = img.dimensions();
    let big = image::imageops::resize(&img, w * 2, h * 2, image::imageops::FilterType::CatmullRom);
    let scaled = png.with_extension("x2.png");
    big.save(&scaled).expect("writing the enlarged plot");
    let out = Command::new("tesseract")
        .arg(&scaled)
        .args(["-", "--psm", "11", "tsv"])
        .output()
        .expect("tesseract must be installed (Debian's `tesseract-ocr`; .ci/run installs it)");
    assert!(
        out.status.success(),
        "tesseract: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            let text = f.get(11)?.trim().to_string();
            if text.is_empty() {
                return None;
            }
            let px = |k: usize| f.get(k)?.parse::<i32>().ok().map(|v| v / 2);
            Some(Word {
                left: px(6)?,
                top: px(7)?,
                width: px(8)?,
                height: px(9)?,
                text,
            })
        })
        .collect()
}

/// A tick's number as OCR reads it: digits with an optional sign and decimals (a power of ten
/// reads as its digits).
fn numeric(text: &str) -> bool {
    let t = text.trim_start_matches(['−', '-', '—', '–']);
    !t.is_empty()
        && t.chars().next().is_some_and(|c| c.is_ascii_digit())
        && t.chars()
            .all(|c| c.is_ascii_digit() || ".,-+⁻⁰¹²³⁴⁵⁶⁷⁸⁹".contains(c))
}

/// The largest set of numbers on one row, spread left to right: an X axis's ticks.
fn best_row(words: &[Word]) -> Vec<&Word> {
    let nums: Vec<&Word> = words.iter().filter(|w| numeric(&w.text)).collect();
    nums.iter()
        .map(|a| {
            nums.iter()
                .copied()
                .filter(|b| (b.top + b.height / 2 - a.top - a.height / 2).abs() <= 4)
                .collect::<Vec<_>>()
        })
        .max_by_key(Vec::len)
        .unwrap_or_default()
}

/// The largest set of numbers right-aligned in one column, spread top to bottom: a Y axis's
/// ticks.
fn best_column(words: &[Word]) -> Vec<&Word> {
    let nums: Vec<&Word> = words.iter().filter(|w| numeric(&w.text)).collect();
    nums.iter()
        .map(|a| {
            nums.iter()
                .copied()
                .filter(|b| (b.left + b.width - a.left - a.width).abs() <= 5)
                .filter(|b| b.top != a.top || std::ptr::eq(*b, *a))
                .collect::<Vec<_>>()
        })
        .max_by_key(|c| {
            let mut tops: Vec<i32> = c.iter().map(|w| w.top).collect();
            tops.sort_unstable();
            tops.dedup_by(|x, y| (*x - *y).abs() <= 4);
            tops.len()
        })
        .unwrap_or_default()
}

fn distinct(values: impl Iterator<Item = i32>) -> usize {
    let mut v: Vec<i32> = values.collect();
    v.sort_unstable();
    v.dedup_by(|x, y| (*x - *y).abs() <= 8);
    v.len()
}

fn plot(kind: &str, dark: bool, dir: &Path) -> Vec<Word> {
    let out = dir.join(format!("{kind}{}.png", if dark { "-dark" } else { "" }));
    let mut args = vec![
        "plot",
        kind,
        "--cpu",
        "--test",
        "d",
        "--size",
        "900x700",
        "--out",
        out.to_str().expect("path"),
    ];
    if dark {
        args.push("--dark");
    }
    let r = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(&args)
        .output()
        .expect("running hexacal");
    assert!(
        r.status.success(),
        "plot {kind}: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    ocr(&out)
}

fn text_of(words: &[Word]) -> String {
    words
        .iter()
        .map(|w| w.text.as_str())
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn every_plot_reads_its_labels_and_two_ticks_per_axis_on_both_themes() {
    let dir = tempfile::tempdir().expect("temp dir");
    // (plot, words its labels must show, whether it has a numbered X and Y axis)
    let plots: [(&str, &[&str], bool, bool); 5] = [
        (
            "convergence",
            &["iteration", "residual", "Proposed", "Conv"],
            true,
            true,
        ),
        (
            "parameters",
            &["dQ1.x", "dQ6.x", "identified", "truth"],
            true,
            false,
        ),
        ("singular", &["threshold", "largest"], true, true),
        (
            "flatness",
            &["flatness", "parallelity", "Default", "Proposed"],
            true,
            true,
        ),
        ("workspace", &["scale", "starts", "span"], true, true),
    ];
    for dark in [false, true] {
        for (kind, labels, x, y) in plots {
            let words = plot(kind, dark, dir.path());
            let text = text_of(&words);
            let theme = if dark { "dark" } else { "light" };
            for l in labels {
                assert!(
                    text.contains(l),
                    "{kind} ({theme}): no `{l}` read in: {text}"
                );
            }
            // The ticks with two digits or more, which OCR reads reliably.
            let numbers = words
                .iter()
                .filter(|w| {
                    numeric(&w.text) && w.text.chars().filter(char::is_ascii_digit).count() >= 2
                })
                .count();
            assert!(
                numbers >= 2 || !(x || y),
                "{kind} ({theme}): {numbers} numbers read in: {text}"
            );
        }
        // The polar plot's rings are named in µm, with a true minus inside the reference.
        let words = plot("polar", dark, dir.path());
        let text = text_of(&words);
        let rings = words
            .iter()
            .filter(|w| w.text == "µm" || w.text == "um" || w.text == "pm")
            .count();
        assert!(rings >= 3, "polar: {rings} ring labels read: {text}");
        for angle in ["90°", "180°", "270°"] {
            assert!(text.contains(angle), "polar: no `{angle}` in: {text}");
        }
    }
}

/// The plot's texts as words with their boxes.
fn layout_words(texts: &[hexacal::app::DrawnText]) -> Vec<Word> {
    texts
        .iter()
        .map(|t| Word {
            left: t.rect.left().round() as i32,
            top: t.rect.top().round() as i32,
            width: t.rect.width().round() as i32,
            height: t.rect.height().round() as i32,
            text: t.text.trim().to_string(),
        })
        .collect()
}

#[test]
fn every_plot_labels_two_ticks_per_axis_and_cuts_no_text_at_any_size() {
    use hexacal::app::{PlotKind, PlotPainter, PlotRequest};
    let study =
        std::sync::Arc::new(hexacal::study::compute_study(&Default::default()).expect("study"));
    let mc = hexacal::study::montecarlo::monte_carlo_of_study(&study, 4, 1).expect("runs");
    let mut painter =
        PlotPainter::new(study, hexacal::render::AdapterChoice::Cpu).expect("a CPU adapter");
    painter.set_montecarlo(std::sync::Arc::new(mc));
    // (plot, whether it has a numbered X axis and a numbered Y axis)
    let kinds = [
        (PlotKind::Convergence, true, true),
        (PlotKind::Parameters, true, false),
        (PlotKind::Singular, true, true),
        (PlotKind::Flatness, true, true),
        (PlotKind::Workspace, true, true),
        (PlotKind::Polar, false, false),
        (PlotKind::Schemes, false, false),
        (PlotKind::Iso, false, false),
        (PlotKind::Table3, false, false),
        (PlotKind::MonteCarlo, false, true),
    ];
    // A report's plot, and the narrowest right panel the window gives at 1280 px (460 px).
    for size in [(900, 700), (460, 620)] {
        for dark in [false, true] {
            for (kind, x, y) in kinds {
                let request = PlotRequest {
                    kind,
                    test: Some("d".into()),
                    scheme: hexacal::measurement::Scheme::Proposed,
                    iteration: hexacal::evaluation::IterationSel::Last,
                    size,
                    dark,
                    division_um: None,
                    one_scale: true,
                };
                let (texts, drawn) = painter.texts(&request).expect("the plot's layout");
                assert_eq!(drawn.0, size.0, "the width asked for");
                let image = egui::Rect::from_min_size(
                    egui::Pos2::ZERO,
                    egui::vec2(drawn.0 as f32, drawn.1 as f32),
                );
                let at = format!(
                    "{} at {}×{}{}",
                    kind.name(),
                    size.0,
                    size.1,
                    if dark { ", dark" } else { "" }
                );
                // An image does not scroll: every text must be in it, whole.
                for t in &texts {
                    let visible = t.clip.intersect(image);
                    assert!(
                        visible.expand(1.0).contains_rect(t.rect),
                        "{at}: `{}` is cut off: drawn at {:?}, visible within {:?}",
                        t.text,
                        t.rect,
                        visible
                    );
                }
                let words = layout_words(&texts);
                if x {
                    let row = best_row(&words);
                    assert!(
                        distinct(row.iter().map(|w| w.left)) >= 2,
                        "{at}: fewer than two X ticks: {row:?}"
                    );
                }
                if y {
                    let column = best_column(&words);
                    assert!(
                        distinct(column.iter().map(|w| w.top)) >= 2,
                        "{at}: fewer than two Y ticks: {column:?}"
                    );
                }
            }
        }
    }
}
