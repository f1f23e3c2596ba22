//! The interactive diagnostic app (eframe on its wgpu renderer): a study panel, the 3D
//! viewport drawn by [`crate::render`], and the plots; the study reruns off the UI thread when
//! the scenario is edited. The only module that uses egui.

mod command;
mod curves;
mod demo;
mod demo_frames;
mod derived;
mod design_job;
pub(crate) mod dialogs;
mod dropped;
mod focus;
mod frames;
mod job;
mod labels;
mod montecarlo_job;
mod navigation;
mod page;
mod panel;
pub mod plot_image;
mod report_export;
mod screenshot;
mod studies;
mod style;
mod tabs;
mod viewport;
mod worker;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

// The browser has no `std::time::Instant`; `web_time` is it on the desktop.
use web_time::Instant;

use crate::measurement::Scheme;
use crate::measurement::plan::Direction;
use crate::scene::{self, ViewState};
use crate::study::Study;

use crate::study::StudyInputs;
pub use command::Command;
pub use demo_frames::demo_frames;
use derived::Caches;
pub use plot_image::{DrawnText, PLOT_MARGIN_PX, PlotError, PlotKind, PlotPainter, PlotRequest};
pub use report_export::{ReportOptions, report_html, sources_of};
use studies::path_text;
pub use tabs::{TAB_ROWS, division_um, polar_label_px};
pub use viewport::OrbitCamera;

/// How the app is started.
#[derive(Clone, Debug, Default)]
pub struct AppOptions {
    /// Walk through the tests and iterations with a slow orbit.
    pub demo: bool,
    /// Turn the camera slowly round the machine (a turntable).
    pub orbit: bool,
    /// Save a screenshot of the window here after `screenshot_after` frames, then exit.
    pub screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot.
    pub screenshot_after: u32,
    /// Machine, plan and scenario files (built-ins where `None`).
    pub inputs: StudyInputs,
    /// How long a frame that asks for a new study waits for it, to show it at once (see
    /// `HexacalApp::show_asked_study_now`); `None`: it never waits. [`run`] sets it on a
    /// software rasteriser.
    pub study_wait: Option<Duration>,
    /// How long after a new study the 3D picture stays at the moving view's quality
    /// (`None`: [`STILL_AFTER`]).
    pub still_after: Option<Duration>,
    /// The window is drawn by a software rasteriser ([`run`] sets it for a CPU adapter):
    /// egui's shapes then go without their feathered edges, thin triangles that such a
    /// rasteriser sets up one by one (10 % of a frame; the widgets' edges are axis-aligned and
    /// look the same, the plot curves and 3D view are drawn by the renderer).
    pub software_rasteriser: bool,
    /// The machine history's file (`None`: the platform's data folder's).
    pub history: Option<PathBuf>,
}

/// The longest a frame waits for the study it asked for: the what-if target itself, so a
/// slower study (a large loaded plan) is shown when it is ready while the window goes on.
pub const STUDY_WAIT: Duration = Duration::from_millis(100);

/// How long after the last new study the 3D picture stays at the moving view's quality. The
/// full picture costs several cheap frames on a software rasteriser and cannot be cut short:
/// drawn straight after every study, it stood in front of the next edit's (typing a number
/// asks for a study per digit, a drag for one per frame).
pub const STILL_AFTER: Duration = Duration::from_millis(300);

/// What the plot area shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum PlotTab {
    /// Polar error plot of the selected test.
    Polar,
    /// RMS residual per iteration.
    Convergence,
    /// Identified parameters with error bars.
    Parameters,
    /// Singular values and blind directions.
    Singular,
    /// Table III.
    Table,
    /// A measured study's fit: residual per test and leave-one-test-out.
    Measured,
    /// Flatness and parallelity.
    Flatness,
    /// ISO 230-4 figures and the ranked diagnostics of the selected test.
    Iso,
    /// The workspace accuracy map.
    Workspace,
    /// The Monte Carlo of the schemes as box plots.
    MonteCarlo,
    /// The plan designer.
    Plan,
    /// The machine history: calibrations over time.
    History,
}

