//! The app driven through egui_kittest on the wgpu renderer: goldens of the whole window and
//! interactions that must change what is shown.

mod common;

use common::golden;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use hexacal::app::{HexacalApp, PlotTab};
use hexacal::measurement::Scheme;
use hexacal::study::Study;

fn study() -> Study {
    common::builtin_study().clone()
}

fn harness() -> Harness<'static, HexacalApp> {
    harness_with(hexacal::app::AppOptions::default())
}

/// The window of the built-in study started with `options`, after its first frames.
fn harness_with(options: hexacal::app::AppOptions) -> Harness<'static, HexacalApp> {
    let mut h = common::app::window(study(), options);
    h.run_steps(1);
    h
}

/// The window as it appears: the harness clears to transparent, the window to the app's
/// clear colour (the panels leave it showing instead of filling themselves).
fn render(h: &mut Harness<'static, HexacalApp>) -> image::RgbaImage {
    use eframe::App as _;
    h.run_steps(2);
    let mut image = h.render().expect("render the window");
    let clear = h.state().clear_color(&h.ctx.global_style().visuals);
    for p in image.pixels_mut() {
        // The harness's pixels are premultiplied: over an opaque colour, add what shows through.
        let a = f32::from(p[3]) / 255.0;
        for c in 0..3 {
            let under = clear[c] * 255.0 * (1.0 - a);
            p[c] = (f32::from(p[c]) + under).round().min(255.0) as u8;
        }
        p[3] = 255;
    }
    image
}

/// The harness with Proposed selected (the app opens on the uncalibrated machine).
fn harness_on_proposed() -> Harness<'static, HexacalApp> {
    let mut h = harness();
    h.key_press(egui::Key::Num4);
    h.run_steps(2);
    assert_eq!(h.state().view().scheme, Scheme::Proposed);
    h
}

#[test]
fn the_window_matches_its_golden_at_start() {
    let mut h = harness();
    // It opens on the error the calibration removes: the uncalibrated machine.
    assert_eq!(h.state().view().scheme, Scheme::Default);
    assert!(h.query_all_by_label_contains("Test d · Default").count() > 0);
    let image = render(&mut h);
    assert_eq!(image.dimensions(), (1280, 800));
    golden::check("app-start", &image);
}

#[test]
fn next_iteration_changes_the_label_and_the_polar_plot() {
    let mut h = harness_on_proposed();
    let last = h.state().iteration();
    assert!(
        last >= 2,
        "the built-in study converges in {last} iterations"
    );
    // Back to the prior (the uncalibrated machine's trajectory)…
    for _ in 0..last {
        h.key_press(egui::Key::ArrowLeft);
        h.run_steps(1);
    }
    assert_eq!(h.state().iteration(), 0);
    assert!(
        h.query_all_by_label_contains(&format!("iteration 0 of {last}"))
            .count()
            > 0
    );
    let prior = render(&mut h);
    golden::check("app-iteration-0", &prior);
    // …then one step forward: the label and the polar plot change.
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(3);
    assert_eq!(h.state().iteration(), 1);
    assert!(
        h.query_all_by_label_contains(&format!("iteration 1 of {last}"))
            .count()
            > 0
    );
    let first = render(&mut h);
    // The plot panel is the right-hand part of the window.
    let crop =
        |img: &image::RgbaImage| image::imageops::crop_imm(img, 830, 120, 440, 500).to_image();
    let changed = golden::differing_fraction(&crop(&prior), &crop(&first));
    assert!(
        changed > 0.01,
        "the polar plot changed on {:.3} % of its pixels",
        100.0 * changed
    );
}

#[test]
fn selecting_test_k_changes_the_title_and_the_highlighted_bore() {
    let mut h = harness();
    let before = render(&mut h);
    h.get_by_label("test k").click();
    h.run_steps(3);
    assert_eq!(h.state().view().test, "k");
    assert!(h.query_all_by_label_contains("Test k").count() > 0);
    let scene = hexacal::app::current_scene(h.state()).expect("scene");
    let k = h.state().study().plan.resolve("k").expect("k");
    assert!(scene.facts.circle_center.x.abs() < 1.0 && k.bore == 9);
    let after = render(&mut h);
    assert!(!golden::matches(&before, &after));
}

