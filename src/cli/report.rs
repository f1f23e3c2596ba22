//! Human tables and JSON documents printed by the commands.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use serde_json::{Value, json};

use hexacal::calibration::{Identification, Validation};
use hexacal::evaluation::SchemeEvaluation;
use hexacal::measurement::{Scheme, TraceSet};
use hexacal::model::{ForwardSolution, KinematicParams, Machine, STRUTS};
use hexacal::report::fmt_1;
use hexacal::report::json::{evaluation_json, identification_json};
use hexacal::study::Study;

fn print_json(v: &Value) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

pub fn simulated(set: &TraceSet, out: &Path, as_json: bool) -> Result<()> {
    if as_json {
        return print_json(&json!({
            "scheme": set.scheme.key(),
            "folder": out.display().to_string(),
            "traces": set.traces.len(),
            "samples": set.sample_count(),
        }));
    }
    println!(
        "{}: wrote {} traces ({} samples) to {}",
        set.scheme.label(),
        set.traces.len(),
        set.sample_count(),
        out.display()
    );
    println!(
        "{:<6} {:<4} {:>12} {:>12}",
        "test", "dir", "mean µm", "max−min µm"
    );
    for t in &set.traces {
        let mean = t.deviation_um.iter().sum::<f64>() / t.deviation_um.len() as f64;
        let (lo, hi) = t
            .deviation_um
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        println!(
            "{:<6} {:<4} {:>12.2} {:>12.2}",
            t.test,
            t.direction.as_str(),
            mean,
            hi - lo
        );
    }
    Ok(())
}

fn identification_text(
    out: &mut String,
    scheme: Scheme,
    id: &Identification,
    truth: Option<&KinematicParams>,
) {
    let obs = &id.observability;
    let _ = writeln!(
        out,
        "{}: rank {} of {} free parameters; {} iterations ({}); residual σ {:.3} µm",
        scheme.label(),
        obs.rank,
        obs.free,
        id.iterations(),
        if id.converged {
            "converged"
        } else {
            "NOT converged"
        },
        id.uncertainty.residual_sigma_um
    );
    let _ = writeln!(
        out,
        "  observability: condition number {:.3e}, σ_min {:.3e}, noise amplification σ_min²/σ_max {:.3e}",
        obs.condition_number, obs.min_singular_value, obs.noise_amplification
    );
    for b in &obs.blind_directions {
        let _ = writeln!(
            out,
            "  blind (held fixed): {} [σ = {:.1e}]",
            b.name, b.singular_value
        );
    }
    let rms: Vec<String> = id
        .history
        .iter()
        .map(|h| format!("{:.3}", h.rms_um))
        .collect();
    let _ = writeln!(out, "  RMS residual per iteration, µm: {}", rms.join(" → "));
    let u = &id.uncertainty;
    let _ = writeln!(out, "  {}", hexacal::report::budget_summary(u));
    if let Some(w) = u.warning() {
        let _ = writeln!(out, "  WARNING: {w}");
    }
    let _ = writeln!(
        out,
        "  {:<7} {:>11} {:>9} {:>12}  {:<26}{}",
        "param",
        "value µm",
        if u.is_lower_bound() {
            "± µm (≥)"
        } else {
            "± µm"
        },
        "noise-only ±",
        "largest source (share)",
        if truth.is_some() { "     true µm" } else { "" }
    );
    let table = hexacal::report::parameter_table(id, id.iterations(), truth);
    for row in &table.rows {
        let t = row
            .true_um
            .map(|t| format!(" {t:>11.3}"))
            .unwrap_or_default();
        let main = row.main_source_label();
        let _ = writeln!(
            out,
            "  {:<7} {:>11.3} {:>9.3} {:>12.3}  {main:<26}{t}",
            row.name, row.value_um, row.std_um, row.noise_only_std_um
        );
    }
    if let Some(t) = truth {
        let _ = writeln!(
            out,
            "  error in the observable subspace vs truth: {:.3e} µm",
            id.observable_error_mm(t) * 1e3
        );
    }
}

pub fn calibrated(
    scheme: Scheme,
    id: &Identification,
    truth: Option<&KinematicParams>,
    validation: Option<&Validation>,
    as_json: bool,
) -> Result<()> {
    if as_json {
        let mut v = identification_json(scheme, id, truth);
        if let (Some(val), Some(map)) = (validation, v.as_object_mut()) {
            map.insert("validation".into(), serde_json::to_value(val)?);
        }
        return print_json(&v);
    }
    let mut s = String::new();
    identification_text(&mut s, scheme, id, truth);
    if let Some(val) = validation {
        validation_text(&mut s, val);
    }
    print!("{s}");
    Ok(())
}

/// The leave-one-test-out table: how the model identified without each test predicts it.
fn validation_text(out: &mut String, v: &Validation) {
    let _ = writeln!(
        out,
        "  leave-one-test-out: each test predicted by the identification from the others"
    );
    let _ = writeln!(
        out,
        "  {:<6} {:>6} {:>10} {:>10}",
        "test", "rank", "RMS µm", "max µm"
    );
    for t in &v.tests {
        match &t.failed {
            None => {
                let _ = writeln!(
                    out,
                    "  {:<6} {:>6} {:>10.3} {:>10.3}",
                    t.test, t.rank, t.rms_um, t.max_um
                );
            }
            Some(why) => {
                let _ = writeln!(out, "  {:<6} not validated: {why}", t.test);
            }
        }
    }
    let _ = writeln!(out, "  held-out RMS over all tests: {:.3} µm", v.rms_um);
}

