//! The identified model sent to where it is used, one file per format: LinuxCNC's genhexkins
//! (HAL `setp` lines and the joints' INI home offsets), hexacal's own machine TOML (the
//! calibrated controller model, usable as `--machine` or `--controller`), JSON and CSV. Every
//! export opens with where the model came from: the machine, the input files with their
//! SHA-256, the date and hexacal's version.

pub mod csv;
pub mod json;
pub mod linuxcnc;
pub mod machine;

use crate::model::params::Provenance;
use crate::model::{KinematicParams, Machine};

/// An export format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// LinuxCNC genhexkins HAL lines and INI home offsets.
    LinuxCnc,
    /// hexacal machine TOML.
    Machine,
    /// JSON.
    Json,
    /// CSV, one row per strut.
    Csv,
}

impl Format {
    /// Every format, with the name `--format` takes.
    pub const ALL: [(Format, &'static str); 4] = [
        (Format::LinuxCnc, "linuxcnc"),
        (Format::Machine, "machine"),
        (Format::Json, "json"),
        (Format::Csv, "csv"),
    ];

    /// The name `--format` takes for it.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(f, _)| *f == self)
            .map_or("", |(_, n)| n)
    }
}

/// What an export is made of.
pub struct ExportInput<'a> {
    /// The nominal machine the parameters are relative to.
    pub machine: &'a Machine,
    /// The identified parameters.
    pub params: &'a KinematicParams,
    /// Where they came from.
    pub provenance: &'a Provenance,
    /// The tool whose tip is the controller's control point, mm (LinuxCNC).
    pub tool_length_mm: f64,
}

/// Why an export cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// The parameters were identified on another machine.
    #[error(
        "the parameters were identified on machine \"{params}\", but the machine given is \"{given}\": give that machine's file with --machine"
    )]
    OtherMachine {
        /// The parameter file's machine.
        params: String,
        /// The machine given.
        given: String,
    },
    /// The tool length is not a length.
    #[error("--tool: expected a finite tool length in mm, found {0}")]
    Tool(f64),
    /// The identified model cannot place the tool at the home switches' strut lengths.
    #[error("the identified model cannot reach its home pose with this tool: {0}")]
    Home(String),
}

/// The export of `input` in `format`.
pub fn export(input: &ExportInput<'_>, format: Format) -> Result<String, ExportError> {
    let p = input.provenance;
    if !p.machine.is_empty() && p.machine != input.machine.name {
        return Err(ExportError::OtherMachine {
            params: p.machine.clone(),
            given: input.machine.name.clone(),
        });
    }
    if !input.tool_length_mm.is_finite() {
        return Err(ExportError::Tool(input.tool_length_mm));
    }
    Ok(match format {
        Format::LinuxCnc => linuxcnc::write(input)?,
        Format::Machine => machine::write(input),
        Format::Json => json::write(input),
        Format::Csv => csv::write(input),
    })
}

/// The provenance as header lines (without a comment marker).
pub fn header_lines(input: &ExportInput<'_>, what: &str) -> Vec<String> {
    let p = input.provenance;
    let mut lines = vec![
        format!("{what}, written by hexacal {}", env!("CARGO_PKG_VERSION")),
        format!("machine: {}", input.machine.name),
        format!(
            "identified: {}{}{}",
            if p.source.is_empty() {
                "(source not recorded)"
            } else {
                &p.source
            },
            if p.created.is_empty() {
                String::new()
            } else {
                format!(", {}", p.created)
            },
            if p.hexacal.is_empty() {
                String::new()
            } else {
                format!(" by hexacal {}", p.hexacal)
            }
        ),
        format!("exported: {}", crate::input::utc_date_today()),
    ];
    for f in &p.inputs {
        lines.push(format!("input: {}  sha256 {}", f.file, f.sha256));
    }
    lines
}