#[test]
fn switching_scheme_moves_the_table_iii_highlight() {
    let mut h = harness();
    h.get_by_label("Table III").click();
    h.run_steps(3);
    assert_eq!(h.state().tab(), PlotTab::Table);
    h.key_press(egui::Key::Num4);
    h.run_steps(3);
    let proposed = render(&mut h);
    h.key_press(egui::Key::Num2);
    h.run_steps(3);
    assert_eq!(h.state().view().scheme, Scheme::ConvA);
    let conv_a = render(&mut h);
    assert!(!golden::matches(&proposed, &conv_a));
    golden::check("app-table-conv-a", &conv_a);
}

#[test]
fn the_views_that_share_a_jig_test_show_what_the_study_gives_for_each() {
    use hexacal::measurement::plan::Direction;
    use hexacal::scene::{self, IterationSel};
    let mut h = harness();
    // Keys 1-4 select the schemes; the uncalibrated machine's views share its jig test.
    for (key, scheme) in [
        (egui::Key::Num1, Scheme::Default),
        (egui::Key::Num4, Scheme::Proposed),
    ] {
        h.key_press(key);
        h.run_steps(2);
        let app = h.state_mut();
        assert_eq!(app.view().scheme, scheme);
        let (study, view) = (app.study().clone(), app.view().clone());
        let direct = scene::build(&study, &view).expect("scene");
        assert_eq!(*app.scene().expect("scene"), direct, "{scheme:?}");
        let peak = study
            .trace_views(
                Scheme::Default,
                &view.test,
                &[Direction::Ccw, Direction::Cw],
                IterationSel::Last,
            )
            .expect("views")
            .iter()
            .flat_map(|v| v.measured_um.iter())
            .fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(peak > 1.0);
        assert_eq!(app.uncalibrated_peak_um(), peak, "{scheme:?}");
    }
}

/// Longer than a frame of the test takes on a busy machine.
const STILL_AFTER: std::time::Duration = std::time::Duration::from_secs(2);

/// Where frames wait for the study they ask for (a software rasteriser's window), the frame
/// of a what-if edit already shows the study computed from it.
#[test]
fn with_a_study_wait_the_edit_frame_already_shows_the_new_study() {
    let mut h = harness_with(hexacal::app::AppOptions {
        // Longer than any study takes, so the check does not depend on speed.
        study_wait: Some(std::time::Duration::from_secs(120)),
        still_after: Some(STILL_AFTER),
        ..Default::default()
    });
    h.get_by_label("Scenario (what-if)").click();
    h.run_steps(3);
    let before = h.state().study().clone();
    assert!((before.scenario.truth.dl_mm[0] - 0.25).abs() > 1e-9);
    set_dl1_um(&mut h, 250.0);
    // One frame: it asks for the study, waits, and is laid out again with the answer. The
    // scheme the window shows is computed first, the others are left to the frames after.
    h.run_steps(1);
    let after = h.state().study().clone();
    assert!((after.scenario.truth.dl_mm[0] - 0.25).abs() < 1e-9);
    let identified = |s: &Study| {
        s.result(Scheme::Proposed)
            .and_then(|r| r.identification.as_ref())
            .map(|id| id.params.dl_mm[0])
            .expect("Proposed identification")
    };
    let shown = h.state().view().scheme;
    let pending: Vec<Scheme> = Scheme::ALL.into_iter().filter(|s| *s != shown).collect();
    assert_eq!(after.pending(), pending, "{shown:?} shown");
    assert!(h.query_all_by_label_contains("study recomputed").count() > 0);
    // The new study is drawn at the moving view's quality while edits may follow, and in
    // full once they pause.
    assert_eq!(h.state().picture_in_full(), Some(false));
    let scene = h.state_mut().scene().expect("scene");
    // The frame after it starts the rest, which takes the place of the study shown without
    // changing what is shown.
    let done = complete_in_frames(&mut h);
    assert_eq!(
        serde_json::to_string(&after.results).expect("json"),
        serde_json::to_string(
            &done
                .results
                .iter()
                .filter(|r| !pending.contains(&r.scheme))
                .collect::<Vec<_>>()
        )
        .expect("json"),
        "the schemes shown are the same"
    );
    assert!(std::sync::Arc::ptr_eq(
        &h.state_mut().scene().expect("scene"),
        &scene
    ));
    assert!(
        (identified(&done) - identified(&before)).abs() > 0.1,
        "Proposed's ΔL1 follows the edit: {} → {} mm",
        identified(&before),
        identified(&done)
    );
    assert!(h.query_all_by_label_contains("every scheme after").count() > 0);
    assert_eq!(
        h.state().picture_in_full(),
        Some(false),
        "not drawn in full straight after the study"
    );
    std::thread::sleep(STILL_AFTER);
    h.run_steps(1);
    assert_eq!(h.state().picture_in_full(), Some(true));
    // Reset what-if: back to the scenario the study started from.
    h.get_by_label("Reset what-if").click();
    h.run_steps(1);
    let reset = complete_in_frames(&mut h);
    assert!((reset.scenario.truth.dl_mm[0] - before.scenario.truth.dl_mm[0]).abs() < 1e-12);
    assert!((identified(&reset) - identified(&before)).abs() < 1e-12);
}

