//! `hexacal export`: the identified model for the controller (LinuxCNC genhexkins), as a
//! hexacal machine file, or as JSON or CSV; with `--record`, what was written kept (by its
//! SHA-256) with the calibration it came from in the machine history.

use std::path::PathBuf;

use anyhow::{Context as _, Result, bail};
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
    /// Keep the export's SHA-256 with the calibration it came from in the machine history
    /// (the calibration recorded from the data the parameter file names).
    #[arg(long)]
    pub record: bool,
    /// The machine's serial, where calibrations of several machines of one name were made from
    /// the same data.
    #[arg(long, value_name = "TEXT", requires = "record")]
    pub serial: Option<String>,
    #[command(flatten)]
    pub history: super::history::HistoryFile,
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
    // The calibration is found before anything is written: an export that cannot be
    // recorded is not made.
    let calibration = if a.record {
        Some((
            hexacal::input::sha256_hex(&a.params)?,
            super::history::calibration_for_export(
                &a.history,
                &a.params,
                &provenance,
                &machine.name,
                a.serial.as_deref(),
            )?,
        ))
    } else {
        None
    };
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
            std::fs::write(out, &text)
                .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", out.display()))?;
            eprintln!("wrote {}", out.display());
        }
    }
    if let Some((params_sha256, c)) = calibration {
        let file = a
            .out
            .as_ref()
            .map(|o| {
                std::fs::canonicalize(o)
                    .unwrap_or_else(|_| o.clone())
                    .display()
                    .to_string()
            })
            .unwrap_or_default();
        c.add(hexacal::history::Export {
            exported_at: hexacal::history::utc_now(),
            format: a.format.name().to_string(),
            file,
            sha256: hexacal::input::sha256_hex_bytes(text.as_bytes()),
            params_sha256,
        })
        .with_context(|| {
            format!(
                "the export was written to {} but not recorded",
                a.out
                    .as_ref()
                    .map_or("standard output".into(), |o| o.display().to_string())
            )
        })?;
    }
    Ok(())
}