/// A test's name, circularity and centre deviation (µm) for the test list.
pub type TestSummary = (String, f64, f64);

/// The selected test's trajectories, one per direction.
pub type DirectionTraces = Vec<(Direction, scene::TraceView)>;

/// Settings remembered between runs.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Remembered {
    test: String,
    scheme: Scheme,
    magnification: f32,
    tab: PlotTab,
}

/// Playing iterations, moving round the circle, demo and turntable.
struct Playback {
    /// Whether the iterations play.
    playing: bool,
    /// Whether the machine moves round the circle.
    playing_motion: bool,
    /// When the iteration last stepped while playing.
    last_step: Instant,
    /// Whether the demo runs.
    demo: bool,
    /// When it started.
    demo_started: Instant,
    /// The story the demo plays (computed once every scheme is), and the step shown.
    demo_story: Option<Arc<Vec<crate::report::demo::DemoStep>>>,
    demo_step: Option<usize>,
    /// The user's view and camera from before the demo, given back when it stops.
    demo_saved: Option<(ViewState, OrbitCamera)>,
    /// The direction the machine is shown moving along (see `scene::BlindView`), and since when.
    blind: Option<(usize, Instant)>,
    /// Whether the camera turns slowly round the machine.
    turntable: bool,
}

/// The application.
pub struct HexacalApp {
    study: Arc<Study>,
    inputs: StudyInputs,
    view: ViewState,
    camera: OrbitCamera,
    viewport: viewport::Viewport,
    worker: worker::Worker,
    tab: PlotTab,
    /// Playing iterations, moving round the circle, demo and turntable.
    play: Playback,
    /// What the UI asked for in this pass, run at its end.
    commands: Vec<Command>,
    error: Option<String>,
    status: String,
    frames: u32,
    options: AppOptions,
    screenshot_requested: bool,
    snapshot_dir: PathBuf,
    /// Paths typed in the file fields.
    paths: [String; 4],
    /// The file dialog, while one is open.
    dialog: Option<dialogs::OpenDialog>,
    /// Frame times, for the status line and the logged figure.
    frame_times: frames::FrameTimes,
    /// A new study arrived: when it was asked for, and its computing time (ms), until the
    /// frame that shows it has been drawn.
    update_pending: Option<(Instant, f64)>,
    /// The study (its address) whose pending schemes could not be computed: not tried again.
    completion_failed: Option<usize>,
    /// Until when the 3D picture is drawn at the moving view's quality after a new study: it
    /// then reaches every view in one cheap frame, and is redrawn in full once the edits
    /// pause (see [`STILL_AFTER`]).
    preview_until: Option<Instant>,
    /// The scenario being edited in the what-if panel.
    scenario_edit: Option<crate::measurement::Scenario>,
    /// Whether the polar plot also shows the calibration trace and the model's prediction.
    polar_calibration: bool,
    /// Whether the polar plot keeps one scale for every iteration and scheme of the test.
    polar_one_scale: bool,
    /// The Monte Carlo shown in its tab, the one being computed, how many runs to ask for and
    /// which figure the box plots show (an index into `montecarlo::FIGURES`).
    montecarlo: Option<Arc<crate::study::montecarlo::MonteCarlo>>,
    montecarlo_job: Option<job::Job<crate::study::montecarlo::MonteCarlo>>,
    montecarlo_runs: usize,
    montecarlo_figure: usize,
    /// The plan designed in the Plan tab, how many tests to pick and by which index.
    design: Option<Arc<crate::study::design::Design>>,
    /// What the 3D view draws of it while the Plan designer tab is shown.
    design_overlay: Option<Arc<scene::PlanOverlay>>,
    design_tests: usize,
    design_criterion: crate::study::design::Criterion,
    /// The report being written, while it is.
    report_job: Option<job::Job<PathBuf>>,
    /// The certificate's fields and tolerances the report is written with, and their file.
    report_meta: Option<(PathBuf, crate::report::ReportMeta)>,
    /// Whether the tabs show their controls (not in a headless plot).
    interactive: bool,
    /// Whether the polar plot overlays the four schemes' jig tests (the paper's Fig. 6).
    polar_schemes: bool,
    /// The polar plot's µm per division, set by hand (automatic when `None`).
    polar_division_um: Option<f64>,
    /// What is derived from the study and kept until it or the view changes.
    cache: Caches,
    /// Whether the window has been given the keyboard focus, or need not be (see `focus`).
    focus_settled: bool,
    /// Files dropped on a page, once it has read them.
    incoming: dropped::Incoming,
    /// The History tab's records and choices.
    history: tabs::history::HistoryView,
    /// The graphics API the window is drawn with (a page's is chosen at start).
    drawn_with: String,
}