/// Types `um` into the what-if panel's dL1 field (the panel open).
fn set_dl1_um(h: &mut Harness<'static, HexacalApp>, um: f64) {
    // dL1's field: the value box on the label's row, right of it (the label in the study
    // panel, leftmost: a tab may name dL1 too).
    let label = h
        .get_all_by_label("dL1")
        .map(|n| n.rect())
        .min_by(|a, b| a.left().total_cmp(&b.left()))
        .expect("dL1's label");
    let field = h
        .get_all_by_role(egui::accesskit::Role::SpinButton)
        .filter(|n| {
            let r = n.rect();
            r.center().y > label.top() && r.center().y < label.bottom() && r.left() > label.left()
        })
        .min_by(|a, b| a.rect().left().total_cmp(&b.rect().left()))
        .expect("dL1's field");
    field.set_value_accesskit(um);
}

/// A tab that compares every scheme, or another scheme, chosen straight after an edit: its
/// frame waits for the schemes the edit left pending instead of showing a part of the study.
#[test]
fn a_view_chosen_straight_after_an_edit_waits_for_the_schemes_it_shows() {
    let mut h = harness_with(hexacal::app::AppOptions {
        study_wait: Some(std::time::Duration::from_secs(120)),
        ..Default::default()
    });
    h.get_by_label("Scenario (what-if)").click();
    h.run_steps(3);
    let whole = |dl_mm: f64| {
        let mut scenario = hexacal::measurement::Scenario::builtin();
        scenario.truth.dl_mm[0] = dl_mm;
        hexacal::study::compute_study(&hexacal::study::StudyInputs {
            scenario_override: Some(scenario),
            ..Default::default()
        })
        .expect("study")
    };
    let json = |s: &Study| serde_json::to_string(s).expect("json");
    set_dl1_um(&mut h, 240.0);
    h.run_steps(1);
    assert!(!h.state().study().is_complete());
    // The next frame already starts the rest; choosing Table III waits for it.
    h.get_by_label("Table III").click();
    h.run_steps(1);
    assert_eq!(h.state().tab(), PlotTab::Table);
    assert!(h.state().study().is_complete());
    assert_eq!(json(h.state().study()), json(&whole(0.24)));
    assert_eq!(
        h.query_all_by_label_contains("computing the other schemes")
            .count(),
        0
    );
    // Back to the polar plot, another edit, and at once another scheme (key 2: Conv-A).
    h.get_by_label("Polar").click();
    h.run_steps(2);
    set_dl1_um(&mut h, 230.0);
    h.run_steps(1);
    assert!(h.state().study().result(Scheme::ConvA).is_none());
    h.key_press(egui::Key::Num2);
    h.run_steps(1);
    assert_eq!(h.state().view().scheme, Scheme::ConvA);
    assert!(h.state().study().result(Scheme::ConvA).is_some());
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    let done = complete_in_frames(&mut h);
    assert_eq!(json(&done), json(&whole(0.23)));
    // The uncalibrated machine's ISO tab diagnoses with Proposed's identification: an edit
    // there computes both first.
    h.key_press(egui::Key::Num1);
    h.run_steps(2);
    h.get_by_label("ISO 230-4").click();
    h.run_steps(2);
    set_dl1_um(&mut h, 220.0);
    h.run_steps(1);
    let study = h.state().study();
    assert_eq!(study.pending(), [Scheme::ConvA, Scheme::ConvB]);
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
}

