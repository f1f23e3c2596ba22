//! The HTML report of a study: the app's plots and the renderer's 3D views rendered headless on
//! one device, handed to [`crate::report::document`] with the study's JSON and the
//! compensation. What `hexacal report` and the app's *Export report…* run.

use std::sync::Arc;

use super::plot_image::{PlotError, PlotKind, PlotPainter, PlotRequest};
use crate::evaluation::IterationSel;
use crate::export::{ExportInput, Format};
use crate::input::InputFile;
use crate::measurement::Scheme;
use crate::model::params::Provenance;
use crate::render::{AdapterChoice, RenderContext, encode_png_compact};
use crate::report::{ReportImage, ReportInputs, TestImages, VerifyReport};
use crate::scene::{Camera, CameraPreset, ViewState, test_focus};
use crate::snapshot::Snapshotter;
use crate::study::Study;

/// What the report is made from besides the study.
#[derive(Clone, Debug, Default)]
pub struct ReportOptions {
    /// The scheme the report follows (the measured one, else Proposed, when `None`).
    pub scheme: Option<Scheme>,
    /// The command line or action that asked for it.
    pub command: String,
    /// The files the study was made from: (role, file with its SHA-256).
    pub sources: Vec<(String, InputFile)>,
    /// The measurement after the compensation against the one before.
    pub after: Option<VerifyReport>,
    /// A Monte Carlo of the schemes to add.
    pub montecarlo: Option<Arc<crate::study::montecarlo::MonteCarlo>>,
    /// A designed plan to add.
    pub design: Option<Arc<crate::study::design::Design>>,
    /// Which adapter renders.
    pub adapter: AdapterChoice,
    /// The certificate's fields and tolerances.
    pub meta: Option<crate::report::ReportMeta>,
    /// The study's input files, carried in the report's JSON so that the page opens it.
    pub bundle: Option<crate::study::bundle::Bundle>,
    /// The machine's records in its history (oldest first) and the history's file.
    pub history: Option<(Vec<crate::history::Record>, String)>,
}

/// Plot sizes, pixels: two polar plots side by side on an A4 page, the others a page wide.
const HALF: (u32, u32) = (560, 500);
const WIDE: (u32, u32) = (900, 620);
const VIEW: (u32, u32) = (960, 600);

/// The report of `study` as one HTML document.
pub fn report_html(study: Arc<Study>, options: &ReportOptions) -> Result<String, PlotError> {
    let gpu = RenderContext::headless(options.adapter)?;
    let mut painter = PlotPainter::on(gpu.clone(), study.clone());
    if let Some(mc) = &options.montecarlo {
        painter.set_montecarlo(mc.clone());
    }
    if let Some(d) = &options.design {
        painter.set_design(d.clone());
    }
    let scheme = crate::report::report_scheme(&study, options.scheme);
    let request = |kind, test: Option<String>, size, one_scale| PlotRequest {
        kind,
        test,
        scheme,
        iteration: IterationSel::Last,
        size,
        dark: false,
        division_um: None,
        one_scale,
    };
    let mut plot = |kind, test: Option<&str>, size, one_scale, caption: String| {
        let image = painter.render(&request(kind, test.map(str::to_string), size, one_scale))?;
        encoded(&image, caption)
    };
    let mut tests = Vec::new();
    for test in study.plan.test_names() {
        tests.push(TestImages {
            schemes: plot(
                PlotKind::Schemes,
                Some(&test),
                HALF,
                true,
                format!("Test {test}: the four schemes' jig tests (CCW) at one scale"),
            )?,
            polar: plot(
                PlotKind::Polar,
                Some(&test),
                HALF,
                false,
                format!(
                    "Test {test}: {} at its last iteration, CCW and CW, scaled to what it shows",
                    scheme.label()
                ),
            )?,
            test,
        });
    }
    let identified = study
        .result(scheme)
        .is_some_and(|r| r.identification.is_some());
    let convergence = plot(
        PlotKind::Convergence,
        None,
        HALF,
        true,
        "RMS residual per iteration, every scheme".into(),
    )?;
    let parameters = identified
        .then(|| {
            plot(
                PlotKind::Parameters,
                None,
                WIDE,
                true,
                format!("{}'s identified parameters ± 1σ", scheme.label()),
            )
        })
        .transpose()?;
    let singular = identified
        .then(|| {
            plot(
                PlotKind::Singular,
                None,
                HALF,
                true,
                format!(
                    "{}'s singular values against the rank threshold",
                    scheme.label()
                ),
            )
        })
        .transpose()?;
    let flatness = plot(
        PlotKind::Flatness,
        None,
        WIDE,
        true,
        "Fig. 7: flatness (a) and parallelity (b), every scheme".into(),
    )?;
    let workspace = plot(
        PlotKind::Workspace,
        None,
        WIDE,
        true,
        format!("{}'s workspace accuracy map", scheme.label()),
    )?;
    let montecarlo = options
        .montecarlo
        .as_ref()
        .map(|mc| {
            plot(
                PlotKind::MonteCarlo,
                None,
                WIDE,
                true,
                format!("Mean centre deviation over {} random truths", mc.runs.len()),
            )
        })
        .transpose()?;
    let design = options
        .design
        .as_ref()
        .map(|d| {
            plot(
                PlotKind::Plan,
                None,
                WIDE,
                true,
                format!("{} tests designed for {}", d.chosen.len(), d.scheme.label()),
            )
        })
        .transpose()?;
    let views = views(gpu, &study, scheme)?;
    let inputs = ReportInputs {
        sources: options.sources.clone(),
        command: options.command.clone(),
        date: crate::input::utc_date_today(),
        scheme: Some(scheme),
        tests,
        views,
        convergence: Some(convergence),
        parameters,
        singular,
        flatness: Some(flatness),
        workspace: Some(workspace),
        montecarlo: options.montecarlo.clone().zip(montecarlo),
        design: options.design.clone().zip(design),
        after: options.after.clone(),
        compensation: compensation(&study, scheme, options),
        meta: options.meta.clone(),
        history: options.history.clone(),
        json: report_json(&study, options),
    };
    Ok(crate::report::document(&study, &inputs))
}

