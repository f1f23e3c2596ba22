//! `hexacal export`: the identified model for the controller (LinuxCNC genhexkins), as a
//! hexacal machine file, or as JSON or CSV.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use hexacal::export::{ExportInput, Format, export};
use hexacal::model::KinematicParams;

/// `hexacal export`.
#[derive(Args)]
pub struct ExportArgs {
    /// Parameter file from `calibrate --save`.
    #[arg(long, value_name = "FILE")]
    pub params: PathBuf,
    /// Machine file the parameters were identified on (default: built-in).
    #[arg(long, value_name = "FILE")]
    pub machine: Option<PathBuf>,
    /// linuxcnc (genhexkins HAL lines and INI home offsets), machine (hexacal machine TOML),
    /// json or csv.
    #[arg(long, value_name = "FORMAT", value_parser = parse_format)]
    pub format: Format,
    /// Tool whose tip is the controller's control point, mm (linuxcnc; default: the machine's
    /// reference tool).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub tool: Option<f64>,
    /// Write here instead of to standard output (must not exist).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

fn parse_format(s: &str) -> Result<Format, String> {
    Format::ALL
        .iter()
        .find(|(_, name)| *name == s)
        .map(|(f, _)| *f)
        .ok_or_else(|| {
            let names: Vec<&str> = Format::ALL.iter().map(|(_, n)| *n).collect();
            format!("expected one of {}, found `{s}`", names.join(", "))
        })
}

pub fn run(a: ExportArgs) -> Result<()> {
    let machine = super::machine_or_builtin(&a.machine)?;
    let (params, provenance) = KinematicParams::load_with_provenance(&a.params)?;
    let tool_length_mm = a.tool.unwrap_or(machine.workspace.reference_tool_mm);
    let text = export(
        &ExportInput {
            machine: &machine,
            params: &params,
            provenance: &provenance,
            tool_length_mm,
        },
        a.format,
    )?;
    match &a.out {
        None => print!("{text}"),
        Some(out) => {
            if out.exists() {
                bail!("{}: file exists; choose another --out name", out.display());
            }
            std::fs::write(out, text)
                .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", out.display()))?;
            eprintln!("wrote {}", out.display());
        }
    }
    Ok(())
}
