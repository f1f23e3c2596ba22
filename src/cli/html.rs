//! `hexacal report`: the study's calibration report as one self-contained HTML file
//! ([`hexacal::app::report_html`]).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexacal::app::{ReportOptions, report_html, sources_of};
use hexacal::input::folder_inputs;
use hexacal::measurement::Scheme;
use hexacal::render::AdapterChoice;
use hexacal::study::compute_study;

use super::StudyFiles;

#[derive(Args)]
pub struct ReportArgs {
    #[command(flatten)]
    files: StudyFiles,
    /// A measurement folder (traces or raw captures): report on measured data.
    #[arg(long, value_name = "DIR")]
    traces: Option<PathBuf>,
    /// The measurement after the compensation (with --traces, the one before it): the report
    /// adds the before/after comparison and its verdict.
    #[arg(long, value_name = "DIR", requires = "traces")]
    after: Option<PathBuf>,
    /// The scheme the report follows (default: the measured one, else proposed).
    #[arg(long)]
    scheme: Option<String>,
    /// Output file (.html).
    #[arg(long, short, default_value = "report.html")]
    out: PathBuf,
    /// Add a Monte Carlo of N random truths (box plots and their table).
    #[arg(long, value_name = "N")]
    montecarlo: Option<usize>,
    /// Add a plan of N tests designed for the report's scheme (D-optimal).
    #[arg(long, value_name = "N")]
    design: Option<usize>,
    /// The certificate: customer, machine serial, operator, ball bar, dates, temperature and
    /// the tolerances judged PASS or FAIL (TOML: `[certificate]` and `[tolerance]`).
    #[arg(long, value_name = "FILE")]
    meta: Option<PathBuf>,
    /// Write a folder instead: the web app (`web/build.sh`'s site), the study's input files
    /// and the report as `report.html`; served, the page opens on this study.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    web: Option<PathBuf>,
    /// The built web app to copy with --web (default: `target/web` beside the executable's
    /// folder, else under the current folder).
    #[arg(long, value_name = "DIR", requires = "web")]
    site: Option<PathBuf>,
    /// Add the machine's history from this file (its calibrations over time and the last
    /// two compared); without it, the platform's history file where there is one.
    #[arg(long, value_name = "FILE")]
    history: Option<PathBuf>,
    /// Use only a CPU (software) adapter.
    #[arg(long)]
    cpu: bool,
}

pub fn run(a: ReportArgs) -> Result<()> {
    let scheme: Option<Scheme> = a
        .scheme
        .as_deref()
        .map(|s| s.parse().map_err(|e| anyhow::anyhow!("--scheme: {e}")))
        .transpose()?;
    if scheme == Some(Scheme::Default) {
        bail!("--scheme default identifies nothing: choose conv-a, conv-b or proposed");
    }
    let mut given = a.files.given();
    given.extend(a.traces.as_deref());
    given.extend(a.after.as_deref());
    given.extend(a.meta.as_deref());
    // With --web the folder is checked (new or empty, a site to copy) before any work.
    let site = match &a.web {
        Some(dir) => Some(super::web::check_target(dir, a.site.as_deref())?),
        None => None,
    };
    let out = match &a.web {
        Some(dir) => dir.join("report.html"),
        None => a.out.clone(),
    };
    hexacal::input::refuse_overwriting_inputs(&out, &given)?;
    if out
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("html"))
    {
        bail!(
            "--out {}: the report is HTML; name the file .html",
            out.display()
        );
    }
    // Read before the study: a bad file is refused at once.
    let meta = a
        .meta
        .as_deref()
        .map(hexacal::report::ReportMeta::load)
        .transpose()?;
    let started = Instant::now();
    let inputs = a.files.inputs(&a.traces);
    let study = Arc::new(compute_study(&inputs)?);
    let mut sources = sources_of(&inputs)?;
    if let Some(d) = &a.after {
        for f in folder_inputs(d)? {
            sources.push(("after".into(), f));
        }
    }
    let after = match (&a.after, &study.measured) {
        (Some(dir), Some(m)) => {
            let before = study
                .result(m.scheme)
                .and_then(|r| r.traces.as_ref())
                .context("the measured study has no traces")?;
            let after = super::capture::load_traces(
                dir,
                &study.machine,
                a.files.machine.is_some(),
                a.files.plan.is_some().then_some(&study.plan),
            )?;
            if after.radius_mm != before.radius_mm {
                bail!(
                    "{}: measured at radius {} mm, the measurement before at {} mm; the report compares the same circles",
                    dir.display(),
                    after.radius_mm,
                    before.radius_mm
                );
            }
            Some(hexacal::report::verify(
                &study.plan,
                before,
                &after,
                Some(&m.residual),
            ))
        }
        _ => None,
    };
    let command = std::env::args()
        .map(|s| {
            if s.contains(char::is_whitespace) {
                format!("'{s}'")
            } else {
                s
            }
        })
        .collect::<Vec<_>>()
        .join(" ");
    let montecarlo = match a.montecarlo {
        Some(n) => Some(Arc::new(
            hexacal::study::montecarlo::monte_carlo_of_study(&study, n, 1)
                .map_err(|e| anyhow::anyhow!("--montecarlo {n}: {e}"))?,
        )),
        None => None,
    };
    let design = match a.design {
        Some(n) => Some(Arc::new(
            hexacal::study::design::design_for_study(
                &study,
                n,
                hexacal::report::report_scheme(&study, scheme),
                hexacal::study::design::Criterion::D,
            )
            .map_err(|e| anyhow::anyhow!("--design {n}: {e}"))?,
        )),
        None => None,
    };
    let options = ReportOptions {
        scheme,
        command,
        sources,
        after,
        montecarlo,
        design,
        adapter: if a.cpu {
            AdapterChoice::Cpu
        } else {
            AdapterChoice::Any
        },
        meta,
        bundle: Some(hexacal::study::bundle::Bundle::of(&inputs)?),
        history: super::history::machine_records(a.history.as_deref(), &study.machine.name)?,
    };
    let html = report_html(study, &options)?;
    if let (Some(dir), Some(site), Some(bundle)) = (&a.web, &site, &options.bundle) {
        super::web::write_site(dir, site, bundle)?;
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    std::fs::write(&out, &html).with_context(|| format!("{}: cannot write", out.display()))?;
    if let Some(dir) = &a.web {
        println!(
            "{}: the web app on this study; serve it with: python3 -m http.server -d {}",
            dir.display(),
            dir.display()
        );
    }
    println!(
        "{} ({:.1} MB, {:.1} s)",
        out.display(),
        html.len() as f64 / 1e6,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
