//! Headless plots (`hexacal plot`), the snapshot command's refusals and its iterations GIF, and
//! the report command's refusals, end to end through the binary.

mod common;

use common::{fails_with, hexacal};

fn colours(img: &image::RgbaImage) -> usize {
    let mut seen = std::collections::HashSet::new();
    for p in img.pixels() {
        seen.insert(p.0);
    }
    seen.len()
}

#[test]
fn plot_renders_the_apps_plot_at_the_size_asked_and_iteration_0_differs_from_the_last() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    for (iteration, file) in [("0", "p0.png"), ("last", "p3.png")] {
        let (code, out, err) = hexacal(
            &[
                "plot",
                "polar",
                "--cpu",
                "--test",
                "d",
                "--iteration",
                iteration,
                "--size",
                "640x560",
                "--out",
                file,
            ],
            d,
        );
        assert_eq!(code, 0, "{err}");
        assert!(out.contains(file), "{out}");
    }
    let p0 = image::open(d.join("p0.png")).expect("png").to_rgba8();
    let p3 = image::open(d.join("p3.png")).expect("png").to_rgba8();
    assert_eq!(p0.dimensions(), (640, 560));
    // Text, rings and two traces: many colours, not a blank frame.
    assert!(colours(&p0) > 50, "{} colours", colours(&p0));
    // At the test's one scale, the calibrated trace is visibly smaller than the prior's.
    let differing = p0.pixels().zip(p3.pixels()).filter(|(a, b)| a != b).count();
    assert!(
        differing as f64 > 0.01 * f64::from(640 * 560),
        "{differing} pixels differ"
    );
}

#[test]
fn plot_all_writes_every_plot_and_each_tests_plots() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, out, err) = hexacal(
        &[
            "plot", "--all", "--cpu", "--size", "480x400", "--out", "all",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    // 15 tests × (polar, schemes, iso) + convergence, parameters, singular, table3, flatness,
    // workspace.
    assert!(out.starts_with("51 plots"), "{out}");
    for f in [
        "polar-a.png",
        "schemes-o.png",
        "iso-k.png",
        "convergence.png",
        "parameters.png",
        "singular.png",
        "table3.png",
        "flatness.png",
        "workspace.png",
    ] {
        let img = image::open(d.join("all").join(f)).expect(f).to_rgba8();
        // The size asked for; a table taller than it is drawn whole, on a taller image.
        let (w, h) = img.dimensions();
        assert!(w == 480 && h >= 400, "{f}: {w}×{h}");
        assert!(colours(&img) > 20, "{f} is blank");
    }
    assert!(!d.join("all/measured.png").exists());
}

#[test]
fn plot_refuses_what_it_cannot_draw_before_writing_anything() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    fails_with(
        &["plot", "pie", "--out", "x.png"],
        d,
        &["unknown plot `pie`", "polar"],
    );
    fails_with(&["plot", "polar", "--out", "x.svg"], d, &["PNG", ".png"]);
    fails_with(
        &["plot", "polar", "--test", "z", "--out", "x.png"],
        d,
        &["unknown test `z`"],
    );
    fails_with(
        &["plot", "polar", "--iteration", "9", "--out", "x.png"],
        d,
        &["--iteration 9", "0 to 4"],
    );
    fails_with(
        &["plot", "polar", "--division", "-1", "--out", "x.png"],
        d,
        &["--division"],
    );
    fails_with(
        &["plot", "measured", "--cpu", "--out", "x.png"],
        d,
        &["measured data", "--traces"],
    );
    fails_with(&["plot", "polar", "--all", "--out", "x"], d, &["--all"]);
    assert!(!d.join("x.png").exists() && !d.join("x").exists());
}

#[test]
fn snapshot_refuses_an_iteration_past_the_last_and_a_gif_named_png() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    fails_with(
        &["snapshot", "--iteration", "5", "--out", "x.png"],
        d,
        &["--iteration 5", "0 to 4"],
    );
    fails_with(
        &["snapshot", "--animate", "iterations", "--out", "x.png"],
        d,
        &["GIF", ".gif"],
    );
    fails_with(&["snapshot", "--out", "x.gif"], d, &["PNG", "--animate"]);
    assert!(!d.join("x.png").exists() && !d.join("x.gif").exists());
}

#[test]
fn the_iterations_gif_holds_its_last_frame() {
    use image::AnimationDecoder;
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, _, err) = hexacal(
        &[
            "snapshot",
            "--cpu",
            "--animate",
            "iterations",
            "--size",
            "320x200",
            "--out",
            "it.gif",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let file = std::io::BufReader::new(std::fs::File::open(d.join("it.gif")).expect("gif"));
    let frames: Vec<image::RgbaImage> = image::codecs::gif::GifDecoder::new(file)
        .expect("decoder")
        .into_frames()
        .map(|f| f.expect("frame").into_buffer())
        .collect();
    // Iterations 0 to 4 (the last the weighted step), three frames each, the last held for
    // nine.
    let hold = hexacal::snapshot::LAST_FRAME_HOLD;
    assert_eq!(frames.len(), 4 * 3 + hold, "{} frames", frames.len());
    let last = frames.last().expect("a frame");
    assert!(frames[frames.len() - hold..].iter().all(|f| f == last));
    assert!(frames[0] != *last, "the prior looks like the result");
}

#[test]
fn report_refuses_a_wrong_name_and_a_scheme_without_identification() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    fails_with(&["report", "--out", "r.pdf"], d, &["HTML", ".html"]);
    fails_with(
        &["report", "--scheme", "default", "--out", "r.html"],
        d,
        &["identifies nothing"],
    );
    fails_with(
        &["report", "--after", "x", "--out", "r.html"],
        d,
        &["--traces"],
    );
    assert!(!d.join("r.pdf").exists() && !d.join("r.html").exists());
}

