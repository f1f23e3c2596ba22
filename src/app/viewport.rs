//! The 3D viewport: the renderer draws into an offscreen texture that egui shows, so the
//! window and the headless snapshots share every line of drawing code. Orbit, pan, zoom,
//! presets; hovering a strut or base joint tells its numbers; clicking a bore selects its test.

use std::path::Path;

use glam::{Vec2, Vec3};

use super::HexacalApp;
use crate::render::{Blit, OffscreenTarget, RenderContext, SceneRenderer, render_to_image};
use crate::scene::{Camera, CameraPreset, ViewState};
use crate::study::Study;

/// A camera orbiting a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// Point orbited, mm.
    pub target: Vec3,
    /// Azimuth of the eye about +Z, degrees from −Y.
    pub yaw_deg: f32,
    /// Elevation, degrees.
    pub pitch_deg: f32,
    /// Eye distance, mm.
    pub distance: f32,
}

impl OrbitCamera {
    /// The whole machine, looking at the test circle from the front right.
    pub fn framing(focus: Vec3) -> Self {
        Self {
            target: Vec3::new(focus.x * 0.5, focus.y * 0.5, 450.0),
            yaw_deg: 25.0,
            pitch_deg: 24.0,
            distance: 4300.0,
        }
    }

    /// From a preset.
    pub fn preset(preset: CameraPreset, focus: Vec3) -> Self {
        let c = Camera::preset(preset, focus);
        let d = c.eye - c.target;
        let distance = d.length().max(1.0);
        Self {
            target: c.target,
            yaw_deg: d.x.atan2(-d.y).to_degrees(),
            pitch_deg: (d.z / distance).asin().to_degrees().min(89.5),
            distance,
        }
    }

    /// Moves the target, keeping the view direction.
    pub fn set_target(&mut self, focus: Vec3) {
        self.target = Vec3::new(focus.x, focus.y, self.target.z.max(focus.z));
    }

    /// The renderer's camera.
    pub fn camera(&self) -> Camera {
        let (yaw, pitch) = (self.yaw_deg.to_radians(), self.pitch_deg.to_radians());
        let dir = Vec3::new(
            yaw.sin() * pitch.cos(),
            -yaw.cos() * pitch.cos(),
            pitch.sin(),
        );
        Camera::look_at(self.target + dir * self.distance, self.target)
    }
}

/// The test circle's centre.
pub fn focus_of(study: &Study, test: &str) -> Vec3 {
    crate::scene::test_focus(&study.plan, test)
}

/// The renderers of the viewport: with MSAA and full detail for a still picture and saved
/// images, without MSAA and with coarser round shapes for a moving one (a software rasteriser
/// pays several times over for the samples, and for every triangle).
struct Gpu {
    ctx: RenderContext,
    still: SceneRenderer,
    moving: SceneRenderer,
    /// Copies the picture into egui's pass (see `render::Blit` for why not an egui image).
    blit: std::sync::Arc<Blit>,
    /// Draws the plot curves in egui's pass.
    curves: std::sync::Arc<super::curves::CurveGpu>,
}

/// The picture as an egui paint callback: the blit of the target's image into the
/// callback's rectangle of egui's pass.
struct Picture {
    blit: std::sync::Arc<Blit>,
    bind_group: wgpu::BindGroup,
}

impl eframe::egui_wgpu::CallbackTrait for Picture {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        _resources: &eframe::egui_wgpu::CallbackResources,
    ) {
        self.blit.draw(render_pass, &self.bind_group);
    }
}

/// The GPU side of the viewport.
pub struct Viewport {
    gpu: Option<Gpu>,
    /// Targets of the still and the moving picture.
    targets: [Option<OffscreenTarget>; 2],
    snapshot_target: Option<OffscreenTarget>,
    /// Binds the target shown now.
    bind_group: Option<wgpu::BindGroup>,
    /// What the texture shows now: (scene, camera, size, moving), to skip redrawing a still
    /// picture.
    shown: Option<(usize, Camera, (u32, u32), bool)>,
    /// Time of the last draw, ms.
    pub draw_ms: f32,
}