/// Runs frames until the study shown has every scheme, and returns it.
fn complete_in_frames(h: &mut Harness<'static, HexacalApp>) -> Study {
    let started = std::time::Instant::now();
    while !h.state().study().is_complete() {
        assert!(
            started.elapsed().as_secs() < 120,
            "the study is never completed"
        );
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    h.state().study().clone()
}

/// Key presses that arrive within one frame all count: three quick ↓ are three tests on.
#[test]
fn three_presses_in_one_frame_are_three_steps() {
    let mut h = harness();
    assert_eq!(h.state().view().test, "d");
    for _ in 0..3 {
        for pressed in [true, false] {
            h.input_mut().events.push(egui::Event::Key {
                key: egui::Key::ArrowDown,
                pressed,
                modifiers: egui::Modifiers::NONE,
                repeat: false,
                physical_key: None,
            });
        }
    }
    h.run_steps(2);
    assert_eq!(h.state().view().test, "g");
}

#[test]
fn at_one_scale_the_last_iteration_polar_plot_differs_visibly_from_iteration_0() {
    let mut h = harness_on_proposed();
    let last = h.state().iteration();
    // The one scale: the test's uncalibrated jig test sets it, for every iteration.
    let test = h.state().view().test.clone();
    let peak = h
        .state()
        .study()
        .trace_views(
            hexacal::measurement::Scheme::Default,
            &test,
            &[
                hexacal::measurement::Direction::Ccw,
                hexacal::measurement::Direction::Cw,
            ],
            hexacal::scene::IterationSel::Last,
        )
        .expect("views")
        .iter()
        .flat_map(|v| v.measured_um.iter())
        .fold(0.0f64, |a, x| a.max(x.abs()));
    let scale = format!("— {} µm per division", hexacal::app::division_um(peak));
    assert!(
        h.query_all_by_label_contains(&scale).count() > 0,
        "the last iteration is not at {scale}"
    );
    let at_last = render(&mut h);
    for _ in 0..last {
        h.key_press(egui::Key::ArrowLeft);
    }
    h.run_steps(3);
    assert_eq!(h.state().iteration(), 0);
    assert!(
        h.query_all_by_label_contains(&scale).count() > 0,
        "iteration 0 is not at {scale}"
    );
    let at_prior = render(&mut h);
    let crop =
        |img: &image::RgbaImage| image::imageops::crop_imm(img, 830, 120, 440, 500).to_image();
    let changed = golden::differing_fraction(&crop(&at_prior), &crop(&at_last));
    assert!(
        changed > 0.01,
        "at one scale the polar plot changed on only {:.3} % of its pixels",
        100.0 * changed
    );
}

#[test]
fn the_demo_tells_the_story_in_its_own_layout_in_full_quality_and_gives_back_the_users_view() {
    let mut h = harness();
    // The user's own view: another test, the prior, a turned camera.
    h.key_press(egui::Key::ArrowDown);
    h.key_press(egui::Key::ArrowLeft);
    h.run_steps(2);
    h.state_mut().orbit_camera_mut().yaw_deg += 25.0;
    h.run_steps(2);
    let view = h.state().view().clone();
    let camera = h.state().orbit_camera();
    assert!(h.query_by_label("Files").is_some());
    h.get_by_label("Demo").click();
    // Its own layout: no study panel, no tabs, no editor, no telemetry.
    h.run_steps(2);
    assert!(h.state().demo_state().0, "the demo did not start");
    for gone in ["Files", "Scheme", "Convergence", "Scenario (what-if)"] {
        assert!(h.query_by_label(gone).is_none(), "the demo shows `{gone}`");
    }
    assert!(
        h.query_all_by_label_contains("frame ").next().is_none(),
        "the demo shows the frame time"
    );
    // The story: its first caption gives Table III's uncalibrated mean, every picture is
    // drawn in full, and it goes on to the next step.
    let table = hexacal::report::table3(h.state().study());
    let col = table
        .schemes
        .iter()
        .position(|s| *s == Scheme::Default)
        .expect("Default");
    let mean = table.sections[0].mean.cells[col].value_um.expect("a mean");
    let (mut first, mut next) = (None, None);
    let started = std::time::Instant::now();
    while started.elapsed() < std::time::Duration::from_secs(15) && next.is_none() {
        h.run_steps(1);
        let (on, step) = h.state().demo_state();
        assert!(on, "the demo stopped by itself");
        assert_ne!(
            h.state().picture_in_full(),
            Some(false),
            "a coarse frame in the demo"
        );
        match step {
            Some(0) if first.is_none() => first = h.state().view().caption.clone(),
            Some(k) if k > 0 => next = Some((k, h.state().view().clone())),
            _ => {}
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let first = first.expect("the story never showed its first step");
    assert!(first[0].contains("uncalibrated"), "{first:?}");
    let figure = format!("{} µm on average", hexacal::report::fmt_1(mean));
    assert!(
        first.join(" ").contains(&figure),
        "{first:?} lacks `{figure}`"
    );
    let (k, shown) = next.expect("the story never moved on");
    assert_eq!(k, 1);
    assert_eq!(shown.scheme, Scheme::ConvA);
    // Any key gives back the user's view, camera and layout.
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(!h.state().demo_state().0, "the demo still runs after a key");
    assert_eq!(h.state().view().test, view.test);
    assert_eq!(h.state().view().iteration, view.iteration);
    assert_eq!(h.state().view().scheme, view.scheme);
    assert_eq!(h.state().view().caption, None);
    assert_eq!(h.state().orbit_camera(), camera);
    assert!(h.query_by_label("Files").is_some());
    // So does its button.
    h.get_by_label("Demo").click();
    h.run_steps(2);
    h.get_by_label("Stop demo").click();
    h.run_steps(2);
    assert!(
        !h.state().demo_state().0,
        "the demo still runs after Stop demo"
    );
}

/// On a software rasteriser egui's shapes go without feathered edges; the window looks the
/// same but for the few shapes that are not axis-aligned.
#[test]
fn a_software_rasteriser_window_draws_without_feathering_and_looks_the_same() {
    let mut lean = harness_with(hexacal::app::AppOptions {
        software_rasteriser: true,
        ..Default::default()
    });
    let mut full = harness();
    assert!(!lean.ctx.tessellation_options(|t| t.feathering));
    assert!(full.ctx.tessellation_options(|t| t.feathering));
    let changed = golden::differing_fraction(&render(&mut lean), &render(&mut full));
    assert!(
        changed > 0.0 && changed < 0.005,
        "{:.3} % of the window changed",
        100.0 * changed
    );
}

/// Every tab, at the smallest and the usual window size: the tab rows, the right panel's
/// width and the left panel's widgets stay where they were (a wider tab once widened the
/// panel, and the rewrapped row moved a tab under the pointer).
#[test]
fn the_layout_stays_put_on_every_tab() {
    for size in [egui::vec2(1280.0, 720.0), egui::vec2(1280.0, 800.0)] {
        let mut h = Harness::builder()
            .with_size(size)
            .wgpu()
            .build_eframe(|cc| HexacalApp::new(cc, study(), Default::default()));
        h.run_steps(4);
        let labels: Vec<&str> = hexacal::app::TAB_ROWS
            .iter()
            .flat_map(|row| row.iter().map(|(_, l)| *l))
            .collect();
        let where_ = |h: &Harness<'static, HexacalApp>| {
            let mut r: Vec<egui::Rect> = labels.iter().map(|l| h.get_by_label(l).rect()).collect();
            r.push(h.get_by_label("test a").rect());
            r.push(h.get_by_label("Play").rect());
            r
        };
        let before = where_(&h);
        // Three rows, never more.
        let rows: std::collections::BTreeSet<i32> = before[..labels.len()]
            .iter()
            .map(|r| r.top() as i32)
            .collect();
        assert_eq!(rows.len(), 3, "{size:?}: tab rows at {rows:?}");
        for (tab, label) in hexacal::app::TAB_ROWS.iter().flat_map(|row| row.iter()) {
            if *tab == PlotTab::Measured {
                continue; // disabled for a simulated study
            }
            h.get_by_label(label).click();
            for _ in 0..50 {
                h.run_steps(1);
                if h.state().study().is_complete() {
                    break;
                }
            }
            h.run_steps(2);
            assert_eq!(h.state().tab(), *tab, "{label}");
            assert_eq!(where_(&h), before, "{size:?}: the layout moved on {label}");
            // No text cut off at its side: a label, a tick or a title shown in part. (A row
            // scrolled half out of a list's foot is a list, not a cut.)
            let cut = common::layout::cut_texts(h.output());
            assert!(
                cut.is_empty(),
                "{size:?}, {label}: cut off at a side: {cut:?}"
            );
        }
    }
}
