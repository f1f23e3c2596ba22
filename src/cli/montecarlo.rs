//! `hexacal montecarlo`: the schemes over many random truths ([`hexacal::study::montecarlo`]).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexacal::calibration::Weighting;
use hexacal::study::montecarlo::{FIGURES, MonteCarlo, MonteCarloError, monte_carlo_weighted};

use super::StudyFiles;

#[derive(Args)]
pub struct MonteCarloArgs {
    #[command(flatten)]
    files: StudyFiles,
    /// Random truths to run (each through all four schemes).
    #[arg(long, default_value_t = 100)]
    runs: usize,
    /// Base seed (run k uses seed + k).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON (every run and every distribution).
    #[arg(long)]
    json: bool,
    /// Also write every run's figures as CSV, a row per run and scheme.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// How the identifications weigh the samples: `generalised` (by the uncertainty budget)
    /// or `ordinary`; the same draws either way, to compare the two.
    #[arg(long, default_value = "generalised", value_parser = ["generalised", "ordinary"])]
    weighting: String,
}

pub fn run(a: MonteCarloArgs) -> Result<()> {
    if let Some(csv) = &a.csv {
        if csv
            .extension()
            .is_none_or(|e| !e.eq_ignore_ascii_case("csv"))
        {
            bail!("--csv {}: name the file .csv", csv.display());
        }
        hexacal::input::refuse_overwriting_inputs(csv, &a.files.given())?;
        if csv.exists() {
            bail!("--csv {}: the file exists; not overwritten", csv.display());
        }
    }
    let machine = a.files.machine()?;
    let plan = a.files.plan()?;
    let scenario = a.files.scenario()?;
    let started = Instant::now();
    let pb = indicatif::ProgressBar::new(a.runs as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} runs, {eta} left")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let weighting = if a.weighting == "ordinary" {
        Weighting::Ordinary
    } else {
        Weighting::Generalised
    };
    let mc = monte_carlo_weighted(
        &machine,
        &plan,
        &scenario,
        a.runs,
        a.seed,
        weighting,
        &|done| {
            pb.set_position(done as u64);
        },
    );
    pb.finish_and_clear();
    let mc = mc.map_err(|e| match e {
        MonteCarloError::Runs(_) => anyhow::anyhow!("--runs: {e}"),
        e => anyhow::anyhow!(e),
    })?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some(csv) = &a.csv {
        std::fs::write(csv, csv_text(&mc))
            .with_context(|| format!("{}: cannot write", csv.display()))?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&mc)?);
        return Ok(());
    }
    println!(
        "hexacal montecarlo — {} runs from seed {} (σ ΔL {} µm, ΔQ {} µm, ΔP {} µm), {:.1} s",
        mc.runs.len(),
        mc.seed,
        mc.sigma_um[0],
        mc.sigma_um[1],
        mc.sigma_um[2],
        seconds
    );
    println!(
        "{:<46} {:>10} {:>10} {:>10}",
        "figure", "median", "5 %", "95 %"
    );
    for d in &mc.distributions {
        println!(
            "{:<46} {:>10.3} {:>10.3} {:>10.3}",
            d.figure, d.median, d.p5, d.p95
        );
    }
    println!(
        "\nthe stated σ against the truth (the parameters' observable combinations; the tool tip at the plan's test centres, work offset zeroed per tool; honest σ: 95 % covered, χ²/dof 1)"
    );
    println!(
        "{:<11} {:<10} {:>6} {:>5} {:>22} {:>14} {:>14}",
        "of", "scheme", "runs", "dof", "95 % intervals holding", "mean χ²/dof", "median χ²"
    );
    let rows = mc
        .coverage
        .iter()
        .map(|c| ("parameters", c))
        .chain(mc.tip_coverage.iter().map(|c| ("tool tip", c)));
    for (what, c) in rows {
        println!(
            "{:<11} {:<10} {:>6} {:>5} {:>21.1} % {:>14.2} {:>14.1}",
            what,
            c.scheme.label(),
            c.runs,
            c.dof,
            c.covered_95 * 100.0,
            c.mean_chi2_per_dof,
            c.median_chi2
        );
    }
    Ok(())
}

fn csv_text(mc: &MonteCarlo) -> String {
    let mut t = String::from("run,seed,scheme");
    for (name, _) in FIGURES {
        t.push(',');
        t.push_str(name);
    }
    t.push('\n');
    for (k, r) in mc.runs.iter().enumerate() {
        for f in &r.schemes {
            t.push_str(&format!("{k},{},{}", r.seed, f.scheme.key()));
            for (_, get) in FIGURES {
                t.push_str(&format!(",{}", get(f)));
            }
            t.push('\n');
        }
    }
    t
}
