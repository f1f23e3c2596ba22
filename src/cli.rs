//! Command line: `simulate`, `calibrate`, `evaluate`, `reproduce`, `inverse`, `forward`.
//! Human tables by default, `--json` for machines. Thin: the work is in the library.

mod capture;
mod design;
mod export;
mod history;
mod html;
mod kinematics;
mod montecarlo;
mod plot;
mod program;
mod report;
mod snapshot;
mod solver_args;
mod verify;
mod web;

use snapshot::SnapshotArgs;
use solver_args::SolverArgs;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use hexacal::calibration::{ErrorSources, Problem, identify};
use hexacal::evaluation::evaluate_scheme;
use hexacal::measurement::scenario::streams;
use hexacal::measurement::{
    SamplingOptions, Scenario, Scheme, TestPlan, simulate, write_trace_set,
};
use hexacal::model::{KinematicParams, Machine};
use hexacal::study::{Study, StudyOptions};

/// Kinematic calibration of hexapod machine tools by circular ball-bar tests.
#[derive(Parser)]
#[command(name = "hexacal", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate the ball-bar traces of one scheme's measurement and write them to a folder.
    Simulate(SimulateArgs),
    /// Identify the kinematic parameters from a folder of traces.
    Calibrate(CalibrateArgs),
    /// Run the Section IV evaluation (jig tests, flatness, parallelity) with a given model.
    Evaluate(EvaluateArgs),
    /// Run the whole Section IV experiment and print Table III beside the paper's values.
    Reproduce(ReproduceArgs),
    /// Inverse kinematics: strut lengths of a pose.
    Inverse(kinematics::InverseArgs),
    /// Forward kinematics: the pose of six strut lengths.
    Forward(kinematics::ForwardArgs),
    /// Write the part program of each test's ball-bar capture (RS-274, as LinuxCNC reads it).
    Program(program::ProgramArgs),
    /// Export identified parameters for the controller (LinuxCNC), as a machine file, JSON or CSV.
    Export(export::ExportArgs),
    /// Compare a measurement after the compensation with the one before, and with the model's prediction.
    Verify(verify::VerifyArgs),
    /// Import raw ball-bar captures (time series of whole programs) into a trace folder.
    Import(capture::ImportArgs),
    /// Render a study state to PNG (or every test × scheme, or an animated GIF) with no window.
    Snapshot(Box<SnapshotArgs>),
    /// Run the four schemes over many random truths: the distribution of every Table III figure.
    Montecarlo(Box<montecarlo::MonteCarloArgs>),
    /// Test plans: design one by observability.
    #[command(subcommand)]
    Plan(design::PlanCommand),
    /// Write the calibration report: one self-contained, printable HTML file.
    Report(Box<html::ReportArgs>),
    /// The machine history: records listed, two calibrations compared, parameters trended.
    History(history::HistoryArgs),
    /// Render one of the app's plots (or all of them) to PNG with no window.
    Plot(Box<plot::PlotArgs>),
    /// Open the interactive app (what `hexacal` with no command does).
    App(AppArgs),
    /// Open the app in demo mode: the study's story for a customer (uncalibrated, the
    /// conventional schemes, Proposed iteration by iteration), in captions with its figures.
    Demo(AppArgs),
}

#[derive(Args, Clone, Default)]
struct AppArgs {
    #[command(flatten)]
    files: StudyFiles,
    /// A measurement folder (traces or raw captures) to open: a study of measured data.
    #[arg(long, value_name = "DIR")]
    traces: Option<PathBuf>,
    /// Start in demo mode.
    #[arg(long)]
    demo: bool,
    /// Start with the camera turning slowly round the machine (a turntable).
    #[arg(long)]
    orbit: bool,
    /// Save a screenshot of the window to this PNG after --frames frames, then exit.
    #[arg(long, value_name = "FILE")]
    screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot.
    #[arg(long, default_value_t = 30)]
    frames: u32,
    #[command(flatten)]
    history: history::HistoryFile,
}

fn app(a: AppArgs) -> Result<()> {
    if let Some(shot) = &a.screenshot {
        hexacal::input::refuse_overwriting_inputs(shot, &a.files.given())?;
    }
    let inputs = a.files.inputs(&a.traces);
    // Bad files are reported here, before a window opens.
    let started = std::time::Instant::now();
    let study = hexacal::study::compute_study(&inputs)?;
    tracing::info!(ms = started.elapsed().as_secs_f64() * 1e3, "study computed");
    hexacal::app::run(
        study,
        hexacal::app::AppOptions {
            demo: a.demo,
            orbit: a.orbit,
            screenshot: a.screenshot,
            screenshot_after: a.frames,
            inputs,
            // These two are chosen by the window for its adapter.
            study_wait: None,
            software_rasteriser: false,
            still_after: None,
            history: a.history.history.clone(),
        },
    )
    .map_err(|e| anyhow::anyhow!("the window could not be opened: {e}"))
}

