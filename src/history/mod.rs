//! The machine history: every calibration, verification and imported measurement of a
//! machine kept as a record, compared and trended. The records and what is computed from them
//! live here; where they are stored is behind [`Store`] (one SQLite file: [`sqlite`]).

pub mod compare;
#[cfg(not(target_arch = "wasm32"))]
pub mod sqlite;

use serde::{Deserialize, Serialize};

use crate::calibration::Identification;
use crate::input::InputFile;
use crate::model::params::{PARAM_COUNT, param_name};

/// What a record is of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// An identification: parameters with their covariance.
    Calibration,
    /// A measurement after a compensation, against the one before.
    Verification,
    /// A measurement imported and kept, not identified from.
    Import,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Calibration => "calibration",
            Self::Verification => "verification",
            Self::Import => "import",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        [Self::Calibration, Self::Verification, Self::Import]
            .into_iter()
            .find(|k| k.as_str() == s)
    }
}

/// One identified parameter: its value and σ, µm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    pub name: String,
    pub value_um: f64,
    pub std_um: f64,
}

/// What is recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NewRecord {
    /// The machine's name (its file's `name`) and serial number (empty when not given).
    pub machine: String,
    pub serial: String,
    /// The day the data were measured or made, `YYYY-MM-DD`.
    pub date: String,
    pub kind: Kind,
    /// The scheme of the measurement (`proposed`, …).
    pub scheme: String,
    /// The plan's name.
    pub plan: String,
    /// The data the record was made from, with their SHA-256: the same data are not recorded
    /// twice.
    pub sources: Vec<InputFile>,
    /// The identified parameters (a calibration), in the model's order.
    pub parameters: Vec<Parameter>,
    /// Their correlation matrix (a calibration): with the σ, the covariance.
    pub correlation: Vec<Vec<f64>>,
    /// Figures by name (`rms_um`, `residual_sigma_um`, `mean_centre_deviation_um`, …).
    pub figures: Vec<(String, f64)>,
    /// A verification: the SHA-256 of the parameter file the controller ran (`--params`).
    /// A calibration's exports are [`Record::exports`].
    pub compensation_sha256: Option<String>,
    /// The hexacal that recorded it.
    pub hexacal: String,
    pub note: String,
}

/// A record as stored: its id and when it was recorded (UTC, RFC 3339).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub id: i64,
    pub recorded_at: String,
    #[serde(flatten)]
    pub data: NewRecord,
    /// The compensations exported from it (a calibration), oldest first.
    #[serde(default)]
    pub exports: Vec<Export>,
}

/// A compensation exported from a calibration (`export --record`): what was written, and the
/// parameter file it was made from, each by its SHA-256.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Export {
    /// When, UTC, RFC 3339.
    pub exported_at: String,
    /// `linuxcnc`, `machine`, `json`, `csv`.
    pub format: String,
    /// Where it was written (empty: standard output).
    pub file: String,
    /// The SHA-256 of what was written.
    pub sha256: String,
    /// The SHA-256 of the parameter file it was exported from.
    pub params_sha256: String,
}

/// What recording did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Added {
    /// A new record, with its id.
    New(i64),
    /// The same kind of record of the same machine from the same data is there already.
    AlreadyRecorded(i64),
}

/// Why the history could not be read or written: the file and what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct HistoryError {
    pub file: String,
    pub message: String,
}

/// Where records are kept. One small trait, so that a second store (a shared server) is one
/// file beside [`sqlite`].
pub trait Store {
    /// Adds `record` in one transaction, unless the same data are recorded already.
    fn add(&mut self, record: &NewRecord) -> Result<Added, HistoryError>;
    /// Every record (of `machine` when given), oldest first.
    fn list(&self, machine: Option<&str>) -> Result<Vec<Record>, HistoryError>;
    /// The record `id`.
    fn get(&self, id: i64) -> Result<Option<Record>, HistoryError>;
    /// Removes the record `id`; whether it was there.
    fn remove(&mut self, id: i64) -> Result<bool, HistoryError>;
    /// Adds `export` to the calibration `record_id`; `false` when the same output (its
    /// SHA-256) was recorded for it already.
    fn add_export(&mut self, record_id: i64, export: &Export) -> Result<bool, HistoryError>;
}

