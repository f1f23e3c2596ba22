//! `hexacal plan design`: pick the tests worth the machine time ([`hexacal::study::design`]).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use hexacal::measurement::Scheme;
use hexacal::model::params::{PARAM_COUNT, param_name};
use hexacal::study::design::{Criterion, design, design_toml};

#[derive(Subcommand)]
pub enum PlanCommand {
    /// Design a plan of N tests by observability, from every reachable bore × Z level × A, B.
    Design(DesignArgs),
}

#[derive(Args)]
pub struct DesignArgs {
    /// Tests to pick.
    #[arg(long, default_value_t = 10)]
    tests: usize,
    /// The scheme the plan is for: conv-a, conv-b or proposed.
    #[arg(long, default_value = "proposed")]
    scheme: String,
    /// The index maximised: d (log det), e (smallest singular value) or cond (inverse
    /// condition number).
    #[arg(long, default_value = "d")]
    criterion: String,
    /// Machine file (default: built-in).
    #[arg(long, value_name = "FILE")]
    machine: Option<PathBuf>,
    /// The plan whose jig, Z levels and evaluation are kept, and whose tests are compared
    /// (default: the built-in Table II plan).
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// Where to write the designed plan (TOML).
    #[arg(long, short)]
    out: PathBuf,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(c: PlanCommand) -> Result<()> {
    let PlanCommand::Design(a) = c;
    let scheme: Scheme = a
        .scheme
        .parse()
        .map_err(|e| anyhow::anyhow!("--scheme: {e}"))?;
    let criterion = Criterion::parse(&a.criterion).with_context(|| {
        format!(
            "--criterion: expected d, e or cond, found `{}`",
            a.criterion
        )
    })?;
    if a.out
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("toml"))
    {
        bail!(
            "--out {}: a plan is TOML; name the file .toml",
            a.out.display()
        );
    }
    let given: Vec<&std::path::Path> = [&a.machine, &a.plan]
        .into_iter()
        .filter_map(|p| p.as_deref())
        .collect();
    hexacal::input::refuse_overwriting_inputs(&a.out, &given)?;
    if a.out.exists() {
        bail!(
            "--out {}: the file exists; not overwritten",
            a.out.display()
        );
    }
    let machine = super::machine_or_builtin(&a.machine)?;
    let plan = super::plan_or_builtin(&a.plan)?;
    let d = design(&machine, &plan, a.tests, scheme, criterion)
        .map_err(|e| anyhow::anyhow!("--tests {} --scheme {}: {e}", a.tests, a.scheme))?;
    let text = design_toml(&d).map_err(|e| anyhow::anyhow!("{}: {e}", a.out.display()))?;
    std::fs::write(&a.out, text).with_context(|| format!("{}: cannot write", a.out.display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&d)?);
        return Ok(());
    }
    println!(
        "{} tests for {} from {} candidates, written to {}",
        d.chosen.len(),
        scheme.label(),
        d.candidates.len(),
        a.out.display()
    );
    for t in &d.plan.tests {
        println!(
            "  {:<4} bore {}, Z level {}, A {:+.0}°, B {:+.0}°",
            t.name, t.bore, t.z_level, t.a_deg, t.b_deg
        );
    }
    println!(
        "rank {} (the starting plan's {} tests: {}); index {:.4} (theirs {:.4})",
        d.rank,
        plan.tests.len(),
        d.reference_rank,
        d.criterion_final,
        d.criterion_reference
    );
    println!(
        "index by number of tests (greedy): {}",
        d.criterion_by_tests
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "predicted σ per µm of reading noise (the noise's part only; the set-up errors add theirs, see calibrate's uncertainty budget), µm: designed | starting plan"
    );
    let mut worse = 0;
    for i in 0..PARAM_COUNT {
        let (s, r) = (d.sigma_um[i], d.reference_sigma_um[i]);
        if s > r * (1.0 + 1e-9) {
            worse += 1;
        }
        println!("  {:<6} {:>8.3} | {:>8.3}", param_name(i), s, r);
    }
    println!("{worse} of {PARAM_COUNT} parameters have a larger σ than with the starting plan");
    Ok(())
}
