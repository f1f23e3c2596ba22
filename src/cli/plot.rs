//! `hexacal plot`: the app's plots rendered headless to PNG ([`hexacal::app::PlotPainter`]).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexacal::app::{PlotKind, PlotPainter, PlotRequest};
use hexacal::measurement::Scheme;
use hexacal::render::AdapterChoice;
use hexacal::study::compute_study;

use super::StudyFiles;
use super::snapshot::{parse_iteration, parse_size};

#[derive(Args)]
pub struct PlotArgs {
    /// The plot: polar, schemes (Fig. 6, the four schemes overlaid), convergence, parameters,
    /// singular, table3, flatness, iso (ISO 230-4 and diagnostics), measured, workspace,
    /// montecarlo (with --runs) or plan (with --design).
    #[arg(required_unless_present = "all")]
    kind: Option<String>,
    #[command(flatten)]
    files: StudyFiles,
    /// A measurement folder (traces or raw captures): plot a study of measured data.
    #[arg(long, value_name = "DIR")]
    traces: Option<PathBuf>,
    /// Test to show (`a` … `o`; the plan's first when not given).
    #[arg(long)]
    test: Option<String>,
    /// Scheme: default, conv-a, conv-b or proposed.
    #[arg(long, default_value = "proposed")]
    scheme: String,
    /// Calibration iteration: a number (0 = before calibrating) or `last`.
    #[arg(long, default_value = "last")]
    iteration: String,
    /// Image size `WIDTHxHEIGHT`, px.
    #[arg(long, default_value = "900x700")]
    size: String,
    /// The polar plot's µm per division (automatic when not given).
    #[arg(long, value_name = "UM", allow_hyphen_values = true)]
    division: Option<f64>,
    /// Scale the polar plot to what it shows (by default it keeps the test's one scale for
    /// every iteration and scheme: its uncalibrated jig test's).
    #[arg(long)]
    own_scale: bool,
    /// The app's dark theme (light by default, which prints better).
    #[arg(long)]
    dark: bool,
    /// Output PNG (a folder with --all).
    #[arg(long, short, default_value = "plot.png")]
    out: PathBuf,
    /// Every plot into the folder --out: the study's plots once, a test's plots per test.
    #[arg(long)]
    all: bool,
    /// Monte Carlo runs for the `montecarlo` plot (random truths from the scenario's σ).
    #[arg(long, value_name = "N")]
    runs: Option<usize>,
    /// Tests to design for the `plan` plot (D-optimal, for --scheme).
    #[arg(long, value_name = "N")]
    design: Option<usize>,
    /// Use only a CPU (software) adapter.
    #[arg(long)]
    cpu: bool,
}

fn kind_of(name: &str) -> Result<PlotKind> {
    PlotKind::parse(name).with_context(|| {
        let names: Vec<&str> = PlotKind::ALL.iter().map(|(_, n)| *n).collect();
        format!("unknown plot `{name}`: expected {}", names.join(", "))
    })
}

pub fn run(a: PlotArgs) -> Result<()> {
    // Everything the user typed is checked before any work or any file is touched.
    let kind = a.kind.as_deref().map(kind_of).transpose()?;
    if a.all && kind.is_some() {
        bail!("--all draws every plot: give no plot name with it");
    }
    let scheme: Scheme = a
        .scheme
        .parse()
        .map_err(|e| anyhow::anyhow!("--scheme: {e}"))?;
    let iteration = parse_iteration(&a.iteration)?;
    let size = parse_size(&a.size)?;
    if let Some(d) = a.division
        && !(d.is_finite() && d > 0.0 && d <= 10_000.0)
    {
        bail!("--division: expected µm per division above 0 and up to 10000, found {d}");
    }
    let mut given = a.files.given();
    if let Some(t) = &a.traces {
        given.push(t);
    }
    hexacal::input::refuse_overwriting_inputs(&a.out, &given)?;
    if !a.all
        && a.out
            .extension()
            .is_none_or(|e| !e.eq_ignore_ascii_case("png"))
    {
        bail!(
            "--out {}: a plot is written as PNG; name the file .png",
            a.out.display()
        );
    }
    let inputs = a.files.inputs(&a.traces);
    let started = Instant::now();
    let study = Arc::new(compute_study(&inputs)?);
    if let Some(t) = &a.test
        && study.plan.resolve(t).is_none()
    {
        bail!(
            "--test: unknown test `{t}`; the plan has {}",
            study.plan.test_names().join(", ")
        );
    }
    super::snapshot::check_iteration(&study, scheme, iteration)?;
    if kind == Some(PlotKind::MonteCarlo) && a.runs.is_none() {
        bail!("plot montecarlo: give the number of runs with --runs N");
    }
    let montecarlo = match a.runs {
        Some(n) => Some(Arc::new(
            hexacal::study::montecarlo::monte_carlo_of_study(&study, n, 1)
                .map_err(|e| anyhow::anyhow!("--runs {n}: {e}"))?,
        )),
        None => None,
    };
    let mut painter = PlotPainter::new(
        study.clone(),
        if a.cpu {
            AdapterChoice::Cpu
        } else {
            AdapterChoice::Any
        },
    )?;
    if let Some(mc) = &montecarlo {
        painter.set_montecarlo(mc.clone());
    }
    if kind == Some(PlotKind::Plan) && a.design.is_none() {
        bail!("plot plan: give the number of tests to design with --design N");
    }
    let designed = a.design.is_some();
    if let Some(n) = a.design {
        painter.set_design(Arc::new(
            hexacal::study::design::design_for_study(
                &study,
                n,
                scheme,
                hexacal::study::design::Criterion::D,
            )
            .map_err(|e| anyhow::anyhow!("--design {n}: {e}"))?,
        ));
    }
    let request = |kind, test: Option<String>| PlotRequest {
        kind,
        test,
        scheme,
        iteration,
        size,
        dark: a.dark,
        division_um: a.division,
        one_scale: !a.own_scale,
    };
    if let Some(kind) = kind {
        let image = painter.render(&request(kind, a.test.clone()))?;
        hexacal::snapshot::write_png(&image, &a.out)?;
        // A table taller than the size asked for is drawn whole: the image says its own size.
        println!(
            "{} ({}x{}, {:.2} s, {})",
            a.out.display(),
            image.width(),
            image.height(),
            started.elapsed().as_secs_f64(),
            painter.context().describe()
        );
        return Ok(());
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create the folder", a.out.display()))?;
    let tests = match &a.test {
        Some(t) => vec![t.clone()],
        None => study.plan.test_names(),
    };
    let mut jobs: Vec<(PlotKind, Option<String>, String)> = Vec::new();
    for (kind, name) in PlotKind::ALL {
        if (kind == PlotKind::Measured && study.measured.is_none())
            || (kind == PlotKind::MonteCarlo && montecarlo.is_none())
            || (kind == PlotKind::Plan && !designed)
        {
            continue;
        }
        if kind.per_test() {
            for t in &tests {
                jobs.push((kind, Some(t.clone()), format!("{name}-{t}.png")));
            }
        } else {
            jobs.push((kind, None, format!("{name}.png")));
        }
    }
    let pb = indicatif::ProgressBar::new(jobs.len() as u64);
    for (kind, test, file) in &jobs {
        let image = painter.render(&request(*kind, test.clone()))?;
        hexacal::snapshot::write_png(&image, &a.out.join(file))?;
        pb.inc(1);
    }
    pb.finish_and_clear();
    println!(
        "{} plots in {} ({:.1} s, {})",
        jobs.len(),
        a.out.display(),
        started.elapsed().as_secs_f64(),
        painter.context().describe()
    );
    Ok(())
}