/// The calibrations among `records` made from exactly the data `sources` (by their SHA-256):
/// those a parameter file with these inputs in its provenance was identified in.
pub fn calibrations_from<'a>(records: &'a [Record], sources: &[InputFile]) -> Vec<&'a Record> {
    let key = sources_key(sources);
    records
        .iter()
        .filter(|r| r.data.kind == Kind::Calibration && sources_key(&r.data.sources) == key)
        .collect()
}

/// The calibration of the same machine (name and serial) among `records` whose exported
/// compensation the verification `v` measured: the parameter file the controller ran is one an
/// export was made from, or the export itself.
pub fn verified_calibration<'a>(records: &'a [Record], v: &Record) -> Option<&'a Record> {
    let ran = v.data.compensation_sha256.as_deref()?;
    records
        .iter()
        .filter(|r| {
            r.data.kind == Kind::Calibration
                && r.data.machine == v.data.machine
                && r.data.serial == v.data.serial
        })
        .find(|r| {
            r.exports
                .iter()
                .any(|e| e.params_sha256 == ran || e.sha256 == ran)
        })
}

/// What a record says of a compensation, in a few words: a calibration's exports (their
/// formats), the calibration a verification measured, or the start of the hash of the
/// parameter file it ran where no recorded export was made from it.
pub fn compensation_note(records: &[Record], r: &Record) -> String {
    match r.data.kind {
        Kind::Calibration if !r.exports.is_empty() => {
            let mut formats: Vec<&str> = Vec::new();
            for e in &r.exports {
                if !formats.contains(&e.format.as_str()) {
                    formats.push(&e.format);
                }
            }
            format!("exported: {}", formats.join(", "))
        }
        Kind::Verification => match verified_calibration(records, r) {
            Some(c) => format!("verifies record {}", c.id),
            None => r
                .data
                .compensation_sha256
                .as_deref()
                // The file is the user's: a hash is not trusted to be ASCII.
                .map(|h| format!("ran parameters {}…", h.chars().take(8).collect::<String>()))
                .unwrap_or_default(),
        },
        _ => String::new(),
    }
}

