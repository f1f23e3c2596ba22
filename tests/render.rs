//! Rendering on a real wgpu device (Mesa's lavapipe in CI): shader validation, goldens, and
//! pixel tests that check what the picture means. With no adapter these tests fail; they never
//! skip.

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};

use glam::{Vec2, Vec3};
use hexacal::measurement::Scheme;
use hexacal::measurement::plan::Direction;
use hexacal::render::{AdapterChoice, SHADERS};
use hexacal::scene::{
    self, Camera, CameraPreset, IterationSel, Layers, LineStrip, Scene, StripKind, ViewState,
};
use hexacal::snapshot::Snapshotter;
use hexacal::study::Study;

mod common;
use common::golden;

const SIZE: (u32, u32) = (640, 400);

fn study() -> &'static Study {
    common::builtin_study()
}

/// One device for all tests (lavapipe is slow to start), used one test at a time.
fn shots() -> MutexGuard<'static, Snapshotter> {
    static SHOTS: OnceLock<Mutex<Snapshotter>> = OnceLock::new();
    SHOTS
        .get_or_init(|| {
            let cpu = std::env::var_os("HEXACAL_REQUIRE_CPU_ADAPTER").is_some();
            let s = Snapshotter::new(if cpu {
                AdapterChoice::Cpu
            } else {
                AdapterChoice::Any
            })
            .unwrap_or_else(|e| panic!("rendering needs an adapter: {e}"));
            Mutex::new(s)
        })
        .lock()
        .unwrap_or_else(|p| p.into_inner())
}

fn view(test: &str, scheme: Scheme) -> ViewState {
    ViewState {
        test: test.into(),
        scheme,
        ..ViewState::default()
    }
}

fn focus(test: &str) -> Vec3 {
    scene::test_focus(&study().plan, test)
}

fn render(v: &ViewState, camera: &Camera) -> image::RgbaImage {
    shots().render(study(), v, camera, SIZE).expect("render")
}

fn render_scene(scene: &Scene, camera: &Camera) -> image::RgbaImage {
    shots().render_scene(scene, camera, SIZE).expect("render")
}

fn pixel(img: &image::RgbaImage, p: Vec2) -> [u8; 3] {
    let x = (p.x.round() as u32).min(img.width() - 1);
    let y = (p.y.round() as u32).min(img.height() - 1);
    let q = img.get_pixel(x, y).0;
    [q[0], q[1], q[2]]
}

/// Whether any pixel within `r` px of `p` satisfies `pred`.
fn near(img: &image::RgbaImage, p: Vec2, r: i32, pred: impl Fn([u8; 3]) -> bool) -> bool {
    (-r..=r).any(|dy| {
        (-r..=r).any(|dx| {
            let q = p + Vec2::new(dx as f32, dy as f32);
            q.x >= 0.0
                && q.y >= 0.0
                && (q.x as u32) < img.width()
                && (q.y as u32) < img.height()
                && pred(pixel(img, q))
        })
    })
}

fn is_blue(c: [u8; 3]) -> bool {
    c[2] > 150 && c[2] as i32 - c[0] as i32 > 80
}

fn is_red(c: [u8; 3]) -> bool {
    c[0] > 150 && c[0] as i32 - c[2] as i32 > 80 && c[0] as i32 - c[1] as i32 > 80
}

fn size_vec() -> Vec2 {
    Vec2::new(SIZE.0 as f32, SIZE.1 as f32)
}

#[test]
fn every_shader_parses_and_validates() {
    for (name, source) in SHADERS {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    }
    // Every file in shaders/ is one the renderer uses.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .expect("shaders folder")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut used: Vec<String> = SHADERS.iter().map(|(n, _)| (*n).to_string()).collect();
    used.sort();
    assert_eq!(files, used);
}

#[test]
fn ci_renders_on_a_cpu_adapter() {
    let s = shots();
    let info = &s.context().adapter_info;
    if std::env::var_os("HEXACAL_REQUIRE_CPU_ADAPTER").is_some() {
        assert_eq!(info.device_type, wgpu::DeviceType::Cpu, "{info:?}");
    }
    assert!(!info.name.is_empty());
}