impl Viewport {
    /// Uses the window's device (none in a test without wgpu: the viewport then says so).
    pub fn new(state: Option<eframe::egui_wgpu::RenderState>) -> Self {
        let gpu = state.as_ref().map(|s| {
            let ctx = RenderContext::from_parts(s.device.clone(), s.queue.clone(), &s.adapter);
            let mut still = SceneRenderer::new(&ctx, crate::render::COLOR_FORMAT);
            let mut moving = SceneRenderer::with_quality(
                &ctx,
                crate::render::COLOR_FORMAT,
                1,
                crate::render::Detail::Coarse,
            );
            // egui draws the scene's text in the window (see `paint_labels`).
            still.draw_text = false;
            moving.draw_text = false;
            let blit = std::sync::Arc::new(Blit::new(&ctx, s.target_format));
            let curves = std::sync::Arc::new(super::curves::CurveGpu::new(&ctx, s.target_format));
            Gpu {
                ctx,
                still,
                moving,
                blit,
                curves,
            }
        });
        Self {
            gpu,
            targets: [None, None],
            snapshot_target: None,
            bind_group: None,
            shown: None,
            draw_ms: 0.0,
        }
    }

    /// Whether the picture shown was drawn at the moving view's quality (`None` before the first).
    pub fn shows_moving_quality(&self) -> Option<bool> {
        self.shown.map(|s| s.3)
    }

    /// What draws the plot curves (none without a wgpu device: egui draws them then).
    pub fn curve_gpu(&self) -> Option<std::sync::Arc<super::curves::CurveGpu>> {
        self.gpu.as_ref().map(|g| g.curves.clone())
    }

    /// Draws `view` at `size` pixels (without MSAA when `moving`) and returns the paint
    /// callback that shows it.
    fn draw(
        &mut self,
        scene: &std::sync::Arc<crate::scene::Scene>,
        camera: &Camera,
        size: (u32, u32),
        moving: bool,
    ) -> Result<Picture, String> {
        let key = (
            std::sync::Arc::as_ptr(scene) as usize,
            *camera,
            size,
            moving,
        );
        let Some(gpu) = &mut self.gpu else {
            return Err("no wgpu device: the 3D view needs the wgpu renderer".into());
        };
        if let (Some(bind_group), Some(shown)) = (&self.bind_group, &self.shown)
            && *shown == key
        {
            return Ok(Picture {
                blit: gpu.blit.clone(),
                bind_group: bind_group.clone(),
            });
        }
        let started = web_time::Instant::now();
        let ctx = &gpu.ctx;
        let renderer = if moving {
            &mut gpu.moving
        } else {
            &mut gpu.still
        };
        let slot = &mut self.targets[usize::from(moving)];
        let resized = slot.as_ref().is_none_or(|t| t.size() != size);
        if resized {
            *slot = Some(
                OffscreenTarget::with_samples(
                    ctx,
                    size,
                    crate::render::COLOR_FORMAT,
                    renderer.samples(),
                )
                .map_err(|e| e.to_string())?,
            );
        }
        let Some(target) = slot.as_ref() else {
            return Err("no target".into());
        };
        // The bind group must point at the other target when the picture starts or stops
        // moving, as well as when it is resized.
        let fresh = resized || self.shown.is_none_or(|s| s.3 != moving);
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("viewport"),
            });
        renderer.draw(ctx, &mut encoder, scene, camera, &target.frame_target());
        ctx.queue.submit([encoder.finish()]);
        let bind_group = match (&self.bind_group, fresh) {
            (Some(b), false) => b.clone(),
            _ => gpu.blit.bind(ctx, target),
        };
        self.bind_group = Some(bind_group.clone());
        self.draw_ms = started.elapsed().as_secs_f32() * 1e3;
        self.shown = Some(key);
        Ok(Picture {
            blit: gpu.blit.clone(),
            bind_group,
        })
    }

    /// Renders the current view at 1280×800 and writes a PNG.
    pub fn save_png(
        &mut self,
        study: &Study,
        view: &ViewState,
        camera: &Camera,
        path: &Path,
    ) -> Result<(), String> {
        let Some(Gpu {
            ctx,
            still: renderer,
            ..
        }) = &mut self.gpu
        else {
            return Err("no wgpu device".into());
        };
        let scene = crate::scene::build(study, view).map_err(|e| e.to_string())?;
        // A saved image explains itself as a headless snapshot does: with its text.
        renderer.draw_text = true;
        let image = render_to_image(
            ctx,
            renderer,
            &mut self.snapshot_target,
            &scene,
            camera,
            (1280, 800),
        );
        renderer.draw_text = false;
        let image = image.map_err(|e| e.to_string())?;
        crate::snapshot::write_png(&image, path).map_err(|e| e.to_string())
    }
}

fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-6)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

/// The viewport in the central panel.
pub fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let mut preset = None;
    // The demo shows the picture alone: its camera is the story's.
    if !app.play.demo {
        ui.horizontal(|ui| {
            ui.label("Camera:");
            for (label, p) in [
                ("Iso", CameraPreset::Iso),
                ("Top", CameraPreset::Top),
                ("Front", CameraPreset::Front),
                ("Jig", CameraPreset::Jig),
            ] {
                if ui.button(label).clicked() {
                    preset = Some(p);
                }
            }
            if ui.button("Frame (F)").clicked() {
                app.camera = OrbitCamera::framing(focus_of(&app.study, &app.view.test));
            }
            ui.checkbox(&mut app.play.turntable, "Turntable")
                .on_hover_text("turn the camera slowly round the machine");
        });
    }
    let (rect, response) =
        ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
    // Orbit with the primary button, pan with the secondary or middle, zoom with the wheel.
    if response.dragged_by(egui::PointerButton::Primary) {
        let d = response.drag_delta();
        app.camera.yaw_deg -= d.x * 0.3;
        if app.play.demo {
            // The user takes over from where they were before the demo.
            app.stop_demo();
        }
        app.camera.pitch_deg = (app.camera.pitch_deg + d.y * 0.3).clamp(-5.0, 89.5);
    }
    if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
    {
        let d = response.drag_delta();
        let cam = app.camera.camera();
        let forward = (cam.target - cam.eye).normalize_or_zero();
        let right = forward.cross(cam.up).normalize_or_zero();
        let up = right.cross(forward);
        let scale = app.camera.distance * 0.0009;
        app.camera.target += (-right * d.x + up * d.y) * scale;
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            app.camera.distance =
                (app.camera.distance * (-scroll * 0.002).exp()).clamp(300.0, 12000.0);
        }
    }
    // While the picture moves, and while new studies come (see `STILL_AFTER`), half
    // resolution and no MSAA (a small part of the software rasteriser's work); full resolution
    // with MSAA once it is still.
    let now = web_time::Instant::now();
    let previewing = match app.preview_until {
        Some(until) if now < until => {
            // The full picture follows when the edits pause.
            ui.ctx().request_repaint_after(until - now);
            true
        }
        _ => {
            app.preview_until = None;
            false
        }
    };
    let moving = response.dragged() || app.play.playing_motion || app.play.turntable || previewing;
    let ppp = ui.ctx().pixels_per_point() * if moving { 0.5 } else { 1.0 };
    let size = (
        ((rect.width() * ppp) as u32).clamp(16, 8192),
        ((rect.height() * ppp) as u32).clamp(16, 8192),
    );
    let camera = app.camera.camera();
    let study = app.study.clone();
    let scene = match app.scene() {
        Ok(s) => s,
        Err(e) => {
            paint_error(ui, rect, e);
            return;
        }
    };
    match app.viewport.draw(&scene, &camera, size, moving) {
        Ok(picture) => {
            ui.painter()
                .add(eframe::egui_wgpu::Callback::new_paint_callback(
                    rect, picture,
                ));
        }
        Err(e) => paint_error(ui, rect, e),
    }
    super::labels::paint_labels(ui, rect, &scene, &camera, app.viewport.curve_gpu());
    if let Some(p) = preset {
        app.camera = OrbitCamera::preset(p, focus_of(&study, &app.view.test));
    }
    // Hover and click: projected positions in points.
    let Some(pointer) = response.hover_pos() else {
        return;
    };
    let view_size = Vec2::new(rect.width(), rect.height());
    let to_screen = |p: Vec3| {
        camera
            .project(p, view_size)
            .map(|q| rect.min + egui::vec2(q.x, q.y))
    };
    let pointer_v = Vec2::new(pointer.x, pointer.y);
    let result = study.results.iter().find(|r| r.scheme == app.view.scheme);
    let identification = result.and_then(|r| r.identification.as_ref());
    let params = app
        .traces()
        .first()
        .map_or_else(crate::model::KinematicParams::zero, |(_, t)| t.params);
    let mut tip: Option<String> = None;
    // Base joints first (they sit at a strut's end).
    for (i, (q, _)) in scene.facts.strut_ends.iter().enumerate() {
        if let Some(s) = to_screen(*q)
            && (Vec2::new(s.x, s.y) - pointer_v).length() < 14.0
        {
            let dq = params.dq_mm[i];
            let std = identification.map(|id| {
                (0..3)
                    .map(|k| id.uncertainty.std_um[6 + 3 * i + k])
                    .collect::<Vec<_>>()
            });
            let std_text = std.map_or(String::new(), |s| {
                format!("\n± {:.2} / {:.2} / {:.2} µm (1σ)", s[0], s[1], s[2])
            });
            tip = Some(format!(
                "base joint {}\nΔQ = ({:+.1}, {:+.1}, {:+.1}) µm{std_text}",
                i + 1,
                dq[0] * 1e3,
                dq[1] * 1e3,
                dq[2] * 1e3
            ));
        }
    }
    if tip.is_none() {
        for (i, (q, p)) in scene.facts.strut_ends.iter().enumerate() {
            if let (Some(a), Some(b)) = (to_screen(*q), to_screen(*p))
                && distance_to_segment(pointer_v, Vec2::new(a.x, a.y), Vec2::new(b.x, b.y)) < 10.0
            {
                let std = identification.map_or(String::new(), |id| {
                    format!(" ± {:.2}", id.uncertainty.std_um[i])
                });
                tip = Some(format!(
                    "strut {}\nlength {:.3} mm\nstroke use {:.0} %\nidentified ΔL {:+.1}{std} µm",
                    i + 1,
                    scene.facts.strut_lengths[i],
                    100.0 * scene.facts.stroke_use[i],
                    params.dl_mm[i] * 1e3
                ));
                break;
            }
        }
    }
    // Bores: hover names the tests there; a click selects the next of them.
    let mut clicked_bore = None;
    for bore in &study.plan.jig.bores {
        let c = Vec3::new(bore.xy_mm[0] as f32, bore.xy_mm[1] as f32, 0.0);
        if let Some(s) = to_screen(c)
            && (Vec2::new(s.x, s.y) - pointer_v).length() < 14.0
        {
            let tests: Vec<String> = study
                .plan
                .tests
                .iter()
                .filter(|t| t.bore == bore.number)
                .map(|t| t.name.clone())
                .collect();
            if tip.is_none() {
                tip = Some(format!("bore {}: tests {}", bore.number, tests.join(", ")));
            }
            if response.clicked() {
                clicked_bore = Some(tests);
            }
        }
    }
    if let Some(tests) = clicked_bore
        && !tests.is_empty()
    {
        let next = tests
            .iter()
            .position(|t| *t == app.view.test)
            .map_or(0, |i| (i + 1) % tests.len());
        app.select_test(&tests[next].clone());
    }
    if let Some(text) = tip {
        let galley = ui.painter().layout_no_wrap(
            text,
            egui::FontId::proportional(14.0),
            egui::Color32::from_gray(20),
        );
        // Below right of the pointer, or flipped to stay inside the view near its edges; on the
        // tooltip layer, so that nothing clips or covers it.
        let size = galley.size();
        let mut at = pointer + egui::vec2(16.0, 16.0);
        if at.x + size.x + 6.0 > rect.max.x {
            at.x = pointer.x - 16.0 - size.x;
        }
        if at.y + size.y + 6.0 > rect.max.y {
            at.y = pointer.y - 16.0 - size.y;
        }
        let bg = egui::Rect::from_min_size(at, size).expand(6.0);
        let painter = ui.ctx().layer_painter(egui::LayerId::new(
            egui::Order::Tooltip,
            egui::Id::unique("viewport tooltip"),
        ));
        painter.rect_filled(
            bg,
            0.0,
            egui::Color32::from_rgba_unmultiplied(255, 255, 240, 235),
        );
        painter.galley(at, galley, egui::Color32::from_gray(20));
    }
}

/// Why the picture is missing, in its place.
fn paint_error(ui: &egui::Ui, rect: egui::Rect, message: String) {
    ui.painter().text(
        rect.center(),
        egui::Align2::CENTER_CENTER,
        message,
        egui::FontId::proportional(16.0),
        egui::Color32::from_rgb(180, 30, 30),
    );
}