/// Now, UTC, RFC 3339 to the second.
pub fn utc_now() -> String {
    let secs = web_time::SystemTime::now()
        .duration_since(web_time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let day = crate::input::utc_date(secs);
    let s = secs % 86_400;
    format!("{day}T{:02}:{:02}:{:02}Z", s / 3600, s / 60 % 60, s % 60)
}

/// A key of the data a record was made from: the sorted SHA-256 of its sources, hashed.
pub fn sources_key(sources: &[InputFile]) -> String {
    let mut hashes: Vec<&str> = sources.iter().map(|s| s.sha256.as_str()).collect();
    hashes.sort_unstable();
    // Each hash and a newline: the key of every history written so far.
    let text: String = hashes.iter().map(|h| format!("{h}\n")).collect();
    crate::input::sha256_hex_bytes(text.as_bytes())
}

/// The parameters and correlation of an identification, as a record keeps them.
pub fn identified(id: &Identification) -> (Vec<Parameter>, Vec<Vec<f64>>) {
    let v = id.params.to_vector();
    let params = (0..PARAM_COUNT)
        .map(|i| Parameter {
            name: param_name(i),
            value_um: v[i] * 1e3,
            std_um: id.uncertainty.std_um.get(i).copied().unwrap_or(f64::NAN),
        })
        .collect();
    (params, id.uncertainty.correlation.clone())
}

/// The record of a calibration: `id` identified from the measurement folder `folder` (its
/// files the sources, by their absolute paths so that the record's study opens from
/// anywhere) on machine `machine` following plan `plan` by `scheme`, with the held-out RMS of
/// its validation when one was run. Serial and note are left empty for the caller.
pub fn calibration_record(
    machine: &str,
    plan: &str,
    scheme: crate::measurement::Scheme,
    id: &Identification,
    held_out_rms_um: Option<f64>,
    folder: &std::path::Path,
) -> Result<NewRecord, crate::input::InputError> {
    let mut figures = vec![(
        "residual_sigma_um".to_string(),
        id.uncertainty.residual_sigma_um,
    )];
    if let Some(h) = id.history.last() {
        figures.push(("rms_um".into(), h.rms_um));
    }
    if let Some(v) = held_out_rms_um {
        figures.push(("held_out_rms_um".into(), v));
    }
    let mut record =
        measurement_record(Kind::Calibration, machine, plan, scheme, &[folder], figures)?;
    (record.parameters, record.correlation) = identified(id);
    Ok(record)
}

/// A record of measured data (a verification, an import; a calibration adds its parameters):
/// `folders`' `.toml` and `.csv` files are its sources (absolute paths), `figures` its figures.
pub fn measurement_record(
    kind: Kind,
    machine: &str,
    plan: &str,
    scheme: crate::measurement::Scheme,
    folders: &[&std::path::Path],
    figures: Vec<(String, f64)>,
) -> Result<NewRecord, crate::input::InputError> {
    let mut sources = Vec::new();
    for f in folders {
        let f = std::fs::canonicalize(f).unwrap_or_else(|_| f.to_path_buf());
        sources.extend(crate::input::folder_inputs(&f)?);
    }
    Ok(NewRecord {
        machine: machine.to_string(),
        serial: String::new(),
        date: crate::input::utc_date_today(),
        kind,
        scheme: scheme.key().into(),
        plan: plan.to_string(),
        sources,
        parameters: Vec::new(),
        correlation: Vec::new(),
        figures,
        compensation_sha256: None,
        hexacal: env!("CARGO_PKG_VERSION").into(),
        note: String::new(),
    })
}

/// A verification's figures: the mean centre deviation and circularity before, after and as
/// predicted (where predicted), and how many tests' centres came within the noise.
pub fn verification_figures(r: &crate::report::VerifyReport) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (name, (before, after, predicted)) in [
        ("mean_centre_deviation", r.mean_center_deviation_um),
        ("mean_circularity", r.mean_circularity_um),
    ] {
        out.push((format!("{name}_before_um"), before));
        out.push((format!("{name}_after_um"), after));
        if let Some(p) = predicted {
            out.push((format!("{name}_predicted_um"), p));
        }
    }
    if r.within_noise.1 > 0 {
        out.push(("tests_within_noise".into(), r.within_noise.0 as f64));
        out.push(("tests_judged".into(), r.within_noise.1 as f64));
    }
    out
}

/// One parameter or figure of every record of a machine over time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Series {
    pub name: String,
    /// (record id, date, value, σ (NaN for a figure)).
    pub points: Vec<(i64, String, f64, f64)>,
}

/// Every parameter of the calibrations among `records`, and every figure of all of them,
/// over time (the records' order: oldest first).
pub fn trend(records: &[Record]) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    let mut push = |name: &str, point: (i64, String, f64, f64)| match out
        .iter_mut()
        .find(|s| s.name == name)
    {
        Some(s) => s.points.push(point),
        None => out.push(Series {
            name: name.to_string(),
            points: vec![point],
        }),
    };
    for r in records {
        for p in &r.data.parameters {
            push(&p.name, (r.id, r.data.date.clone(), p.value_um, p.std_um));
        }
        for (name, v) in &r.data.figures {
            push(name, (r.id, r.data.date.clone(), *v, f64::NAN));
        }
    }
    out
}

/// The measurement folder a record was made from, once every source file is found unchanged
/// (its SHA-256 as recorded): opening it gives the record's study again.
pub fn measurement_folder(r: &Record) -> Result<std::path::PathBuf, String> {
    let first = r
        .data
        .sources
        .first()
        .ok_or_else(|| format!("record {} names no data files", r.id))?;
    for s in &r.data.sources {
        let path = std::path::Path::new(&s.file);
        match crate::input::sha256_hex(path) {
            Ok(h) if h == s.sha256 => {}
            Ok(_) => {
                return Err(format!(
                    "{}: changed since record {} was made (its SHA-256 differs); not opened",
                    s.file, r.id
                ));
            }
            Err(e) => return Err(format!("record {}: {e}", r.id)),
        }
    }
    Ok(std::path::Path::new(&first.file)
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default())
}