impl HexacalApp {
    /// Builds the app around an already computed study.
    pub fn new(cc: &eframe::CreationContext<'_>, study: Study, options: AppOptions) -> Self {
        let remembered = cc
            .storage
            .and_then(|s| eframe::get_value::<Remembered>(s, eframe::APP_KEY));
        Self::with_parts(
            &cc.egui_ctx,
            cc.wgpu_render_state.clone(),
            remembered,
            Arc::new(study),
            options,
        )
    }

    /// Builds the app on `egui_ctx`, its 3D view drawn on `render_state` (none: no 3D view, as
    /// for headless plots), starting from the `remembered` settings.
    fn with_parts(
        egui_ctx: &egui::Context,
        render_state: Option<eframe::egui_wgpu::RenderState>,
        remembered: Option<Remembered>,
        study: Arc<Study>,
        options: AppOptions,
    ) -> Self {
        style::install_fonts(egui_ctx);
        style::square_widgets(egui_ctx);
        if options.software_rasteriser {
            egui_ctx.tessellation_options_mut(|t| t.feathering = false);
        }
        // The app opens on the error the calibration removes: the uncalibrated machine (press
        // 4 for Proposed's result), not a flat circle at its scale.
        let mut view = ViewState {
            scheme: Scheme::Default,
            ..ViewState::default()
        };
        let mut tab = PlotTab::Polar;
        if let Some(r) = remembered {
            if study.plan.resolve(&r.test).is_some() {
                view.test = r.test;
            }
            view.scheme = r.scheme;
            view.magnification = r.magnification.clamp(
                crate::scene::MAGNIFICATION_RANGE.0,
                crate::scene::MAGNIFICATION_RANGE.1,
            );
            tab = r.tab;
        }
        let focus = viewport::focus_of(&study, &view.test);
        let turntable = options.orbit;
        let paths = [
            path_text(&options.inputs.machine),
            path_text(&options.inputs.plan),
            path_text(&options.inputs.scenario),
            path_text(&options.inputs.traces),
        ];
        Self {
            study,
            inputs: options.inputs.clone(),
            view,
            camera: OrbitCamera::framing(focus),
            drawn_with: page::drawn_with(render_state.as_ref()),
            viewport: viewport::Viewport::new(render_state),
            worker: worker::Worker::new(egui_ctx.clone()),
            tab,
            play: Playback {
                playing: false,
                playing_motion: false,
                last_step: Instant::now(),
                demo: options.demo,
                demo_started: Instant::now(),
                demo_story: None,
                demo_step: None,
                demo_saved: None,
                blind: None,
                turntable,
            },
            commands: Vec::new(),
            error: None,
            status: String::new(),
            frames: 0,
            options,
            screenshot_requested: false,
            snapshot_dir: PathBuf::from("."),
            paths,
            dialog: None,
            frame_times: frames::FrameTimes::new(),
            update_pending: None,
            completion_failed: None,
            preview_until: None,
            scenario_edit: None,
            // Off at start: at its scale the jig test under inspection would read as a circle.
            polar_calibration: false,
            polar_one_scale: true,
            report_job: None,
            report_meta: None,
            design: None,
            design_overlay: None,
            design_tests: 10,
            design_criterion: crate::study::design::Criterion::D,
            montecarlo: None,
            montecarlo_job: None,
            montecarlo_runs: 100,
            montecarlo_figure: 0,
            interactive: true,
            polar_schemes: false,
            polar_division_um: None,
            cache: Caches::default(),
            focus_settled: false,
            incoming: Default::default(),
            history: Default::default(),
        }
    }

