//! The app's plots with no window: a plot tab drawn by the app's own code, in one egui pass,
//! into an offscreen texture on the headless device (software Vulkan where there is no GPU),
//! for `hexacal plot` and the report.

use std::sync::Arc;

use super::{HexacalApp, PlotTab};
use crate::evaluation::IterationSel;
use crate::measurement::Scheme;
use crate::render::{AdapterChoice, OffscreenTarget, RenderContext, RenderError};

/// egui blends in gamma space and writes gamma-encoded colour: a plain (not sRGB) target keeps
/// its bytes as they are, which is what a PNG holds.
const PLOT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
use crate::study::Study;

/// The margin round a plot image, pixels: the plot is this much narrower than the image on
/// each side.
pub const PLOT_MARGIN_PX: f32 = 12.0;

/// Which plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    /// The polar error plot of a test (Fig. 6 for one scheme).
    Polar,
    /// The four schemes' jig tests of a test overlaid (the paper's Fig. 6).
    Schemes,
    /// RMS residual per iteration.
    Convergence,
    /// Identified parameters ± σ, with the correlation heat map.
    Parameters,
    /// Singular values and the blind directions.
    Singular,
    /// Table III beside the paper.
    Table3,
    /// Fig. 7: flatness and parallelity.
    Flatness,
    /// ISO 230-4 figures and the ranked diagnostics of a test.
    Iso,
    /// A measured study's fit and leave-one-test-out.
    Measured,
    /// The workspace accuracy map.
    Workspace,
    /// The Monte Carlo's box plots (the runs set with [`PlotPainter::set_montecarlo`]).
    MonteCarlo,
    /// The plan designer (the design set with [`PlotPainter::set_design`]).
    Plan,
}

impl PlotKind {
    /// Every kind, with its command-line name.
    pub const ALL: [(PlotKind, &'static str); 12] = [
        (PlotKind::Polar, "polar"),
        (PlotKind::Schemes, "schemes"),
        (PlotKind::Convergence, "convergence"),
        (PlotKind::Parameters, "parameters"),
        (PlotKind::Singular, "singular"),
        (PlotKind::Table3, "table3"),
        (PlotKind::Flatness, "flatness"),
        (PlotKind::Iso, "iso"),
        (PlotKind::Measured, "measured"),
        (PlotKind::Workspace, "workspace"),
        (PlotKind::MonteCarlo, "montecarlo"),
        (PlotKind::Plan, "plan"),
    ];

    /// Its command-line name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(k, _)| *k == self)
            .map_or("plot", |(_, n)| n)
    }

    /// The kind of a command-line name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(k, _)| *k)
    }

    /// Whether it shows one test (the others show the whole study).
    pub fn per_test(self) -> bool {
        matches!(self, PlotKind::Polar | PlotKind::Schemes | PlotKind::Iso)
    }

    fn tab(self) -> PlotTab {
        match self {
            PlotKind::Polar | PlotKind::Schemes => PlotTab::Polar,
            PlotKind::Convergence => PlotTab::Convergence,
            PlotKind::Parameters => PlotTab::Parameters,
            PlotKind::Singular => PlotTab::Singular,
            PlotKind::Table3 => PlotTab::Table,
            PlotKind::Flatness => PlotTab::Flatness,
            PlotKind::Iso => PlotTab::Iso,
            PlotKind::Measured => PlotTab::Measured,
            PlotKind::Workspace => PlotTab::Workspace,
            PlotKind::MonteCarlo => PlotTab::MonteCarlo,
            PlotKind::Plan => PlotTab::Plan,
        }
    }
}

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotRequest {
    /// The plot.
    pub kind: PlotKind,
    /// The test (the first of the plan when `None`).
    pub test: Option<String>,
    /// The scheme.
    pub scheme: Scheme,
    /// The iteration.
    pub iteration: IterationSel,
    /// Image size, pixels.
    pub size: (u32, u32),
    /// Dark theme (the app's); light reads better on paper.
    pub dark: bool,
    /// The polar plot's µm per division (automatic when `None`).
    pub division_um: Option<f64>,
    /// Whether the polar plot keeps the test's one scale for every iteration and scheme (its
    /// uncalibrated jig test's), as the app does; otherwise it is scaled to what it shows.
    pub one_scale: bool,
}