/// The study's JSON, with the input files that remake it where they are given.
fn report_json(study: &Study, options: &ReportOptions) -> String {
    let mut json = crate::report::json::study_json(study);
    if let (Some(b), Some(map)) = (&options.bundle, json.as_object_mut()) {
        map.insert("study_bundle".into(), b.embedded_json());
    }
    serde_json::to_string(&json).unwrap_or_else(|_| "{}".into())
}

fn encoded(image: &image::RgbaImage, caption: String) -> Result<ReportImage, PlotError> {
    let png = encode_png_compact(image).map_err(|e| PlotError::Request(format!("PNG: {e}")))?;
    Ok(ReportImage {
        png,
        size: image.dimensions(),
        caption,
    })
}

/// The machine with the first test's trajectory before calibrating and with the report's
/// scheme, close on the jig.
fn views(gpu: RenderContext, study: &Study, scheme: Scheme) -> Result<Vec<ReportImage>, PlotError> {
    let Some(test) = study.plan.test_names().into_iter().next() else {
        return Ok(Vec::new());
    };
    let mut shots = Snapshotter::on(gpu);
    let camera = Camera::preset(CameraPreset::Jig, test_focus(&study.plan, &test));
    let mut out = Vec::new();
    for (s, words) in [
        (Scheme::Default, "before calibrating".to_string()),
        (scheme, format!("with {}'s model", scheme.label())),
    ] {
        let view = ViewState {
            test: test.clone(),
            scheme: s,
            iteration: IterationSel::Last,
            ..ViewState::default()
        };
        let image = shots
            .render(study, &view, &camera, VIEW)
            .map_err(|e| PlotError::Request(e.to_string()))?;
        out.push(encoded(
            &image,
            format!(
                "Test {test} on the jig {words}: the error trajectory magnified ×{}",
                view.magnification
            ),
        )?);
    }
    Ok(out)
}