#[test]
fn a_report_on_measured_data_with_an_after_measurement_compares_them_and_names_its_sources() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    for args in [
        vec!["simulate", "--scheme", "proposed", "--out", "before"],
        vec![
            "calibrate",
            "before",
            "--no-validation",
            "--save",
            "id.toml",
        ],
        vec![
            "simulate",
            "--scheme",
            "proposed",
            "--controller",
            "id.toml",
            "--out",
            "after",
        ],
        vec![
            "report", "--cpu", "--traces", "before", "--after", "after", "--meta", "m.toml",
            "--out", "r.html",
        ],
    ] {
        std::fs::write(
            d.join("m.toml"),
            "[tolerance]\ncircularity_um = 5\ncentre_deviation_um = 10\nflatness_um = 5\n",
        )
        .expect("meta");
        let (code, _, err) = hexacal(&args, d);
        assert_eq!(code, 0, "{args:?}: {err}");
    }
    let html = std::fs::read_to_string(d.join("r.html")).expect("report");
    assert!(html.contains("measured: Proposed traces in before"));
    assert!(html.contains("Measured again after the compensation"));
    assert!(
        html.contains("fold"),
        "no improvement factor in the verdict"
    );
    assert!(html.contains("<h3>Before and after the compensation</h3>"));
    // The certificate judges what was measured after the compensation, and says what nothing
    // measured.
    assert!(html.contains("the values are measured after the compensation"));
    assert!(html.contains("Not judged: flatness: not measured"));
    assert!(html.contains("<th>after, measured</th>"));
    // Every input file with its SHA-256, before and after.
    for file in ["before/d-ccw.csv", "after/manifest.toml"] {
        let sha = hexacal::input::sha256_hex(&d.join(file)).expect("sha");
        assert!(html.contains(file) && html.contains(&sha), "{file} {sha}");
    }
    // A measured study has no truth to show.
    assert!(!html.contains("truth µm"));
}

#[test]
fn the_blind_animation_shows_each_blind_direction_then_the_weakest_seen() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, out, err) = hexacal(
        &[
            "snapshot",
            "--cpu",
            "--animate",
            "blind",
            "--scheme",
            "conv-b",
            "--frames",
            "56",
            "--size",
            "240x160",
            "--out",
            "b.gif",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    // Conv-B: six blind directions and the weakest it sees, eight frames each.
    assert!(out.starts_with("56 frames"), "{out}");
    fails_with(
        &[
            "snapshot",
            "--animate",
            "blind",
            "--scheme",
            "default",
            "--out",
            "x.gif",
        ],
        d,
        &["identifies nothing"],
    );
    assert!(!d.join("x.gif").exists());
}

#[test]
fn the_demo_gif_tells_the_apps_story_step_by_step_with_its_holds() {
    use image::AnimationDecoder as _;
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, out, err) = hexacal(
        &[
            "snapshot",
            "--animate",
            "demo",
            "--cpu",
            "--size",
            "640x360",
            "--out",
            "demo.gif",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let steps = hexacal::report::demo::story(common::builtin_study());
    assert!(out.starts_with(&format!("{} steps", steps.len())), "{out}");
    let file = std::fs::File::open(d.join("demo.gif")).expect("the GIF");
    let frames = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(file))
        .expect("a GIF")
        .into_frames()
        .collect_frames()
        .expect("its frames");
    assert_eq!(frames.len(), steps.len());
    for (f, s) in frames.iter().zip(&steps) {
        let (n, d) = f.delay().numer_denom_ms();
        assert_eq!(n / d, (s.hold_s * 1000.0) as u32);
        assert_eq!(f.buffer().dimensions(), (640, 360));
    }
    // The uncalibrated machine first and Proposed's result last: the polar plot (the right
    // 40 %) differs between them.
    let plot =
        |k: usize| image::imageops::crop_imm(frames[k].buffer(), 384, 0, 256, 360).to_image();
    let (first, last) = (plot(0), plot(frames.len() - 1));
    let differ = first
        .pixels()
        .zip(last.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differ > 2000, "{differ} pixels of the polar plot differ");
    assert_eq!(steps[0].scheme, hexacal::measurement::Scheme::Default);
    assert_eq!(
        steps.last().map(|s| s.scheme),
        Some(hexacal::measurement::Scheme::Proposed)
    );
}