    /// The study shown.
    pub fn study(&self) -> &Study {
        &self.study
    }

    /// The view state.
    pub fn view(&self) -> &ViewState {
        &self.view
    }

    /// The selected plot tab.
    pub fn tab(&self) -> PlotTab {
        self.tab
    }

    /// The orbiting camera of the 3D view.
    pub fn orbit_camera(&self) -> OrbitCamera {
        self.camera
    }

    /// The orbiting camera, to move it (as dragging does).
    pub fn orbit_camera_mut(&mut self) -> &mut OrbitCamera {
        &mut self.camera
    }

    /// Whether the demo runs, and the step of its story shown (once it has started).
    pub fn demo_state(&self) -> (bool, Option<usize>) {
        (self.play.demo, self.play.demo_step)
    }

    /// Whether the 3D picture shown was drawn in full (not at the moving view's reduced
    /// quality); `None` before the first.
    pub fn picture_in_full(&self) -> Option<bool> {
        self.viewport.shows_moving_quality().map(|m| !m)
    }

    /// The status line.
    pub fn status(&self) -> &str {
        &self.status
    }

    /// The error shown in the UI, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The machine history's file: the one given, else the platform's (none in a page).
    pub fn history_file(&self) -> Option<PathBuf> {
        #[cfg(not(target_arch = "wasm32"))]
        return self
            .options
            .history
            .clone()
            .or_else(crate::history::sqlite::default_path);
        #[cfg(target_arch = "wasm32")]
        return None;
    }

    /// Shows `message` as the UI's error (what went wrong before the app started).
    pub fn show_error(&mut self, message: String) {
        self.error = Some(message);
    }
}

impl eframe::App for HexacalApp {
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // A frame may run a second pass (see `show_asked_study_now`): what happens once per
        // frame happens in its first.
        let first_pass = ctx.current_pass_index() == 0;
        if first_pass {
            let now = Instant::now();
            self.frame_times.tick(now);
            self.frames += 1;
            // The frame before this one showed the new study: the edit reached every view.
            if let Some((asked, ms)) = self.update_pending.take() {
                let total = (now - asked).as_secs_f64() * 1e3;
                self.status = match &self.study.measured {
                    Some(m) => format!(
                        "{} opened in {ms:.0} ms; its views shown {total:.0} ms after it was asked for",
                        m.source
                    ),
                    None => format!(
                        "study recomputed in {ms:.0} ms; views updated {total:.0} ms after the edit"
                    ),
                };
                tracing::info!(target: "hexacal", "{}", self.status);
            }
            // In a page, its title names the study drawn (the first frame is the one before).
            #[cfg(target_arch = "wasm32")]
            if self.frames >= 2 {
                page::set_title(&page::title(&self.study));
            }
            // The first frames set up the device, fonts and shaders: not the app's frame time.
            if self.frames == 5 {
                self.frame_times.clear();
            }
            // The window is mapped within the first frames; after that it is left alone.
            if !self.focus_settled && self.frames <= 60 {
                self.focus_settled = focus::take_if_unmanaged(frame);
            }
        }
        let generation = self.worker.generation();
        self.take_worker_result(&ctx);
        self.take_report_result();
        self.take_montecarlo_result();
        self.handle_dropped_files(&ctx);
        // A key that stops the demo does only that.
        let demo = self.play.demo;
        self.demo_stops_on_input(&ctx);
        if !demo {
            self.keyboard(&ctx);
        }
        if first_pass {
            self.animate(&ctx);
        }
        if self.play.demo {
            self.demo_layout(ui);
            self.show_dialog(&ctx);
            self.apply_commands();
            self.complete_for_view(&ctx);
            self.complete_pending();
            self.screenshot_flow(&ctx);
            return;
        }
        panel::top_bar(self, ui);
        // No separator lines either: the 3D picture's edge divides the window.
        egui::Panel::left("study")
            .frame(style::panel_frame(ui.style()))
            .show_separator_line(false)
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| panel::study_panel(self, ui));
        // An edit in that panel (the what-if fields) is waited for here: the rest of this
        // pass would be thrown away for the one laid out with the study, so it is not laid
        // out at all (the plots and the 3D picture of the study being replaced).
        let replaced = self.show_asked_study_now(&ctx, generation);
        if !replaced {
            let width = tabs::plot_panel_width(ctx.content_rect().width());
            egui::Panel::right("plots")
                .frame(style::panel_frame(ui.style()))
                .show_separator_line(false)
                .resizable(false)
                .exact_size(width)
                .show(ui, |ui| tabs::plot_panel(self, ui));
            // No fill under the 3D picture, which covers it (a software rasteriser pays per
            // layer).
            egui::CentralPanel::default()
                .frame(egui::Frame::NONE.inner_margin(4.0))
                .show(ui, |ui| viewport::show(self, ui));
        }
        self.show_dialog(&ctx);
        self.apply_commands();
        if !replaced {
            self.show_asked_study_now(&ctx, generation);
        }
        self.complete_for_view(&ctx);
        // After this pass's edits (a study asked for comes first).
        self.complete_pending();
        self.screenshot_flow(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        // During the demo the user's own view is the one kept aside, not the story's.
        let view = self.play.demo_saved.as_ref().map_or(&self.view, |(v, _)| v);
        eframe::set_value(
            storage,
            eframe::APP_KEY,
            &Remembered {
                test: view.test.clone(),
                scheme: view.scheme,
                magnification: view.magnification,
                tab: self.tab,
            },
        );
    }
}