/// The machine, plan and scenario of a study (built-ins when not given).
#[derive(Args, Clone, Default)]
struct StudyFiles {
    /// Machine file (default: the built-in pm600-like machine).
    #[arg(long, value_name = "FILE")]
    machine: Option<PathBuf>,
    /// Test plan file (default: the built-in Table II plan).
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// Error scenario file (default: the built-in default scenario).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
}

/// The machine of a `--machine` option: the file, or the built-in machine.
pub(crate) fn machine_or_builtin(path: &Option<PathBuf>) -> Result<Machine> {
    Ok(match path {
        Some(p) => Machine::load(p)?,
        None => Machine::builtin(),
    })
}

/// The plan of a `--plan` option: the file, or the built-in plan.
pub(crate) fn plan_or_builtin(path: &Option<PathBuf>) -> Result<TestPlan> {
    Ok(match path {
        Some(p) => TestPlan::load(p)?,
        None => TestPlan::builtin(),
    })
}

impl StudyFiles {
    /// The files given, for outputs that must not replace them.
    fn given(&self) -> Vec<&Path> {
        [&self.machine, &self.plan, &self.scenario]
            .into_iter()
            .filter_map(|p| p.as_deref())
            .collect()
    }

    fn machine(&self) -> Result<Machine> {
        machine_or_builtin(&self.machine)
    }

    /// The study's inputs: these files and a measurement folder.
    fn inputs(&self, traces: &Option<PathBuf>) -> hexacal::study::StudyInputs {
        hexacal::study::StudyInputs {
            machine: self.machine.clone(),
            plan: self.plan.clone(),
            scenario: self.scenario.clone(),
            scenario_override: None,
            traces: traces.clone(),
        }
    }
    fn plan(&self) -> Result<TestPlan> {
        plan_or_builtin(&self.plan)
    }
    fn scenario(&self) -> Result<Scenario> {
        Ok(match &self.scenario {
            Some(p) => Scenario::load(p)?,
            None => Scenario::builtin(),
        })
    }
}

/// How densely to sample.
#[derive(Args, Clone)]
struct SamplingArgs {
    /// Samples per circle (default: the plan's, 360).
    #[arg(long, value_name = "N", conflicts_with = "raw")]
    samples: Option<usize>,
    /// Sample at the ball bar's native rate (about 56,500 samples per circle).
    #[arg(long)]
    raw: bool,
}

impl SamplingArgs {
    fn options(&self, plan: &TestPlan) -> Result<SamplingOptions> {
        let mut s = if self.raw {
            SamplingOptions::raw(plan)
        } else {
            SamplingOptions::standard(plan)
        };
        if let Some(n) = self.samples {
            let max = hexacal::measurement::plan::MAX_SAMPLES_PER_CIRCLE;
            if !(8..=max).contains(&n) {
                bail!("--samples: expected 8 to {max} samples per circle, found {n}");
            }
            s.samples_per_circle = n;
        }
        Ok(s)
    }
}