/// The report scheme's model as LinuxCNC's genhexkins takes it.
fn compensation(
    study: &Study,
    scheme: Scheme,
    options: &ReportOptions,
) -> Option<(String, String)> {
    let params = study.result(scheme)?.identification.as_ref()?.params;
    let provenance = Provenance {
        source: format!("{} identification in this report", scheme.label()),
        machine: study.machine.name.clone(),
        created: crate::input::utc_date_today(),
        hexacal: env!("CARGO_PKG_VERSION").into(),
        inputs: options.sources.iter().map(|(_, f)| f.clone()).collect(),
    };
    let input = ExportInput {
        machine: &study.machine,
        params: &params,
        provenance: &provenance,
        tool_length_mm: study.machine.workspace.reference_tool_mm,
    };
    let text = crate::export::export(&input, Format::LinuxCnc).ok()?;
    Some((
        format!(
            "{}'s identified model for LinuxCNC (genhexkins; `hexacal export --format linuxcnc` \
             writes the same from the saved parameters).",
            scheme.label()
        ),
        text,
    ))
}

/// The files a study was made from, each with its SHA-256 (a measurement folder by its files).
pub fn sources_of(
    inputs: &crate::study::StudyInputs,
) -> Result<Vec<(String, InputFile)>, crate::input::InputError> {
    let mut out = Vec::new();
    for (role, path) in [
        ("machine", &inputs.machine),
        ("plan", &inputs.plan),
        ("scenario", &inputs.scenario),
    ] {
        if let Some(p) = path {
            out.push((
                role.to_string(),
                InputFile {
                    file: p.display().to_string(),
                    sha256: crate::input::sha256_hex(p)?,
                },
            ));
        }
    }
    if let Some(dir) = &inputs.traces {
        for f in crate::input::folder_inputs(dir)? {
            out.push(("measurement".to_string(), f));
        }
    }
    Ok(out)
}

impl super::HexacalApp {
    /// Writes the report of the study shown to `path` off the UI thread (it renders some forty
    /// images); the status line says when it is done. An existing file is not overwritten.
    pub(super) fn export_report(&mut self, path: std::path::PathBuf) {
        if path.exists() {
            self.error = Some(format!("{}: file exists; not overwritten", path.display()));
            return;
        }
        if path
            .extension()
            .is_none_or(|e| !e.eq_ignore_ascii_case("html"))
        {
            self.error = Some(format!(
                "{}: the report is HTML; name the file .html",
                path.display()
            ));
            return;
        }
        let study = self.study.clone();
        let inputs = self.inputs.clone();
        let scheme = (self.view.scheme != Scheme::Default).then_some(self.view.scheme);
        let meta = self.report_meta.as_ref().map(|(_, m)| m.clone());
        let job = super::job::Job::spawn(self.worker.context(), move || {
            // A report is of every scheme: those the window had not computed yet, now.
            let study = match study.is_complete() {
                true => Ok(study),
                false => study
                    .complete(&|_| {}, &|| false)
                    .map_err(|e| e.to_string())
                    .and_then(|s| s.map(Arc::new).ok_or_else(|| "cancelled".to_string())),
            };
            study
                .and_then(|study| Ok((study, sources_of(&inputs).map_err(|e| e.to_string())?)))
                .and_then(|(study, sources)| {
                    let bundle =
                        crate::study::bundle::Bundle::of(&inputs).map_err(|e| e.to_string())?;
                    let options = ReportOptions {
                        scheme,
                        command: "hexacal app: Export report".into(),
                        sources,
                        after: None,
                        montecarlo: None,
                        design: None,
                        adapter: AdapterChoice::Any,
                        meta,
                        bundle: Some(bundle),
                        history: None,
                    };
                    report_html(study, &options).map_err(|e| e.to_string())
                })
                .and_then(|html| {
                    std::fs::write(&path, html)
                        .map(|()| path.clone())
                        .map_err(|e| format!("{}: {e}", path.display()))
                })
        });
        self.status = "writing the report…".into();
        self.report_job = Some(job);
    }

    /// Reads the certificate's fields and tolerances the next report is written with; a bad
    /// file keeps the ones before and says why.
    pub(super) fn load_report_meta(&mut self, path: &std::path::Path) {
        match crate::report::ReportMeta::load(path) {
            Ok(meta) => {
                self.status = format!("certificate from {}", path.display());
                self.report_meta = Some((path.to_path_buf(), meta));
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Takes the written report's outcome, once there is one.
    pub(super) fn take_report_result(&mut self) {
        let Some(outcome) = self.report_job.as_ref().and_then(super::job::Job::poll) else {
            return;
        };
        self.report_job = None;
        match outcome {
            Ok(path) => self.status = format!("report written to {}", path.display()),
            Err(e) => self.error = Some(format!("report: {e}")),
        }
    }
}