/// A text a plot draws: what it says, where (pixels) and the rectangle it is clipped to.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawnText {
    /// The text.
    pub text: String,
    /// Where it is drawn, pixels.
    pub rect: egui::Rect,
    /// What it is clipped to, pixels.
    pub clip: egui::Rect,
}

fn collect_texts(shape: &egui::Shape, clip: egui::Rect, out: &mut Vec<DrawnText>) {
    match shape {
        egui::Shape::Text(t) => {
            let text = t.galley.text().to_string();
            if !text.trim().is_empty() {
                out.push(DrawnText {
                    text,
                    rect: t.galley.rect.translate(t.pos.to_vec2()),
                    clip,
                });
            }
        }
        egui::Shape::Vec(shapes) => {
            for s in shapes {
                collect_texts(s, clip, out);
            }
        }
        _ => {}
    }
}

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The plot has nothing to show for this study, or a setting is wrong.
    #[error("{0}")]
    Request(String),
}

/// The device, egui's renderer and the app state the plots are drawn from: many plots of one
/// study without setting up again.
pub struct PlotPainter {
    gpu: RenderContext,
    renderer: eframe::egui_wgpu::Renderer,
    egui: egui::Context,
    app: HexacalApp,
    target: Option<OffscreenTarget>,
}

impl PlotPainter {
    /// Sets up rendering on an adapter of `choice` for plots of `study`.
    pub fn new(study: Arc<Study>, choice: AdapterChoice) -> Result<Self, PlotError> {
        let gpu = RenderContext::headless(choice)?;
        Ok(Self::on(gpu, study))
    }

    /// Plots of `study` drawn on `gpu`.
    pub fn on(gpu: RenderContext, study: Arc<Study>) -> Self {
        let renderer = eframe::egui_wgpu::Renderer::new(
            &gpu.device,
            PLOT_FORMAT,
            eframe::egui_wgpu::RendererOptions::default(),
        );
        let egui = egui::Context::default();
        let mut app =
            HexacalApp::with_parts(&egui, None, None, study, super::AppOptions::default());
        app.interactive = false;
        Self {
            gpu,
            renderer,
            egui,
            app,
            target: None,
        }
    }

    /// The device in use.
    pub fn context(&self) -> &RenderContext {
        &self.gpu
    }

    /// The Monte Carlo runs the `montecarlo` plot shows.
    pub fn set_montecarlo(&mut self, mc: Arc<crate::study::montecarlo::MonteCarlo>) {
        self.app.set_montecarlo(mc);
    }

    /// The design the `plan` plot shows.
    pub fn set_design(&mut self, d: Arc<crate::study::design::Design>) {
        self.app.set_design(d);
    }

    /// The study plotted.
    pub fn study(&self) -> &Study {
        &self.app.study
    }

