//! `hexacal inverse` and `hexacal forward`: the strut lengths of a pose, and the pose of six
//! strut lengths.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexacal::model::{ForwardOptions, Pose, forward, inverse};

use super::{machine_or_builtin, parse_numbers, report};

/// A finite length in mm (a NaN or infinite tool would give lengths of no meaning).
fn finite_mm(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("expected a length in mm, found `{text}`"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("expected a finite length in mm, found `{text}`"))
    }
}

#[derive(Args)]
pub struct InverseArgs {
    /// Pose `X,Y,Z,A,B,C` (mm, degrees; R = Rz(C)·Ry(B)·Rx(A)).
    #[arg(long, value_name = "X,Y,Z,A,B,C", allow_hyphen_values = true)]
    pose: String,
    /// Tool length below the spindle nose, mm (default: the machine's reference tool).
    #[arg(long, value_name = "MM", allow_hyphen_values = true, value_parser = finite_mm)]
    tool: Option<f64>,
    /// Machine file (default: built-in).
    #[arg(long, value_name = "FILE")]
    machine: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
pub struct ForwardArgs {
    /// Six strut lengths `L1,…,L6`, mm.
    #[arg(long, value_name = "L1,...,L6")]
    lengths: String,
    /// Starting pose `X,Y,Z,A,B,C` (default: the machine's home pose).
    #[arg(long, value_name = "X,Y,Z,A,B,C", allow_hyphen_values = true)]
    start: Option<String>,
    /// Tool length below the spindle nose, mm (default: the machine's reference tool).
    #[arg(long, value_name = "MM", allow_hyphen_values = true, value_parser = finite_mm)]
    tool: Option<f64>,
    /// Machine file (default: built-in).
    #[arg(long, value_name = "FILE")]
    machine: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn inverse_cmd(a: InverseArgs) -> Result<()> {
    let machine = machine_or_builtin(&a.machine)?;
    let t = parse_numbers::<6>("--pose", &a.pose)?;
    let tool = a.tool.unwrap_or(machine.workspace.reference_tool_mm);
    let pose = Pose::from_array(t);
    let g = machine.geometry(tool);
    let lengths = inverse(&g, &pose);
    let reach = machine
        .check_reachable(&g, &pose)
        .err()
        .map(|e| e.to_string());
    report::inverse(&machine, &t, &lengths, reach.as_deref(), a.json)
}

pub fn forward_cmd(a: ForwardArgs) -> Result<()> {
    let machine = machine_or_builtin(&a.machine)?;
    let lengths = parse_numbers::<6>("--lengths", &a.lengths)?;
    // Lengths the struts cannot take have a pose only on paper.
    if let Some((i, l)) = lengths
        .iter()
        .enumerate()
        .find(|(_, l)| **l < machine.stroke.min_mm || **l > machine.stroke.max_mm)
    {
        bail!(
            "--lengths: L{} = {l} mm is outside the stroke {}–{} mm of machine {}",
            i + 1,
            machine.stroke.min_mm,
            machine.stroke.max_mm,
            machine.name
        );
    }
    let tool = a.tool.unwrap_or(machine.workspace.reference_tool_mm);
    let start = match &a.start {
        Some(s) => Pose::from_array(parse_numbers::<6>("--start", s)?),
        None => machine.home,
    };
    let sol = forward(
        &machine.geometry(tool),
        &lengths,
        &start,
        &ForwardOptions::default(),
    )
    .context("forward kinematics")?;
    report::forward(&sol, a.json)
}
