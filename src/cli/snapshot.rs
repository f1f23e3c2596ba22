//! `hexacal snapshot`: argument parsing and progress around [`hexacal::snapshot`].

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexacal::measurement::Scheme;
use hexacal::measurement::plan::Direction;
use hexacal::render::AdapterChoice;
use hexacal::scene::{
    Camera, CameraPreset, IterationSel, Layers, MAGNIFICATION_RANGE, StrutColouring, ViewState,
    test_focus,
};
use hexacal::snapshot::{Animation, Snapshotter, all_file_name, write_gif};
use hexacal::study::{Study, StudyOptions};

use super::{StudyFiles, parse_numbers};

#[derive(Args)]
pub struct SnapshotArgs {
    #[command(flatten)]
    files: StudyFiles,
    /// Test to show (`a` … `o`).
    #[arg(long, default_value = "d")]
    test: String,
    /// Scheme: default, conv-a, conv-b or proposed.
    #[arg(long, default_value = "proposed")]
    scheme: String,
    /// Calibration iteration: a number (0 = before calibrating) or `last`.
    #[arg(long, default_value = "last")]
    iteration: String,
    /// Error magnification ×M (10 to 10,000).
    #[arg(long, default_value_t = hexacal::scene::DEFAULT_MAGNIFICATION)]
    magnification: f32,
    /// Camera preset: iso, top, front or jig (close on the test circle). Default: iso, and jig
    /// with --all (where each test's trajectory is read).
    #[arg(long)]
    camera: Option<String>,
    /// Explicit eye position `X,Y,Z`, mm (with --target; overrides --camera).
    #[arg(
        long,
        value_name = "X,Y,Z",
        allow_hyphen_values = true,
        requires = "target"
    )]
    eye: Option<String>,
    /// Explicit point looked at `X,Y,Z`, mm.
    #[arg(
        long,
        value_name = "X,Y,Z",
        allow_hyphen_values = true,
        requires = "eye"
    )]
    target: Option<String>,
    /// Image size `WIDTHxHEIGHT`, px.
    #[arg(long, default_value = "1280x800")]
    size: String,
    /// Where the machine is along the circle, degrees from +X.
    #[arg(long, default_value_t = 45.0, allow_hyphen_values = true)]
    angle: f32,
    /// Which trace: ccw or cw.
    #[arg(long, default_value = "ccw")]
    direction: String,
    /// Strut colouring: stroke (stroke use) or error (identified |ΔL|).
    #[arg(long, default_value = "stroke")]
    colour_by: String,
    /// Layers to hide, comma-separated: machine, jig, ballbar, circle, trajectory, predicted,
    /// arrow, triad, scale, labels.
    #[arg(long, value_name = "LAYERS", default_value = "")]
    hide: String,
    /// Layers to show that are off by default: measured, corrections, workspace.
    #[arg(long, value_name = "LAYERS", default_value = "")]
    show: String,
    /// Output file (PNG; GIF with --animate).
    #[arg(long, short, default_value = "snapshot.png")]
    out: PathBuf,
    /// Render every test × scheme into the folder given by --out.
    #[arg(long, conflicts_with = "animate")]
    all: bool,
    /// Write an animated GIF: `demo` (the customer demo's story, the polar plot beside the 3D
    /// view), `motion` (the circular test), `iterations` (the calibration) or
    /// `blind` (the machine moved along each blind direction of the scheme, then along the
    /// weakest one it sees, with the ball-bar reading beside it).
    #[arg(long, value_name = "KIND")]
    animate: Option<String>,
    /// Frames of a motion animation.
    #[arg(long, default_value_t = 36)]
    frames: usize,
    /// Draw a plan of N tests designed for the scheme on the jig (D-optimal).
    #[arg(long, value_name = "N")]
    design: Option<usize>,
    /// Use only a CPU (software) adapter, as the image tests do.
    #[arg(long)]
    cpu: bool,
}

pub(super) fn parse_size(s: &str) -> Result<(u32, u32)> {
    let Some((w, h)) = s.split_once(['x', 'X']) else {
        bail!("--size: expected WIDTHxHEIGHT such as 1280x800, found `{s}`");
    };
    let parse = |v: &str, what: &str| -> Result<u32> {
        v.trim()
            .parse::<u32>()
            .with_context(|| format!("--size: {what} `{v}` is not a whole number of pixels"))
    };
    let (w, h) = (parse(w, "width")?, parse(h, "height")?);
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        bail!("--size: {w}x{h} is outside 16–8192 pixels per side");
    }
    Ok((w, h))
}