#[test]
fn goldens_match() {
    let cases = [
        (
            "d-default-iso",
            view("d", Scheme::Default),
            Camera::preset(CameraPreset::Iso, focus("d")),
        ),
        (
            "k-proposed-top",
            view("k", Scheme::Proposed),
            Camera::preset(CameraPreset::Top, focus("k")),
        ),
        (
            "d-conv-a-jig",
            view("d", Scheme::ConvA),
            Camera::preset(CameraPreset::Jig, focus("d")),
        ),
    ];
    for (name, v, camera) in cases {
        let image = render(&v, &camera);
        golden::check(name, &image);
    }
}

#[test]
fn two_runs_give_the_same_image() {
    let v = view("k", Scheme::ConvB);
    let camera = Camera::preset(CameraPreset::Iso, focus("k"));
    let a = render(&v, &camera);
    let b = render(&v, &camera);
    assert!(a.as_raw() == b.as_raw(), "renders differ");
}

#[test]
fn the_golden_tolerance_catches_a_shifted_trajectory() {
    let v = view("d", Scheme::Default);
    let camera = Camera::preset(CameraPreset::Jig, focus("d"));
    let mut scene = scene::build(study(), &v).expect("scene");
    let reference = render_scene(&scene, &camera);
    // The same picture again passes; the trajectory moved by 3 mm (≈ 6 µm at ×500) does not.
    assert!(golden::matches(&render_scene(&scene, &camera), &reference));
    for line in scene
        .lines
        .iter_mut()
        .filter(|l| l.kind == StripKind::Trajectory)
    {
        for p in &mut line.points {
            *p += Vec3::new(3.0, 0.0, 0.0);
        }
    }
    let shifted = render_scene(&scene, &camera);
    assert!(
        !golden::matches(&shifted, &reference),
        "a 3 mm shift changed only {:.4} % of pixels",
        100.0 * golden::differing_fraction(&shifted, &reference)
    );
}

/// A scene with nothing but a trajectory of constant ΔR and the reference circle.
fn circle_scene(delta_um: f64, m: f32) -> Scene {
    let theta: Vec<f64> = (0..360).map(|k| f64::from(k).to_radians()).collect();
    let strip = |d: f64, color: [f32; 4], kind| LineStrip {
        points: scene::trajectory_points(Vec3::ZERO, 150.0, &theta, &vec![d; 360], m),
        color,
        width_px: 3.0,
        on_top: true,
        kind,
    };
    Scene {
        lines: vec![
            strip(0.0, [0.0, 0.0, 0.0, 1.0], StripKind::ReferenceCircle),
            strip(delta_um, [0.02, 0.30, 0.95, 1.0], StripKind::Trajectory),
        ],
        ..Scene::default()
    }
}

#[test]
fn in_a_top_view_the_trajectory_sits_at_the_magnified_radius() {
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 1200.0), Vec3::ZERO);
    let (delta, m) = (100.0, 500.0);
    let image = render_scene(&circle_scene(delta, m), &camera);
    let size = size_vec();
    let expected = 150.0 + m * delta as f32 * 1e-3;
    for angle in [0.0f32, 90.0, 200.0, 300.0] {
        let dir = Vec3::new(angle.to_radians().cos(), angle.to_radians().sin(), 0.0);
        let at = |r: f32| camera.project(dir * r, size).expect("in front");
        assert!(
            near(&image, at(expected), 1, is_blue),
            "no trajectory at R + M·ΔR = {expected} mm, {angle}°"
        );
        assert!(
            !near(&image, at(expected - 25.0), 2, is_blue),
            "trajectory colour 25 mm inside its radius at {angle}°"
        );
        assert!(
            near(&image, at(150.0), 1, |c| c.iter().all(|v| *v < 60)),
            "no reference circle at R at {angle}°"
        );
    }
}