#[derive(Args)]
struct SimulateArgs {
    /// Measurement procedure: conv-a, conv-b or proposed.
    #[arg(long, default_value = "proposed")]
    scheme: Scheme,
    /// Folder to write the manifest and CSV files to (must not hold a trace set already).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    files: StudyFiles,
    #[command(flatten)]
    sampling: SamplingArgs,
    #[command(flatten)]
    raw: capture::RawCaptureArgs,
    /// The model the controller runs while measuring: a parameter file (`calibrate --save`) or
    /// a machine file of this machine (`export --format machine`); default: the design values.
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
    /// Print a JSON summary.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct CalibrateArgs {
    /// Trace folder (or its manifest.toml), or a folder of raw captures (captures.toml),
    /// imported on the way.
    traces: PathBuf,
    /// Machine file the traces were measured on (default: built-in). Its name must be the
    /// manifest's `machine`.
    #[arg(long, value_name = "FILE")]
    machine: Option<PathBuf>,
    /// Plan the traces follow: its name must be the manifest's `plan`, and every test one of
    /// its tests (default: the built-in plan when the manifest names it).
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// Scenario with the true errors, when the traces are simulated: adds truth and recovery.
    #[arg(long, value_name = "FILE")]
    truth: Option<PathBuf>,
    #[command(flatten)]
    solver: SolverArgs,
    /// Skip the leave-one-test-out validation (one identification per test).
    #[arg(long)]
    no_validation: bool,
    /// Save the identified parameters to this file (must not exist).
    #[arg(long, value_name = "FILE")]
    save: Option<PathBuf>,
    #[command(flatten)]
    record: history::RecordArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct EvaluateArgs {
    /// Parameter file from `calibrate --save` (default: the design values, i.e. Default).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    #[command(flatten)]
    files: StudyFiles,
    #[command(flatten)]
    sampling: SamplingArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ReproduceArgs {
    #[command(flatten)]
    files: StudyFiles,
    #[command(flatten)]
    sampling: SamplingArgs,
    #[command(flatten)]
    solver: SolverArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs the command line; errors are printed once, with their causes.
pub fn main() -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_env("HEXACAL_LOG")
        .unwrap_or_else(|_| "warn".into());
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => app(AppArgs::default()),
        Some(Command::App(a)) => app(a),
        Some(Command::Demo(a)) => app(AppArgs { demo: true, ..a }),
        Some(Command::Simulate(a)) => simulate_cmd(a),
        Some(Command::Calibrate(a)) => calibrate_cmd(a),
        Some(Command::Evaluate(a)) => evaluate_cmd(a),
        Some(Command::Reproduce(a)) => reproduce(a),
        Some(Command::Inverse(a)) => kinematics::inverse_cmd(a),
        Some(Command::Forward(a)) => kinematics::forward_cmd(a),
        Some(Command::Snapshot(a)) => snapshot::run(*a),
        Some(Command::Plot(a)) => plot::run(*a),
        Some(Command::Report(a)) => html::run(*a),
        Some(Command::History(a)) => history::run(a),
        Some(Command::Plan(c)) => design::run(c),
        Some(Command::Montecarlo(a)) => montecarlo::run(*a),
        Some(Command::Program(a)) => program::run(a),
        Some(Command::Import(a)) => capture::import(a),
        Some(Command::Export(a)) => export::run(a),
        Some(Command::Verify(a)) => verify::run(a),
    }
}

fn spinner(message: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_message(message.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(120));
    pb
}

fn simulate_cmd(a: SimulateArgs) -> Result<()> {
    if a.scheme == Scheme::Default {
        bail!("--scheme: default measures nothing; choose conv-a, conv-b or proposed");
    }
    if a.out
        .join(hexacal::measurement::traces::MANIFEST_NAME)
        .exists()
    {
        bail!(
            "{}: a trace set is already there; choose another --out folder",
            a.out.display()
        );
    }
    let machine = a.files.machine()?;
    let plan = a.files.plan()?;
    let scenario = a.files.scenario()?;
    let controller = match &a.controller {
        Some(p) => load_controller(p, &machine)?,
        None => KinematicParams::zero(),
    };
    if a.raw.raw_capture {
        return capture::simulate_raw(
            &machine,
            &plan,
            &scenario,
            a.scheme,
            &controller,
            &a.raw,
            &a.out,
        );
    }
    let sampling = a.sampling.options(&plan)?;
    let tests = plan.resolved_tests();
    let pb = spinner(&format!(
        "simulating {} samples",
        tests.len() * sampling.directions.len() * sampling.samples_per_circle
    ));
    let stream = streams::MEASURE + a.scheme.index() as u64;
    let set = simulate(
        &machine,
        &plan,
        &tests,
        &scenario,
        a.scheme,
        &controller,
        &sampling,
        stream,
    );
    pb.finish_and_clear();
    let set = set?;
    write_trace_set(&a.out, &set)?;
    report::simulated(&set, &a.out, a.json)
}

/// A controller model: a parameter file, or a machine file that is a model of `machine`.
fn load_controller(path: &Path, machine: &Machine) -> Result<KinematicParams> {
    let text = hexacal::input::read_text(path)?;
    if text.contains(hexacal::model::params::PARAMS_FORMAT) {
        return Ok(KinematicParams::load(path)?);
    }
    let model = Machine::load(path)?;
    machine.params_of(&model).with_context(|| {
        format!(
            "{}: machine \"{}\" is not a model of \"{}\" (another name, other platform joints or limits): --controller takes a parameter file or a machine file exported from this machine",
            path.display(),
            model.name,
            machine.name
        )
    })
}

fn calibrate_cmd(a: CalibrateArgs) -> Result<()> {
    if let Some(p) = &a.save
        && p.exists()
    {
        bail!("{}: file exists; choose another --save name", p.display());
    }
    let recorder = a.record.open()?;
    let machine = machine_or_builtin(&a.machine)?;
    let truth = a.truth.as_deref().map(Scenario::load).transpose()?;
    let plan = a.plan.as_deref().map(TestPlan::load).transpose()?;
    let set = capture::load_traces(&a.traces, &machine, a.machine.is_some(), plan.as_ref())?;
    let mut options = a.solver.options()?;
    options.sources = ErrorSources::for_traces(plan.as_ref(), &set.plan, &machine);
    let then = [", then leaving each test out", ""][usize::from(a.no_validation)];
    let pb = spinner(&format!(
        "identifying from {} samples{then}",
        set.sample_count()
    ));
    let result = Problem::new(&machine, &set).and_then(|p| {
        if a.no_validation {
            identify(&p, &machine, &options).map(|id| (id, None))
        } else {
            hexacal::calibration::identify_validated(&p, &machine, &options)
                .map(|(id, v)| (id, Some(v)))
        }
    });
    pb.finish_and_clear();
    let (id, validation) =
        result.with_context(|| format!("calibrating from {}", a.traces.display()))?;
    if !id.converged {
        // The figures are shown, but nothing unfinished is saved or passed on as a result.
        report::calibrated(
            set.scheme,
            &id,
            truth.as_ref().map(|s| &s.truth),
            None,
            a.json,
        )?;
        bail!(
            "calibrating from {}: the identification did not converge in {} iterations{}; try --lm, fewer free parameters (--free) or a higher --rank-threshold",
            a.traces.display(),
            id.iterations(),
            if a.save.is_some() {
                "; nothing was saved"
            } else {
                ""
            }
        );
    }
    if let Some(p) = &a.save {
        let provenance = hexacal::model::params::Provenance {
            source: format!("{} traces in {}", set.scheme.key(), a.traces.display()),
            machine: machine.name.clone(),
            created: hexacal::input::utc_date_today(),
            hexacal: env!("CARGO_PKG_VERSION").into(),
            inputs: hexacal::input::folder_inputs(&a.traces)?,
        };
        id.params.save(p, &provenance)?;
    }
    if let Some(recorder) = recorder {
        recorder.add(hexacal::history::calibration_record(
            &machine.name,
            &set.plan,
            set.scheme,
            &id,
            validation.as_ref().map(|v| v.rms_um),
            &a.traces,
        )?)?;
    }
    report::calibrated(
        set.scheme,
        &id,
        truth.as_ref().map(|s| &s.truth),
        validation.as_ref(),
        a.json,
    )
}

fn evaluate_cmd(a: EvaluateArgs) -> Result<()> {
    let machine = a.files.machine()?;
    let plan = a.files.plan()?;
    let scenario = a.files.scenario()?;
    let sampling = a.sampling.options(&plan)?;
    let model = match &a.params {
        Some(p) => KinematicParams::load(p)?,
        None => KinematicParams::zero(),
    };
    let label = if a.params.is_some() {
        Scheme::Proposed
    } else {
        Scheme::Default
    };
    let e = evaluate_scheme(
        &machine,
        &plan,
        &scenario,
        label,
        &model,
        &sampling,
        // The re-measurement drawn as `reproduce` draws it for the same scheme, so that the
        // same model gives the same figures in both.
        streams::EVALUATE + label.index() as u64,
        None,
    )?;
    report::evaluated(
        &e,
        a.params.as_deref().unwrap_or(Path::new("design values")),
        a.json,
    )
}

fn reproduce(a: ReproduceArgs) -> Result<()> {
    let machine = a.files.machine()?;
    let plan = a.files.plan()?;
    let scenario = a.files.scenario()?;
    let mut options = StudyOptions::standard(&plan);
    options.sampling = a.sampling.options(&plan)?;
    options.solver = a.solver.options()?;
    options.solver.record_traces = false;
    let pb = indicatif::ProgressBar::new(7);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let study = Study::run(machine, plan, scenario, &options, &|msg| {
        pb.inc(1);
        pb.set_message(msg.to_string());
    });
    pb.finish_and_clear();
    let study = study.context("running the study")?;
    report::reproduced(&study, a.json)
}

pub(crate) fn parse_numbers<const N: usize>(what: &str, s: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!(
            "{what}: expected {N} comma-separated numbers, found {}",
            parts.len()
        );
    }
    let mut out = [0.0; N];
    for (i, p) in parts.iter().enumerate() {
        let v: f64 = p
            .parse()
            .with_context(|| format!("{what}: value {} (`{p}`) is not a number", i + 1))?;
        if !v.is_finite() {
            bail!("{what}: value {} is not finite", i + 1);
        }
        out[i] = v;
    }
    Ok(out)
}