/// An `--iteration`: a number or `last`.
pub(super) fn parse_iteration(s: &str) -> Result<IterationSel> {
    Ok(match s {
        "last" => IterationSel::Last,
        n => {
            IterationSel::Index(n.parse().with_context(|| {
                format!("--iteration: expected a number or `last`, found `{n}`")
            })?)
        }
    })
}

/// Refuses an `--iteration` beyond the scheme's last (which would silently show the last).
pub(super) fn check_iteration(
    study: &Study,
    scheme: Scheme,
    iteration: IterationSel,
) -> Result<()> {
    let IterationSel::Index(i) = iteration else {
        return Ok(());
    };
    let last = study
        .result(scheme)
        .and_then(|r| r.identification.as_ref())
        .map_or(0, |id| id.iterations());
    if i > last {
        bail!(
            "--iteration {i}: {} has iterations 0 to {last} (0 is before calibrating)",
            scheme.label()
        );
    }
    Ok(())
}

fn parse_layers(hide: &str, show: &str) -> Result<Layers> {
    let mut layers = Layers::default();
    for (list, on) in [(hide, false), (show, true)] {
        for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
            let slot = match name {
                "machine" => &mut layers.machine,
                "jig" => &mut layers.jig,
                "ballbar" => &mut layers.ballbar,
                "circle" => &mut layers.reference_circle,
                "trajectory" => &mut layers.trajectory,
                "predicted" => &mut layers.predicted,
                "measured" => &mut layers.measured,
                "arrow" => &mut layers.centre_arrow,
                "corrections" => &mut layers.base_corrections,
                "workspace" => &mut layers.workspace,
                "triad" => &mut layers.triad,
                "scale" => &mut layers.scale_bar,
                "labels" => &mut layers.labels,
                other => bail!(
                    "unknown layer `{other}`: expected machine, jig, ballbar, circle, trajectory, predicted, measured, arrow, corrections, workspace, triad, scale or labels"
                ),
            };
            *slot = on;
        }
    }
    Ok(layers)
}

fn parse_view(a: &SnapshotArgs) -> Result<ViewState> {
    let scheme: Scheme = a
        .scheme
        .parse()
        .map_err(|e| anyhow::anyhow!("--scheme: {e}"))?;
    let iteration = parse_iteration(&a.iteration)?;
    let (lo, hi) = MAGNIFICATION_RANGE;
    if !(lo..=hi).contains(&a.magnification) {
        bail!(
            "--magnification: expected {lo} to {hi}, found {}",
            a.magnification
        );
    }
    if !a.angle.is_finite() {
        bail!("--angle: not a finite number");
    }
    let direction = match a.direction.as_str() {
        "ccw" => Direction::Ccw,
        "cw" => Direction::Cw,
        d => bail!("--direction: expected ccw or cw, found `{d}`"),
    };
    let colouring = match a.colour_by.as_str() {
        "stroke" => StrutColouring::StrokeUse,
        "error" => StrutColouring::LengthError,
        c => bail!("--colour-by: expected stroke or error, found `{c}`"),
    };
    Ok(ViewState {
        test: a.test.clone(),
        scheme,
        iteration,
        magnification: a.magnification,
        direction,
        angle_deg: a.angle,
        colouring,
        layers: parse_layers(&a.hide, &a.show)?,
        blind: None,
        plan: None,
        caption: None,
    })
}

fn parse_camera(a: &SnapshotArgs, focus: glam::Vec3) -> Result<Camera> {
    match (&a.eye, &a.target) {
        (Some(eye), Some(target)) => {
            let e = parse_numbers::<3>("--eye", eye)?;
            let t = parse_numbers::<3>("--target", target)?;
            let to = |v: [f64; 3]| glam::Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
            if e == t {
                bail!("--eye and --target are the same point");
            }
            Ok(Camera::look_at(to(e), to(t)))
        }
        _ => {
            let name = a
                .camera
                .as_deref()
                .unwrap_or(if a.all { "jig" } else { "iso" });
            let preset = CameraPreset::parse(name).with_context(|| {
                format!("--camera: expected iso, top, front or jig, found `{name}`")
            })?;
            Ok(Camera::preset(preset, focus))
        }
    }
}

