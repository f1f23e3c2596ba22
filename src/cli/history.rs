//! `hexacal history`: the machine history's records listed, two calibrations compared in
//! units of their combined σ, every parameter and figure trended, a record removed by its id;
//! and what `calibrate --record` adds.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use hexacal::history::compare::{SIGNIFICANT_SIGMAS, compare};
use hexacal::history::sqlite::{SqliteStore, default_path};
use hexacal::history::{
    Added, Export, NewRecord, Record, Store, calibrations_from, compensation_note, trend,
};

/// Where the history is: `--history FILE`, else the platform's data folder.
#[derive(Args, Clone, Default)]
pub struct HistoryFile {
    /// The history file (default: hexacal/history.sqlite in the platform's data folder,
    /// ~/.local/share on Linux).
    #[arg(long, value_name = "FILE", global = true)]
    pub history: Option<PathBuf>,
}

impl HistoryFile {
    pub fn path(&self) -> Result<PathBuf> {
        match &self.history {
            Some(p) => Ok(p.clone()),
            None => default_path().context(
                "no data folder is known for this user: name the history with --history FILE",
            ),
        }
    }
}

/// What `calibrate --record` records with.
#[derive(Args, Clone, Default)]
pub struct RecordArgs {
    /// Record the result in the machine history.
    #[arg(long)]
    pub record: bool,
    /// The machine's serial number, recorded with its name.
    #[arg(long, value_name = "TEXT", requires = "record")]
    pub serial: Option<String>,
    /// A note kept with the record.
    #[arg(long, value_name = "TEXT", requires = "record")]
    pub note: Option<String>,
    #[command(flatten)]
    pub file: HistoryFile,
}

impl RecordArgs {
    /// The history to record into, opened (made when missing) before any work, so that a
    /// history that cannot take the record is said at once; `None` without `--record`.
    pub fn open(&self) -> Result<Option<Recorder>> {
        if !self.record {
            return Ok(None);
        }
        let path = self.file.path()?;
        let store = SqliteStore::open(&path)?;
        Ok(Some(Recorder {
            store,
            path,
            serial: self.serial.clone().unwrap_or_default(),
            note: self.note.clone().unwrap_or_default(),
        }))
    }
}

/// An open history and what a record from this command carries.
pub struct Recorder {
    store: SqliteStore,
    path: PathBuf,
    serial: String,
    note: String,
}

impl Recorder {
    /// Adds `record` (its serial and note from the options) and says what was done.
    pub fn add(mut self, mut record: NewRecord) -> Result<()> {
        record.serial = self.serial;
        record.note = self.note;
        match self.store.add(&record)? {
            Added::New(id) => eprintln!("recorded as {id} in {}", self.path.display()),
            Added::AlreadyRecorded(id) => eprintln!(
                "already recorded as {id} in {} (the same data): not recorded again",
                self.path.display()
            ),
        }
        Ok(())
    }
}

/// The calibration an export is recorded with, in its open history.
pub struct ExportTarget {
    store: SqliteStore,
    path: PathBuf,
    id: i64,
}

impl ExportTarget {
    /// Adds `export` to the calibration and says what was done.
    pub fn add(mut self, export: Export) -> Result<()> {
        let at = format!("calibration {} in {}", self.id, self.path.display());
        if self.store.add_export(self.id, &export)? {
            eprintln!("recorded with {at}");
        } else {
            eprintln!("already recorded with {at} (the same output): not recorded again");
        }
        Ok(())
    }
}