pub fn evaluated(e: &SchemeEvaluation, model: &Path, as_json: bool) -> Result<()> {
    if as_json {
        let mut v = evaluation_json(e);
        if let Some(m) = v.as_object_mut() {
            m.insert("model".into(), json!(model.display().to_string()));
        }
        return print_json(&v);
    }
    println!(
        "Evaluation with the model {} (work offset zeroed at the first position)",
        model.display()
    );
    println!(
        "{:<5} {:>10} {:>10} {:>10} {:>10} {:>10} {:>17}",
        "pos", "centre µm", "raw µm", "mean r µm", "circ G µm", "G(b) µm", "F min/max µm"
    );
    for p in &e.positions {
        println!(
            "{:<5} {:>10.1} {:>10.1} {:>+10.1} {:>10.1} {:>10.1} {:>8.1}/{:<8.1}",
            p.test,
            p.center_deviation_um,
            p.center_deviation_raw_um,
            p.mean_radial_um,
            p.circularity_um,
            p.bidirectional_g_um,
            p.f_min_um,
            p.f_max_um
        );
    }
    println!(
        "flatness {:.1} µm, parallelity {:.1} µm",
        e.flatness.flatness_um, e.parallelity.parallelity_um
    );
    Ok(())
}

pub fn reproduced(study: &Study, as_json: bool) -> Result<()> {
    if as_json {
        return print_json(&hexacal::report::json::study_json(study));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "hexacal reproduce — machine {}, plan {}, scenario {}",
        study.machine.name, study.plan.name, study.scenario.name
    );
    let _ = writeln!(
        out,
        "(columns: this study | the paper's Table III, in µm)\n"
    );
    for r in &study.results {
        if let Some(id) = &r.identification {
            let obs = &id.observability;
            let _ = writeln!(
                out,
                "{:<9} rank {:>2}/{}, {} iterations, residual σ {:.2} µm, blind: {}",
                r.scheme.label(),
                obs.rank,
                obs.free,
                id.iterations(),
                id.uncertainty.residual_sigma_um,
                if obs.blind_directions.is_empty() {
                    "none".into()
                } else {
                    obs.blind_directions
                        .iter()
                        .map(|b| b.name.clone())
                        .collect::<Vec<_>>()
                        .join("; ")
                }
            );
        }
    }
    let table = hexacal::report::table3(study);
    let _ = writeln!(out, "\n{}", table.note());
    for section in &table.sections {
        let _ = writeln!(out, "\n{}", section.title);
        let _ = write!(out, "{:<5}", "pos");
        for col in 0..table.schemes.len() {
            let _ = write!(out, " {:^18}", table.heading(col));
        }
        let _ = writeln!(out);
        for row in section.rows.iter().chain([&section.mean, &section.max]) {
            let _ = write!(out, "{:<5}", row.label);
            for c in &row.cells {
                let cell = pair(
                    &c.value_um.map_or("—".into(), |v| {
                        format!("{}{}", fmt_1(v), if c.best { "*" } else { " " })
                    }),
                    &c.paper_um.map_or("—".into(), fmt_1),
                );
                let _ = write!(out, " {cell}");
            }
            let _ = writeln!(out);
        }
    }
    let _ = writeln!(out, "(* best of the row at the shown precision)");
    let fig = hexacal::report::fig7(study);
    let _ = writeln!(out, "\nFig. 7 (max − min)");
    let _ = write!(out, "{:<12}", "");
    for s in &fig.schemes {
        let _ = write!(out, " {:^18}", s.scheme.label());
    }
    let _ = writeln!(out);
    let _ = write!(out, "{:<12}", "flatness");
    for s in &fig.schemes {
        let cell = pair(
            &format!("{} ", fmt_1(s.flatness_um)),
            &s.paper_flatness_um.map_or("—".into(), fmt_1),
        );
        let _ = write!(out, " {cell}");
    }
    let _ = write!(out, "\n{:<12}", "parallelity");
    for s in &fig.schemes {
        let cell = pair(
            &format!("{} ", fmt_1(s.parallelity_um)),
            &s.paper_parallelity_um.map_or("—".into(), fmt_1),
        );
        let _ = write!(out, " {cell}");
    }
    let _ = writeln!(out);
    print!("{out}");
    Ok(())
}

pub fn inverse(
    machine: &Machine,
    t: &[f64; 6],
    lengths: &[f64; STRUTS],
    reach: Option<&str>,
    as_json: bool,
) -> Result<()> {
    if as_json {
        return print_json(&json!({
            "pose": t,
            "lengths_mm": lengths,
            "stroke_use": lengths.iter().map(|l| machine.stroke.use_fraction(*l)).collect::<Vec<_>>(),
            "reachable": reach.is_none(),
            "problem": reach,
        }));
    }
    for (i, l) in lengths.iter().enumerate() {
        println!(
            "L{} = {l:.6} mm  ({:.0}% of stroke)",
            i + 1,
            machine.stroke.use_fraction(*l) * 100.0
        );
    }
    if let Some(r) = reach {
        println!("warning: {r}");
    }
    Ok(())
}

pub fn forward(sol: &ForwardSolution, as_json: bool) -> Result<()> {
    let t = sol.pose.to_array();
    if as_json {
        return print_json(&json!({
            "pose": t,
            "iterations": sol.iterations,
            "residual_mm": sol.residual_mm,
        }));
    }
    println!(
        "X {:.6}  Y {:.6}  Z {:.6} mm   A {:.6}  B {:.6}  C {:.6} deg",
        t[0], t[1], t[2], t[3], t[4], t[5]
    );
    println!(
        "{} iterations, largest strut residual {:.2e} mm",
        sol.iterations, sol.residual_mm
    );
    Ok(())
}

/// One table cell: this study's value right-aligned against the bar, the paper's left-aligned.
fn pair(ours: &str, theirs: &str) -> String {
    format!("{ours:>9}| {theirs:<7}")
}