/// Opens the window on `study` and runs until it is closed (a desktop window: a page starts
/// eframe's web runner instead).
#[cfg(not(target_arch = "wasm32"))]
pub fn run(study: Study, mut options: AppOptions) -> eframe::Result {
    if yield_drawing_to_studies() {
        options.software_rasteriser = true;
        if options.study_wait.is_none() {
            options.study_wait = Some(STUDY_WAIT);
        }
    }
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("hexacal — hexapod calibration by circular tests")
            .with_inner_size([1280.0, 800.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        persist_window: options.screenshot.is_none(),
        ..Default::default()
    };
    eframe::run_native(
        "hexacal",
        native,
        Box::new(move |cc| Ok(Box::new(HexacalApp::new(cc, study, options)))),
    )
}

/// On a software rasteriser a frame is CPU work: each one drawn while a what-if study computes
/// (the edit's own input frames) takes cores from the study the user waits for. So there the
/// window's thread, and the rasteriser's threads it goes on to create, run under the idle
/// policy (`SCHED_IDLE`, Linux): a frame then waits for the study (tens of milliseconds)
/// instead of slowing it, and the scheduler places a woken study thread on a core that only
/// draws (a lowered nice value alone left both study threads sharing one core while the other
/// drew). When nothing is computed frames run as before; with a GPU nothing changes. The
/// study's thread pool is started first, under the normal policy. Returns whether the adapter
/// is a CPU one.
#[cfg(not(target_arch = "wasm32"))]
fn yield_drawing_to_studies() -> bool {
    let cpu = crate::render::RenderContext::default_adapter_is_cpu();
    #[cfg(target_os = "linux")]
    if cpu {
        let _ = rayon::current_num_threads();
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: two system calls on this thread only; `param` outlives the call.
        unsafe {
            let tid = libc::syscall(libc::SYS_gettid) as libc::pid_t;
            libc::sched_setscheduler(tid, libc::SCHED_IDLE, &param);
        }
    }
    cpu
}

/// Directions of the selected test, for the polar plot.
pub(crate) const DIRECTIONS: [Direction; 2] = [Direction::Ccw, Direction::Cw];

/// The scene of the current state (for tests and snapshots of the viewport).
pub fn current_scene(app: &HexacalApp) -> Result<scene::Scene, scene::SceneError> {
    scene::build(&app.study, &app.view)
}

/// Builds an app for tests and embedding, from a creation context.
pub fn app_for(cc: &eframe::CreationContext<'_>, study: Study) -> HexacalApp {
    HexacalApp::new(cc, study, AppOptions::default())
}