    /// Draws one plot.
    pub fn render(&mut self, request: &PlotRequest) -> Result<image::RgbaImage, PlotError> {
        let (output, (w, h)) = self.run(request)?;
        let ppp = output.pixels_per_point;
        let primitives = self.egui.tessellate(output.shapes, ppp);
        if self.target.as_ref().is_none_or(|t| t.size() != (w, h)) {
            self.target = Some(OffscreenTarget::with_samples(
                &self.gpu,
                (w, h),
                PLOT_FORMAT,
                1,
            )?);
        }
        let Some(target) = self.target.as_ref() else {
            return Err(PlotError::Request("no target".into()));
        };
        let screen = eframe::egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: ppp,
        };
        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("plot"),
            });
        let buffers = self.renderer.update_buffers(
            &self.gpu.device,
            &self.gpu.queue,
            &mut encoder,
            &primitives,
            &screen,
        );
        let fill = self
            .egui
            .global_style()
            .visuals
            .panel_fill
            .to_normalized_gamma_f32();
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("plot"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: target.color_view(),
                        resolve_target: None,
                        depth_slice: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color {
                                r: f64::from(fill[0]),
                                g: f64::from(fill[1]),
                                b: f64::from(fill[2]),
                                a: 1.0,
                            }),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            self.renderer.render(&mut pass, &primitives, &screen);
        }
        target.copy_to_readback(&mut encoder);
        self.gpu
            .queue
            .submit(buffers.into_iter().chain(std::iter::once(encoder.finish())));
        Ok(target.read_rgba(&self.gpu)?)
    }

    /// Every text the plot draws, where, and the rectangle it is clipped to, with the image's
    /// size: the plot's own layout, for checks a person makes by eye (is every tick labelled,
    /// is a label cut off).
    pub fn texts(
        &mut self,
        request: &PlotRequest,
    ) -> Result<(Vec<DrawnText>, (u32, u32)), PlotError> {
        let (output, size) = self.run(request)?;
        let mut texts = Vec::new();
        for clipped in &output.shapes {
            collect_texts(&clipped.shape, clipped.clip_rect, &mut texts);
        }
        Ok((texts, size))
    }

    /// Lays the plot out and returns egui's output and the image's size: the size asked for,
    /// made taller where the tab's content (a table's last rows) would not fit in it.
    fn run(&mut self, request: &PlotRequest) -> Result<(egui::FullOutput, (u32, u32)), PlotError> {
        self.set_up(request)?;
        let (w, mut h) = request.size;
        let max = self.gpu.max_size();
        if !(64..=max.min(8192)).contains(&w) || !(64..=max.min(8192)).contains(&h) {
            return Err(PlotError::Request(format!(
                "size {w}×{h}: expected 64 to {} pixels a side",
                max.min(8192)
            )));
        }
        self.egui.set_theme(if request.dark {
            egui::Theme::Dark
        } else {
            egui::Theme::Light
        });
        let tab = request.kind.tab();
        let limit = max.min(8192);
        // The first pass lays out text and fills the font atlas; the second draws at the sizes
        // the first found (as a window's second frame would). A tab whose content runs past
        // the foot is laid out again on a taller image (again, where a plot that fills the
        // height took some of it: plots stop growing at their largest height).
        let mut output = None;
        for attempt in 0..4 {
            let input = egui::RawInput {
                screen_rect: Some(egui::Rect::from_min_size(
                    egui::Pos2::ZERO,
                    egui::vec2(w as f32, h as f32),
                )),
                ..Default::default()
            };
            let mut bottom = 0.0f32;
            for _ in 0..2 {
                let app = &mut self.app;
                let out = self.egui.run_ui(input.clone(), |ui| {
                    let frame = egui::Frame::central_panel(ui.style()).inner_margin(PLOT_MARGIN_PX);
                    egui::CentralPanel::default().frame(frame).show(ui, |ui| {
                        super::tabs::show_tab(app, ui, tab);
                        bottom = ui.min_rect().bottom();
                    });
                });
                for (id, deltas) in &out.textures_delta.set {
                    for delta in deltas {
                        self.renderer
                            .update_texture(&self.gpu.device, &self.gpu.queue, *id, delta);
                    }
                }
                for id in &out.textures_delta.free {
                    self.renderer.free_texture(id);
                }
                output = Some(out);
            }
            let needed = (bottom + PLOT_MARGIN_PX).ceil() as u32;
            if attempt < 3 && needed > h && needed <= limit {
                h = needed;
            } else {
                break;
            }
        }
        let output = output.ok_or_else(|| PlotError::Request("no pass was run".into()))?;
        Ok((output, (w, h)))
    }

    /// Puts the app in the state the request asks for.
    fn set_up(&mut self, request: &PlotRequest) -> Result<(), PlotError> {
        let app = &mut self.app;
        if request.kind == PlotKind::Plan && app.design.is_none() {
            return Err(PlotError::Request(
                "the plan plot needs a design (--design N)".into(),
            ));
        }
        if request.kind == PlotKind::MonteCarlo && app.montecarlo().is_none() {
            return Err(PlotError::Request(
                "the Monte Carlo plot needs runs (--runs N)".into(),
            ));
        }
        if request.kind == PlotKind::Measured && app.study.measured.is_none() {
            return Err(PlotError::Request(
                "the measured-fit plot needs a study of measured data (--traces DIR)".into(),
            ));
        }
        let test = match &request.test {
            Some(t) => t.clone(),
            None => app
                .study
                .plan
                .test_names()
                .into_iter()
                .next()
                .unwrap_or_default(),
        };
        if app.study.plan.resolve(&test).is_none() {
            return Err(PlotError::Request(format!(
                "unknown test `{test}`: the plan has {}",
                app.study.plan.test_names().join(", ")
            )));
        }
        app.view.test = test;
        app.view.scheme = request.scheme;
        app.view.iteration = request.iteration;
        app.tab = request.kind.tab();
        app.polar_schemes = request.kind == PlotKind::Schemes;
        app.polar_division_um = request.division_um;
        app.polar_one_scale = request.one_scale;
        Ok(())
    }
}