#[test]
fn the_centre_deviation_arrow_points_to_the_least_squares_centre() {
    let mut v = view("k", Scheme::Default);
    v.layers = Layers {
        machine: false,
        jig: false,
        ballbar: false,
        reference_circle: false,
        trajectory: false,
        predicted: false,
        measured: false,
        centre_arrow: true,
        base_corrections: false,
        triad: false,
        scale_bar: false,
        labels: false,
        workspace: false,
    };
    v.magnification = 200.0;
    let c = focus("k");
    let camera = Camera::look_at(c + Vec3::new(0.0, 0.0, 1200.0), c);
    let built = scene::build(study(), &v).expect("scene");
    let offset = built.facts.center_offset_um;
    assert!(
        offset.length() > 50.0,
        "uncalibrated k should be off centre: {offset}"
    );
    let image = render_scene(&built, &camera);
    let size = size_vec();
    let dir = offset.normalize().extend(0.0);
    let len = offset.length() * 1e-3 * v.magnification;
    let ahead = camera.project(c + dir * len * 0.5, size).expect("ahead");
    let behind = camera.project(c - dir * len * 0.5, size).expect("behind");
    assert!(near(&image, ahead, 1, is_red), "no arrow along the offset");
    assert!(
        !near(&image, behind, 3, is_red),
        "arrow drawn the wrong way"
    );
}

#[test]
fn a_struts_colour_follows_its_stroke_use() {
    let mut a = view("d", Scheme::Default);
    a.layers.labels = false;
    a.layers.triad = false;
    let mut b = a.clone();
    a.angle_deg = 0.0;
    b.angle_deg = 180.0;
    let sa = scene::build(study(), &a).expect("scene");
    let sb = scene::build(study(), &b).expect("scene");
    // The strut whose stroke use changes most between the two ends of the circle.
    let i = (0..6)
        .max_by(|&i, &j| {
            let d = |k: usize| (sa.facts.stroke_use[k] - sb.facts.stroke_use[k]).abs();
            d(i).total_cmp(&d(j))
        })
        .expect("six struts");
    let change = sa.facts.stroke_use[i] - sb.facts.stroke_use[i];
    assert!(change.abs() > 0.02, "stroke use barely changes: {change}");
    assert_ne!(sa.facts.strut_colors[i], sb.facts.strut_colors[i]);
    let camera = Camera::preset(CameraPreset::Iso, focus("d"));
    let size = size_vec();
    let sample = |s: &Scene| {
        let (q, p) = s.facts.strut_ends[i];
        let mid = q + (p - q).normalize() * 200.0;
        let image = render_scene(s, &camera);
        pixel(&image, camera.project(mid, size).expect("visible"))
    };
    let (ca, cb) = (sample(&sa), sample(&sb));
    // Longer means redder on the colour scale (blue → green → yellow → red).
    let redness = |c: [u8; 3]| c[0] as i32 - c[2] as i32;
    if change > 0.0 {
        assert!(redness(ca) > redness(cb), "{ca:?} vs {cb:?}");
    } else {
        assert!(redness(cb) > redness(ca), "{ca:?} vs {cb:?}");
    }
}

#[test]
fn default_shows_a_larger_trajectory_than_proposed_at_d_and_k() {
    for test in ["d", "k"] {
        let peak = |scheme| {
            scene::build(study(), &view(test, scheme))
                .expect("scene")
                .facts
                .peak_error_um
        };
        let (default, proposed) = (peak(Scheme::Default), peak(Scheme::Proposed));
        assert!(
            default > 5.0 * proposed,
            "test {test}: Default {default} µm, Proposed {proposed} µm"
        );
    }
}

#[test]
fn stepping_iterations_shrinks_the_trajectory() {
    let peaks: Vec<f32> = (0..=2)
        .map(|i| {
            let mut v = view("k", Scheme::Proposed);
            v.iteration = IterationSel::Index(i);
            v.direction = Direction::Cw;
            scene::build(study(), &v)
                .expect("scene")
                .facts
                .peak_error_um
        })
        .collect();
    assert!(peaks[1] < 0.2 * peaks[0], "{peaks:?}");
    assert!(peaks[2] <= peaks[1] * 1.05, "{peaks:?}");
}