pub fn run(a: SnapshotArgs) -> Result<()> {
    // Everything the user typed is checked before any work or any file is touched.
    let view = parse_view(&a)?;
    let size = parse_size(&a.size)?;
    // The demo's story is the app's (its polar plot beside the 3D view), not one view's.
    let demo = a.animate.as_deref() == Some("demo");
    let animation = match a.animate.as_deref() {
        None => None,
        Some("motion") => Some(Animation::Motion),
        Some("iterations") | Some("demo") => Some(Animation::Iterations),
        Some("blind") => Some(Animation::Blind),
        Some(k) => bail!("--animate: expected motion, iterations, blind or demo, found `{k}`"),
    };
    if a.frames < 2 || a.frames > 720 {
        bail!("--frames: expected 2 to 720, found {}", a.frames);
    }
    hexacal::input::refuse_overwriting_inputs(&a.out, &a.files.given())?;
    let extension = a
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match (animation, extension.as_deref()) {
        (Some(_), Some("gif")) | (None, Some("png")) => {}
        _ if a.all => {}
        (Some(_), _) => bail!(
            "--out {}: an animation is written as GIF; name the file .gif",
            a.out.display()
        ),
        (None, _) => bail!(
            "--out {}: a snapshot is written as PNG; name the file .png (or add --animate for a GIF)",
            a.out.display()
        ),
    }
    let machine = a.files.machine()?;
    let plan = a.files.plan()?;
    let scenario = a.files.scenario()?;
    if plan.resolve(&view.test).is_none() {
        bail!(
            "--test: unknown test `{}`; the plan has {}",
            view.test,
            plan.test_names().join(", ")
        );
    }
    let camera = parse_camera(&a, test_focus(&plan, &view.test))?;
    let started = Instant::now();
    let options = StudyOptions::standard(&plan);
    let study =
        Study::run(machine, plan, scenario, &options, &|_| {}).context("running the study")?;
    check_iteration(&study, view.scheme, view.iteration)?;
    let mut view = view;
    if let Some(n) = a.design {
        let d = hexacal::study::design::design_for_study(
            &study,
            n,
            view.scheme,
            hexacal::study::design::Criterion::D,
        )
        .map_err(|e| anyhow::anyhow!("--design {n}: {e}"))?;
        view.plan = Some(std::sync::Arc::new(hexacal::scene::overlay_of(
            &d.plan,
            &d.candidates,
        )));
    }
    let adapter = if a.cpu {
        AdapterChoice::Cpu
    } else {
        AdapterChoice::Any
    };
    if demo {
        let frames = hexacal::app::demo_frames(std::sync::Arc::new(study), size, adapter)?;
        let (n, seconds) = (
            frames.len(),
            frames.iter().map(|(_, ms)| f64::from(*ms)).sum::<f64>() / 1e3,
        );
        hexacal::snapshot::write_gif_timed(frames, &a.out)?;
        println!(
            "{n} steps, {seconds:.1} s a loop → {} ({:.1} s)",
            a.out.display(),
            started.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let mut shots = Snapshotter::new(adapter)?;
    tracing::info!(adapter = %shots.context().describe(), "rendering");
    if a.all {
        let tests = study.plan.test_names();
        let total = tests.len() * Scheme::ALL.len();
        let pb = indicatif::ProgressBar::new(total as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        std::fs::create_dir_all(&a.out)
            .with_context(|| format!("{}: cannot create the folder", a.out.display()))?;
        for test in &tests {
            let camera = parse_camera(&a, test_focus(&study.plan, test))?;
            for scheme in Scheme::ALL {
                let mut v = view.clone();
                v.test = test.clone();
                v.scheme = scheme;
                let path = a.out.join(all_file_name(test, scheme));
                pb.set_message(path.display().to_string());
                shots.write_png(&study, &v, &camera, size, &path)?;
                pb.inc(1);
            }
        }
        pb.finish_and_clear();
        println!(
            "{total} snapshots in {} ({:.1} s, {})",
            a.out.display(),
            started.elapsed().as_secs_f64(),
            shots.context().describe()
        );
        return Ok(());
    }
    if let Some(kind) = animation {
        let frames = shots.animation_frames(&study, &view, &camera, size, kind, a.frames)?;
        let delay = match kind {
            Animation::Motion | Animation::Blind => 80,
            Animation::Iterations => 300,
        };
        let n = frames.len();
        write_gif(frames, delay, &a.out)?;
        println!("{n} frames → {}", a.out.display());
        return Ok(());
    }
    shots.write_png(&study, &view, &camera, size, &a.out)?;
    println!(
        "{} ({}x{}, {:.2} s, {})",
        a.out.display(),
        size.0,
        size.1,
        started.elapsed().as_secs_f64(),
        shots.context().describe()
    );
    Ok(())
}
