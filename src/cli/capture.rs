//! Raw captures on the command line: `simulate --raw-capture` writes a capture folder,
//! `import` turns one into a trace folder, and `calibrate` reads either kind of folder.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use serde_json::json;

use hexacal::measurement::capture::import::CaptureFindings;
use hexacal::measurement::capture::sim::{CaptureOptions, simulate_captures};
use hexacal::measurement::capture::{CaptureToWrite, write_capture_set};
use hexacal::measurement::{Scenario, Scheme, TestPlan, TraceSet, write_trace_set};
use hexacal::model::{KinematicParams, Machine};

/// What a simulated capture gets wrong, as a real one does.
#[derive(Args, Clone)]
pub struct RawCaptureArgs {
    /// Write raw captures (a time series per test, as the ball bar records the whole program)
    /// instead of angle-indexed traces.
    #[arg(long)]
    pub raw_capture: bool,
    /// Largest feed error of a capture, per cent (each capture's is drawn within ±this).
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "PCT",
        requires = "raw_capture"
    )]
    pub feed_error_pct: f64,
    /// Longest start delay, s (capture start to cycle start).
    #[arg(
        long,
        default_value_t = 3.0,
        value_name = "S",
        requires = "raw_capture"
    )]
    pub start_delay_s: f64,
    /// A burst of this many dropped samples in each capture's first circle.
    #[arg(long, default_value_t = 0, value_name = "N", requires = "raw_capture")]
    pub drop_burst: usize,
}

/// Writes simulated raw captures of every test of `plan` to `out`.
pub fn simulate_raw(
    machine: &Machine,
    plan: &TestPlan,
    scenario: &Scenario,
    scheme: Scheme,
    controller: &KinematicParams,
    args: &RawCaptureArgs,
    out: &Path,
) -> Result<()> {
    if !(args.feed_error_pct.is_finite() && (0.0..=5.0).contains(&args.feed_error_pct)) {
        bail!(
            "--feed-error-pct: expected 0 to 5, found {}",
            args.feed_error_pct
        );
    }
    if !(args.start_delay_s.is_finite() && (0.0..=60.0).contains(&args.start_delay_s)) {
        bail!(
            "--start-delay-s: expected 0 to 60 s, found {}",
            args.start_delay_s
        );
    }
    if args.drop_burst > 1000 {
        bail!(
            "--drop-burst: expected at most 1000 dropped samples (a second at 1 kHz), found {}",
            args.drop_burst
        );
    }
    let options = CaptureOptions {
        feed_error_pct: args.feed_error_pct,
        max_start_delay_s: args.start_delay_s,
        dropped_burst: args.drop_burst,
        ..Default::default()
    };
    let tests = plan.resolved_tests();
    let captures = simulate_captures(
        machine, plan, &tests, scenario, scheme, controller, &options,
    )?;
    let to_write: Vec<CaptureToWrite<'_>> = captures
        .iter()
        .map(|c| CaptureToWrite {
            test: &c.test,
            fixed_ball_mm: (scheme == Scheme::Proposed).then_some(c.fixed_ball_mm),
            samples: &c.samples,
        })
        .collect();
    write_capture_set(
        out,
        scheme,
        &machine.name,
        &plan.name,
        plan.ballbar_sample_rate_hz,
        controller,
        &to_write,
    )?;
    let samples: usize = captures.iter().map(|c| c.samples.len()).sum();
    println!(
        "{}: wrote {} raw captures ({samples} samples at {} Hz) to {}",
        scheme.label(),
        captures.len(),
        plan.ballbar_sample_rate_hz,
        out.display()
    );
    for c in &captures {
        println!("  {:<4} feed {:+.3} %", c.test, c.feed_error_pct);
    }
    Ok(())
}

/// `hexacal import`.
#[derive(Args)]
pub struct ImportArgs {
    /// Capture folder (with its captures.toml).
    pub captures: PathBuf,
    /// Plan the captures were run with: its [capture] timing is the importer's (default: the
    /// built-in plan).
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    /// Machine file the captures were measured on (default: built-in).
    #[arg(long, value_name = "FILE")]
    pub machine: Option<PathBuf>,
    /// Trace folder to write (must not hold traces already).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub record: super::history::RecordArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Prints what the import found, to stderr (the command's own output stays on stdout).
pub fn report_findings(findings: &[CaptureFindings]) {
    for f in findings {
        let kept: Vec<String> = f
            .samples
            .iter()
            .map(|(d, n)| format!("{} {n}", d.as_str()))
            .collect();
        let law = &f.motion.law;
        let jerk = if law.jerk_mm_s3.is_finite() {
            format!("jerk {:.0} mm/s³", law.jerk_mm_s3)
        } else {
            "no jerk limit".into()
        };
        eprintln!(
            "{:<4} feed-in at {:.3} s (step {:.1} µm), feed {:+.3} %, motion: acceleration {:.0} mm/s², {jerk}, ramps {:.2} ms (fit {:.2} µm RMS), samples {}{}",
            f.test,
            f.feed_in_s,
            f.step_um,
            f.feed_error_pct,
            law.acceleration_mm_s2,
            f.motion.ramp_ms,
            f.motion.rms_um,
            kept.join(", "),
            if f.dropped > 0 {
                format!(", {} dropped", f.dropped)
            } else {
                String::new()
            }
        );
        for w in &f.warnings {
            eprintln!("     warning: {w}");
        }
    }
}

pub fn import(a: ImportArgs) -> Result<()> {
    let recorder = a.record.open()?;
    let machine = super::machine_or_builtin(&a.machine)?;
    let plan = a.plan.as_deref().map(TestPlan::load).transpose()?;
    let (set, findings) = hexacal::measurement::folder::read_measurement(
        &a.captures,
        &machine,
        a.machine.is_some(),
        plan.as_ref(),
    )?;
    let Some(findings) = findings else {
        bail!(
            "{}: not a folder of raw captures (no captures.toml); a trace folder is read by calibrate as it is",
            a.captures.display()
        );
    };
    write_trace_set(&a.out, &set)?;
    if let Some(recorder) = recorder {
        recorder.add(hexacal::history::measurement_record(
            hexacal::history::Kind::Import,
            &machine.name,
            &set.plan,
            set.scheme,
            &[&a.captures],
            vec![
                ("traces".into(), set.traces.len() as f64),
                ("samples".into(), set.sample_count() as f64),
            ],
        )?)?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "captures": findings,
                "traces": set.traces.len(),
                "samples": set.sample_count(),
                "out": a.out.display().to_string(),
            }))?
        );
    } else {
        report_findings(&findings);
        println!(
            "imported {} captures into {} traces ({} samples) in {}",
            findings.len(),
            set.traces.len(),
            set.sample_count(),
            a.out.display()
        );
    }
    Ok(())
}

/// The traces of `path`: a trace folder, checked against the machine and plan, or a capture
/// folder, imported (what the import found goes to stderr).
pub fn load_traces(
    path: &Path,
    machine: &Machine,
    machine_given: bool,
    plan: Option<&TestPlan>,
) -> Result<TraceSet> {
    let (set, findings) =
        hexacal::measurement::folder::read_measurement(path, machine, machine_given, plan)?;
    if let Some(f) = findings {
        report_findings(&f);
    }
    Ok(set)
}