/// Draws into a one-sample target of `format` with `record`, cleared to transparent black,
/// and reads it back.
fn draw_into(
    ctx: &hexacal::render::RenderContext,
    format: wgpu::TextureFormat,
    size: (u32, u32),
    record: impl FnOnce(&mut wgpu::RenderPass<'_>),
) -> image::RgbaImage {
    let target =
        hexacal::render::OffscreenTarget::with_samples(ctx, size, format, 1).expect("target");
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: None,
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target.frame_target().color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        record(&mut pass);
    }
    target.copy_to_readback(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    target.read_rgba(ctx).expect("read back")
}

#[test]
fn a_stroke_covers_its_width_and_keeps_its_colour_in_either_colour_space() {
    use hexacal::render::{Segment2d, Strokes};
    let s = shots();
    let ctx = s.context();
    let segment = Segment2d {
        a: [20.0, 50.0],
        b: [180.0, 50.0],
        width_px: 5.0,
        color: [200, 30, 30, 255],
        square_ends: false,
    };
    for format in [
        wgpu::TextureFormat::Rgba8UnormSrgb,
        wgpu::TextureFormat::Rgba8Unorm,
    ] {
        let strokes = Strokes::new(ctx, format);
        let batch = strokes
            .upload(&ctx.device, &[segment], [200.0, 100.0])
            .expect("one segment");
        let img = draw_into(ctx, format, (200, 100), |pass| strokes.draw(pass, &batch));
        let at = |x: u32, y: u32| img.get_pixel(x, y).0;
        // Pixel centres sit at y + 0.5: rows 48 to 51 lie inside the 5 px band round y = 50,
        // rows 47 and 52 half inside, rows beyond outside.
        for y in 48..=51 {
            let p = at(100, y);
            for (c, want) in p.iter().zip([200u8, 30, 30, 255]) {
                assert!(c.abs_diff(want) <= 2, "{format:?} row {y}: {p:?}");
            }
        }
        for y in [47, 52] {
            let a = at(100, y)[3];
            assert!(a.abs_diff(128) <= 8, "{format:?} row {y}: alpha {a}");
        }
        for y in [45, 54, 80] {
            assert_eq!(at(100, y)[3], 0, "{format:?} row {y} is outside the stroke");
        }
        // Round ends: half a width past the end points, no further.
        assert_eq!(at(181, 50)[3], 255, "{format:?}");
        // (182.5, 50.5) is 2.55 px from the end point (180, 50): 0.45 covered.
        let cover = 3.0 - 2.5f64.hypot(0.5);
        let a = at(182, 50)[3];
        assert!(
            (f64::from(a) - cover * 255.0).abs() <= 3.0,
            "{format:?}: alpha {a}"
        );
        assert_eq!(at(184, 50)[3], 0, "{format:?}");
        assert_eq!(at(15, 50)[3], 0, "{format:?}");
        // Premultiplied: in a gamma-space target a half-covered pixel has half the colour.
        if format == wgpu::TextureFormat::Rgba8Unorm {
            let edge = at(100, 52);
            assert!(edge[0].abs_diff(100) <= 6, "{edge:?}");
        }
    }
}

#[test]
fn a_rectangle_stroke_fills_its_rectangle_with_square_edges() {
    use hexacal::render::{Segment2d, Strokes};
    let s = shots();
    let ctx = s.context();
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let strokes = Strokes::new(ctx, format);
    let rect = Segment2d::rect([20.0, 30.0], [120.0, 70.0], [30, 90, 200, 255]);
    let batch = strokes
        .upload(&ctx.device, &[rect], [200.0, 100.0])
        .expect("one rectangle");
    let img = draw_into(ctx, format, (200, 100), |pass| strokes.draw(pass, &batch));
    let alpha = |x: u32, y: u32| img.get_pixel(x, y).0[3];
    // Inside, to the corners (a round end would leave them out).
    for (x, y) in [(70, 50), (20, 30), (119, 30), (20, 69), (119, 69)] {
        let p = img.get_pixel(x, y).0;
        assert_eq!(p, [30, 90, 200, 255], "({x}, {y})");
    }
    // Outside every edge, and nothing past the ends.
    for (x, y) in [(19, 50), (120, 50), (70, 29), (70, 70), (125, 50), (15, 50)] {
        assert_eq!(alpha(x, y), 0, "({x}, {y}) is outside");
    }
}

#[test]
fn the_blit_shows_a_snapshot_unchanged() {
    use hexacal::render::{Blit, COLOR_FORMAT, OffscreenTarget, SceneRenderer};
    let s = shots();
    let scene = scene::build(study(), &view("k", Scheme::Default)).expect("scene");
    let camera = Camera::preset(CameraPreset::Iso, focus("k"));
    // The adapter as it is, and as one that cannot view a texture in another format (the GL
    // backend's), where a gamma-space pass gets the image decoded and encoded again.
    let mut without_view_formats = s.context().clone();
    without_view_formats.view_formats = false;
    for ctx in [s.context(), &without_view_formats] {
        let mut renderer = SceneRenderer::new(ctx, COLOR_FORMAT);
        let mut source: Option<OffscreenTarget> = None;
        let original = hexacal::render::render_to_image(
            ctx,
            &mut renderer,
            &mut source,
            &scene,
            &camera,
            SIZE,
        )
        .expect("render");
        let source = source.expect("the target drawn into");
        assert_eq!(source.display_view().is_some(), ctx.view_formats);
        // An sRGB pass (the image decoded and encoded again) and a gamma-space one (bytes as
        // they are, as egui's pass is).
        for format in [COLOR_FORMAT, wgpu::TextureFormat::Rgba8Unorm] {
            let blit = Blit::new(ctx, format);
            let bind_group = blit.bind(ctx, &source);
            let shown = draw_into(ctx, format, SIZE, |pass| blit.draw(pass, &bind_group));
            let worst = original
                .pixels()
                .zip(shown.pixels())
                .flat_map(|(a, b)| (0..4).map(move |c| a[c].abs_diff(b[c])))
                .max()
                .unwrap_or(0);
            let views = ctx.view_formats;
            assert!(
                worst <= 1,
                "{format:?}, view formats {views}: a channel differs by {worst}"
            );
        }
    }
}

#[test]
fn without_msaa_the_picture_is_the_same_but_for_its_edges() {
    use hexacal::render::{COLOR_FORMAT, SceneRenderer};
    let s = shots();
    let ctx = s.context();
    let scene = scene::build(study(), &view("d", Scheme::Default)).expect("scene");
    let camera = Camera::preset(CameraPreset::Iso, focus("d"));
    let render = |samples| {
        let mut renderer =
            SceneRenderer::with_quality(ctx, COLOR_FORMAT, samples, hexacal::render::Detail::Full);
        let mut target = None;
        hexacal::render::render_to_image(ctx, &mut renderer, &mut target, &scene, &camera, SIZE)
            .expect("render")
    };
    let (smooth, sharp) = (render(4), render(1));
    let differing = smooth
        .pixels()
        .zip(sharp.pixels())
        .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 40))
        .count();
    let share = differing as f64 / f64::from(SIZE.0 * SIZE.1);
    // Only edge pixels differ, and some do (the samples are really taken).
    assert!(share < 0.03, "{:.2} % of pixels differ", share * 100.0);
    assert!(differing > 0, "MSAA changed nothing");
}

#[test]
fn the_window_adapter_check_agrees_with_the_adapter_a_context_gets() {
    // What decides whether the app's drawing threads yield to the study: the same request as a
    // context with any adapter makes, so the two must agree; where the tests are made to run on
    // a software rasteriser, it must be reported as one.
    let cpu = hexacal::render::RenderContext::default_adapter_is_cpu();
    let ctx = hexacal::render::RenderContext::headless(hexacal::render::AdapterChoice::Any)
        .expect("a context");
    assert_eq!(cpu, ctx.adapter_info.device_type == wgpu::DeviceType::Cpu);
    if std::env::var_os("HEXACAL_REQUIRE_CPU_ADAPTER").is_some() {
        assert!(cpu, "a CPU adapter was required: {:?}", ctx.adapter_info);
    }
}
