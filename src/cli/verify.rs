//! `hexacal verify`: a measurement after the compensation against the one before it, and
//! against what the identified model predicted for it.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexacal::calibration::residual::residual_traces;
use hexacal::calibration::{Problem, SolverOptions, identify};
use hexacal::measurement::{Scheme, TestPlan};
use hexacal::model::KinematicParams;
use hexacal::report::{Figures, VerifyReport, fmt_1, verify};

/// `hexacal verify`.
#[derive(Args)]
pub struct VerifyArgs {
    /// The measurement before the compensation (trace or capture folder).
    #[arg(long, value_name = "DIR")]
    pub before: PathBuf,
    /// The measurement after it, with the controller on the identified model.
    #[arg(long, value_name = "DIR")]
    pub after: PathBuf,
    /// The identified parameters that were sent to the controller (default: identified again
    /// from the before-measurement).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Machine file (default: built-in).
    #[arg(long, value_name = "FILE")]
    pub machine: Option<PathBuf>,
    /// Plan file (default: the built-in plan).
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    #[command(flatten)]
    pub record: super::history::RecordArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: VerifyArgs) -> Result<()> {
    let recorder = a.record.open()?;
    let machine = super::machine_or_builtin(&a.machine)?;
    let plan_given = a.plan.as_deref().map(TestPlan::load).transpose()?;
    let plan = plan_given.clone().unwrap_or_else(TestPlan::builtin);
    let load = |p: &PathBuf| {
        super::capture::load_traces(p, &machine, a.machine.is_some(), plan_given.as_ref())
    };
    let before = load(&a.before)?;
    let after = load(&a.after)?;
    if before.radius_mm != after.radius_mm {
        bail!(
            "{} and {}: measured at radii {} and {} mm; verify compares the same circles",
            a.before.display(),
            a.after.display(),
            before.radius_mm,
            after.radius_mm
        );
    }
    let params = match &a.params {
        Some(p) => KinematicParams::load(p)?,
        None => {
            let problem = Problem::new(&machine, &before)?;
            identify(&problem, &machine, &SolverOptions::default())
                .with_context(|| format!("identifying from {}", a.before.display()))?
                .params
        }
    };
    // The model's prediction of the after-measurement holds for jig measurements, where
    // before and after are the same tests.
    let predicted = (before.scheme == Scheme::Proposed)
        .then(|| residual_traces(&machine, &before, &params))
        .transpose()?;
    let report = verify(&plan, &before, &after, predicted.as_ref());
    if report.rows.is_empty() {
        bail!(
            "{} and {} share no test of plan {}",
            a.before.display(),
            a.after.display(),
            plan.name
        );
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", text(&report));
    }
    if let Some(recorder) = recorder {
        let mut record = hexacal::history::measurement_record(
            hexacal::history::Kind::Verification,
            &machine.name,
            &after.plan,
            after.scheme,
            &[&a.before, &a.after],
            hexacal::history::verification_figures(&report),
        )?;
        // The compensation the controller ran is the parameter file sent to it.
        record.compensation_sha256 = a
            .params
            .as_deref()
            .map(hexacal::input::sha256_hex)
            .transpose()?;
        recorder.add(record)?;
    }
    Ok(())
}

/// Whether the after-measurement is the prediction within the noise, in a sentence.
fn noise_line(r: &VerifyReport) -> String {
    match r.within_noise {
        (_, 0) => "within the noise: not judged (no prediction, or the plan states no holder repeatability)".into(),
        (n, m) if n == m => format!(
            "within the noise: every one of the {m} tests' centres is where the model predicted, inside the 95 % of the set-up's own scatter (the fixed balls seated again, the moving ball mounted again, as the plan states them)"
        ),
        (n, m) => format!(
            "within the noise: {n} of {m} tests' centres; the others are further from the prediction than the set-up explains: an error the model does not hold, or a set-up worse than the plan states"
        ),
    }
}

fn text(r: &VerifyReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Before → after the compensation, µm (centre deviation with the work offset zeroed at {}; predicted: what the identified model left unexplained before)",
        r.reference.as_deref().unwrap_or("—")
    );
    let _ = writeln!(
        out,
        "{:<5} {:>27} {:>27} {:>20}",
        "test", "circularity b → a (pred)", "centre dev. b → a (pred)", "mean radial b → a"
    );
    let pred = |p: &Option<Figures>, f: fn(&Figures) -> f64| {
        p.as_ref().map_or("—".into(), |p| fmt_1(f(p)))
    };
    for row in &r.rows {
        let _ = writeln!(
            out,
            "{:<5} {:>8} → {:>6} ({:>6}) {:>8} → {:>6} ({:>6}) {:>8} → {:>7}",
            row.test,
            fmt_1(row.before.circularity_um),
            fmt_1(row.after.circularity_um),
            pred(&row.predicted, |f| f.circularity_um),
            fmt_1(row.before.center_deviation_um),
            fmt_1(row.after.center_deviation_um),
            pred(&row.predicted, |f| f.center_deviation_um),
            fmt_1(row.before.mean_radial_um),
            fmt_1(row.after.mean_radial_um),
        );
    }
    let (cb, ca, cp) = r.mean_center_deviation_um;
    let (gb, ga, gp) = r.mean_circularity_um;
    let _ = writeln!(
        out,
        "mean centre deviation {} → {} µm (predicted {}); mean circularity {} → {} µm (predicted {})",
        fmt_1(cb),
        fmt_1(ca),
        cp.map_or("—".into(), fmt_1),
        fmt_1(gb),
        fmt_1(ga),
        gp.map_or("—".into(), fmt_1)
    );
    if cb.is_finite() && ca.is_finite() && ca > 0.0 {
        let _ = writeln!(out, "centre deviation reduced {:.1}×", cb / ca);
    }
    let _ = writeln!(out, "{}", noise_line(r));
    for row in r.rows.iter().filter(|row| row.within_noise == Some(false)) {
        let _ = writeln!(
            out,
            "  test {}: its centre is {} µm from the prediction, beyond the noise (σ {} µm per axis)",
            row.test,
            row.gap_um.map_or("—".into(), fmt_1),
            row.noise_sigma_um.map_or("—".into(), fmt_1)
        );
    }
    out
}