/// The recorded calibration the parameter file `params` came from: the one made from exactly
/// the data its provenance names (by their SHA-256), of `machine` (and `serial`).
pub fn calibration_for_export(
    file: &HistoryFile,
    params: &std::path::Path,
    provenance: &hexacal::model::params::Provenance,
    machine: &str,
    serial: Option<&str>,
) -> Result<ExportTarget> {
    let p = params.display();
    if provenance.inputs.is_empty() {
        bail!(
            "{p}: its provenance names no data files (a file from an older hexacal or written by hand), so no calibration in the history can be told as its own: save it again with calibrate --save; nothing was written"
        );
    }
    let path = file.path()?;
    if !path.exists() {
        bail!(
            "{}: no history here yet: record the calibration first (calibrate --record); nothing was written",
            path.display()
        );
    }
    let store = SqliteStore::open(&path)?;
    let records = store.list(Some(machine))?;
    let found: Vec<&Record> = calibrations_from(&records, &provenance.inputs)
        .into_iter()
        .filter(|r| serial.is_none_or(|s| r.data.serial == s))
        .collect();
    let id = match found.as_slice() {
        [one] => one.id,
        [] => bail!(
            "{}: no calibration of {machine}{} was recorded from the data {p} was identified from: record it first (calibrate --record); nothing was written",
            path.display(),
            serial.map(|s| format!(" #{s}")).unwrap_or_default()
        ),
        several => bail!(
            "{}: calibrations {} of {machine} were all made from the data {p} was identified from: name the machine's serial with --serial ({}); nothing was written",
            path.display(),
            several
                .iter()
                .map(|r| r.id.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            several
                .iter()
                .map(|r| format!("{:?}", r.data.serial))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    Ok(ExportTarget { store, path, id })
}

#[derive(Args)]
pub struct HistoryArgs {
    #[command(subcommand)]
    action: Option<Action>,
    /// Only the records of this machine (its name).
    #[arg(long, value_name = "NAME")]
    machine: Option<String>,
    /// Print JSON.
    #[arg(long, global = true)]
    json: bool,
    #[command(flatten)]
    file: HistoryFile,
}

#[derive(Subcommand)]
enum Action {
    /// Compare two calibrations parameter by parameter, in units of their combined σ.
    Compare {
        /// The earlier record's id.
        a: i64,
        /// The later record's id.
        b: i64,
    },
    /// Every parameter and figure of a machine's records over time.
    Trend {
        /// The machine (its name).
        #[arg(long, value_name = "NAME")]
        machine: String,
    },
    /// Remove one record, named by its id.
    Remove {
        /// The record's id (`hexacal history` lists them).
        id: i64,
    },
}

pub fn run(a: HistoryArgs) -> Result<()> {
    let path = a.file.path()?;
    let mut store = SqliteStore::open_existing(&path)?;
    let file = path.display().to_string();
    match a.action {
        None => list(&store.list(a.machine.as_deref())?, a.json),
        Some(Action::Compare { a: ia, b: ib }) => {
            let get = |id| -> Result<Record> {
                store
                    .get(id)?
                    .with_context(|| format!("{file}: no record {id} (hexacal history lists them)"))
            };
            let c = compare(&get(ia)?, &get(ib)?, &file)?;
            if a.json {
                println!("{}", serde_json::to_string_pretty(&c)?);
                return Ok(());
            }
            let mut s = String::new();
            let _ = writeln!(
                s,
                "{}: record {} → {}, each change in units of the two calibrations' combined σ (significant beyond {SIGNIFICANT_SIGMAS}σ)",
                c.machine, c.before, c.after
            );
            let _ = writeln!(
                s,
                "  {:<8} {:>11} {:>11} {:>10} {:>9} {:>8}",
                "param", "before µm", "after µm", "change µm", "σ µm", "σ's"
            );
            for ch in &c.changes {
                let _ = writeln!(
                    s,
                    "  {:<8} {:>11.2} {:>11.2} {:>10.2} {:>9.2} {:>8.1}{}",
                    ch.name,
                    ch.before_um,
                    ch.after_um,
                    ch.delta_um,
                    ch.sigma_um,
                    ch.sigmas,
                    if ch.significant { "  significant" } else { "" }
                );
            }
            let names: Vec<&str> = c.significant().map(|c| c.name.as_str()).collect();
            let _ = writeln!(
                s,
                "{}",
                if names.is_empty() {
                    "no significant change: the calibrations agree within their uncertainty"
                        .to_string()
                } else {
                    format!("significant changes: {}", names.join(", "))
                }
            );
            print!("{s}");
            Ok(())
        }
        Some(Action::Trend { machine }) => {
            let records = store.list(Some(&machine))?;
            if records.is_empty() {
                bail!("{file}: no record of machine {machine:?} (hexacal history lists them)");
            }
            let series = trend(&records);
            if a.json {
                println!("{}", serde_json::to_string_pretty(&series)?);
                return Ok(());
            }
            let mut s = format!("{machine}: {} records, oldest first\n", records.len());
            for r in &records {
                let _ = writeln!(
                    s,
                    "  {:>4}  {}  {}",
                    r.id,
                    r.data.date,
                    r.data.kind.as_str()
                );
            }
            for ser in &series {
                let _ = write!(s, "  {:<28}", ser.name);
                for (_, _, v, sd) in &ser.points {
                    if sd.is_finite() {
                        let _ = write!(s, " {v:>9.2} ±{sd:<6.2}");
                    } else {
                        let _ = write!(s, " {v:>9.2}        ");
                    }
                }
                s.push('\n');
            }
            print!("{s}");
            Ok(())
        }
        Some(Action::Remove { id }) => {
            if store.remove(id)? {
                println!("record {id} removed from {file}");
                Ok(())
            } else {
                bail!("{file}: no record {id}; nothing was removed")
            }
        }
    }
}

/// The records of `machine` in the history `file` (else the platform's, where it exists) and
/// the file's name; `None` when there is no history or no record of it.
pub fn machine_records(
    file: Option<&std::path::Path>,
    machine: &str,
) -> Result<Option<(Vec<Record>, String)>> {
    let (path, named) = match file {
        Some(f) => (f.to_path_buf(), true),
        None => match default_path().filter(|p| p.is_file()) {
            Some(p) => (p, false),
            None => return Ok(None),
        },
    };
    let records = match SqliteStore::open_existing(&path).and_then(|s| s.list(Some(machine))) {
        Ok(r) => r,
        Err(e) if named => return Err(e.into()),
        // A history the user did not name does not stop the report: it is said, and left out.
        Err(e) => {
            eprintln!("warning: the report has no history section: {e}");
            return Ok(None);
        }
    };
    Ok((!records.is_empty()).then(|| (records, path.display().to_string())))
}

fn list(records: &[Record], json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(records)?);
        return Ok(());
    }
    if records.is_empty() {
        println!("no records");
        return Ok(());
    }
    println!(
        "{:>4}  {:<10}  {:<12}  {:<20}  {:<9}  {:<8}  {:<24}  note",
        "id", "date", "kind", "machine", "scheme", "sources", "compensation"
    );
    for r in records {
        let d = &r.data;
        let machine = if d.serial.is_empty() {
            d.machine.clone()
        } else {
            format!("{} #{}", d.machine, d.serial)
        };
        println!(
            "{:>4}  {:<10}  {:<12}  {:<20}  {:<9}  {:<8}  {:<24}  {}",
            r.id,
            d.date,
            d.kind.as_str(),
            machine,
            d.scheme,
            d.sources.len(),
            compensation_note(records, r),
            d.note
        );
    }
    Ok(())
}
