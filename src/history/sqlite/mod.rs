//! The history as one SQLite file: a versioned schema (`PRAGMA user_version`, migrated
//! forward in a transaction), marked as hexacal's (`PRAGMA application_id`), in WAL mode so
//! that readers never block a writer, and every record written in one immediate transaction,
//! so that two processes recording at once both land whole. The schema is in
//! `docs/history.md`.

use std::path::Path;
use std::time::Duration;

use rusqlite::{Connection, OpenFlags, OptionalExtension, TransactionBehavior, params};

mod schema;

pub use schema::{APPLICATION_ID, SCHEMA_VERSION};

use super::{
    Added, Export, HistoryError, Kind, NewRecord, Parameter, Record, Store, sources_key, utc_now,
};
use crate::input::InputFile;

/// A history file.
pub struct SqliteStore {
    conn: Connection,
    file: String,
    /// Opened read-only: the file's permissions say so.
    read_only: bool,
}

impl SqliteStore {
    /// Opens the history at `path` to record into, made (with its folder) when missing and
    /// migrated to [`SCHEMA_VERSION`].
    pub fn open(path: &Path) -> Result<Self, HistoryError> {
        refuse_special(path)?;
        if is_read_only(path) {
            return Err(HistoryError {
                file: path.display().to_string(),
                message: "the file is read-only (its permissions): nothing was written; make it writable or name another with --history".into(),
            });
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| HistoryError {
                file: dir.display().to_string(),
                message: format!("cannot make the history's folder: {e}"),
            })?;
        }
        let mut store = Self::connect(
            path,
            OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_CREATE,
        )?;
        store.check_and_migrate(true)?;
        Ok(store)
    }

    /// Opens the history at `path` to read (and remove from); a missing file is an error.
    pub fn open_existing(path: &Path) -> Result<Self, HistoryError> {
        if !path.exists() {
            return Err(HistoryError {
                file: path.display().to_string(),
                message: "no history here yet: record a calibration first (calibrate --record)"
                    .into(),
            });
        }
        refuse_special(path)?;
        // Permissions are honoured even where they would not bind (root): a history made
        // read-only is read, never written.
        let flags = if is_read_only(path) {
            OpenFlags::SQLITE_OPEN_READ_ONLY
        } else {
            OpenFlags::SQLITE_OPEN_READ_WRITE
        };
        let mut store = Self::connect(path, flags)?;
        store.check_and_migrate(false)?;
        Ok(store)
    }

    fn connect(path: &Path, flags: OpenFlags) -> Result<Self, HistoryError> {
        let file = path.display().to_string();
        let conn = Connection::open_with_flags(path, flags | OpenFlags::SQLITE_OPEN_NO_MUTEX)
            .map_err(|e| HistoryError {
                file: file.clone(),
                message: format!("cannot open: {e}"),
            })?;
        // Another writer holds the file for the few milliseconds of its transaction.
        conn.busy_timeout(BUSY_WAIT)
            .map_err(|e| sql_error(&file, e))?;
        Ok(Self {
            conn,
            file,
            read_only: flags.contains(OpenFlags::SQLITE_OPEN_READ_ONLY),
        })
    }

    fn err(&self, e: rusqlite::Error) -> HistoryError {
        sql_error(&self.file, e)
    }

    fn load(&self, id: i64) -> Result<Option<Record>, HistoryError> {
        let head = self
            .conn
            .prepare_cached(
                "SELECT recorded_at, kind, correlation, machine, serial, date, scheme, plan, \
                 compensation_sha256, hexacal, note FROM records WHERE id = ?1",
            )
            .and_then(|mut st| {
                st.query_row([id], |r| {
                    let data = NewRecord {
                        machine: r.get(3)?,
                        serial: r.get(4)?,
                        date: r.get(5)?,
                        // Read from column 1 below, where a kind this binary does not know is
                        // said.
                        kind: Kind::Calibration,
                        scheme: r.get(6)?,
                        plan: r.get(7)?,
                        sources: Vec::new(),
                        parameters: Vec::new(),
                        correlation: Vec::new(),
                        figures: Vec::new(),
                        compensation_sha256: r.get(8)?,
                        hexacal: r.get(9)?,
                        note: r.get(10)?,
                    };
                    Ok((
                        r.get::<_, String>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                        data,
                    ))
                })
            })
            .optional()
            .map_err(|e| self.err(e))?;
        let Some((recorded_at, kind, corr, mut data)) = head else {
            return Ok(None);
        };
        let bad = |message: String| HistoryError {
            file: self.file.clone(),
            message: format!("record {id}: {message}"),
        };
        data.kind = Kind::parse(&kind)
            .ok_or_else(|| bad(format!("kind {kind:?} is none this hexacal knows")))?;
        data.correlation = serde_json::from_str::<Vec<Vec<f64>>>(&corr)
            .map_err(|e| bad(format!("correlation: {e}")))?;
        data.parameters = self.children(
            "SELECT name, value_um, std_um FROM parameters WHERE record_id = ?1 ORDER BY position",
            id,
            |r| {
                Ok(Parameter {
                    name: r.get(0)?,
                    value_um: r.get(1)?,
                    std_um: r.get::<_, Option<f64>>(2)?.unwrap_or(f64::NAN),
                })
            },
        )?;
        data.figures = self.children(
            "SELECT name, value FROM figures WHERE record_id = ?1 ORDER BY position",
            id,
            |r| Ok((r.get(0)?, r.get(1)?)),
        )?;
        data.sources = self.children(
            "SELECT file, sha256 FROM sources WHERE record_id = ?1 ORDER BY rowid",
            id,
            |r| {
                Ok(InputFile {
                    file: r.get(0)?,
                    sha256: r.get(1)?,
                })
            },
        )?;
        let exports = self.children(
            "SELECT exported_at, format, file, sha256, params_sha256 FROM exports \
             WHERE record_id = ?1 ORDER BY rowid",
            id,
            |r| {
                Ok(Export {
                    exported_at: r.get(0)?,
                    format: r.get(1)?,
                    file: r.get(2)?,
                    sha256: r.get(3)?,
                    params_sha256: r.get(4)?,
                })
            },
        )?;
        Ok(Some(Record {
            id,
            recorded_at,
            data,
            exports,
        }))
    }

    /// The rows of a record's child table (`sql` takes the record's id), each read by `row`.
    fn children<T>(
        &self,
        sql: &str,
        id: i64,
        row: impl FnMut(&rusqlite::Row<'_>) -> rusqlite::Result<T>,
    ) -> Result<Vec<T>, HistoryError> {
        let mut st = self.conn.prepare_cached(sql).map_err(|e| self.err(e))?;
        st.query_map([id], row)
            .and_then(|rows| rows.collect())
            .map_err(|e| self.err(e))
    }
}

impl Store for SqliteStore {
    fn add(&mut self, r: &NewRecord) -> Result<Added, HistoryError> {
        let file = self.file.clone();
        let e = |e| sql_error(&file, e);
        let key = sources_key(&r.sources);
        let tx = immediate(&self.conn).map_err(e)?;
        let existing: Option<i64> = tx
            .query_row(
                "SELECT id FROM records WHERE machine = ?1 AND serial = ?2 AND kind = ?3 AND sources_key = ?4",
                params![r.machine, r.serial, r.kind.as_str(), key],
                |row| row.get(0),
            )
            .optional()
            .map_err(e)?;
        if let Some(id) = existing {
            return Ok(Added::AlreadyRecorded(id));
        }
        let correlation = serde_json::to_string(&r.correlation).unwrap_or_else(|_| "[]".into());
        tx.execute(
            "INSERT INTO records (recorded_at, machine, serial, date, kind, scheme, plan, \
             sources_key, correlation, compensation_sha256, hexacal, note) \
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
            params![
                utc_now(),
                r.machine,
                r.serial,
                r.date,
                r.kind.as_str(),
                r.scheme,
                r.plan,
                key,
                correlation,
                r.compensation_sha256,
                r.hexacal,
                r.note
            ],
        )
        .map_err(e)?;
        let id = tx.last_insert_rowid();
        for s in &r.sources {
            tx.execute(
                "INSERT INTO sources (record_id, file, sha256) VALUES (?1, ?2, ?3)",
                params![id, s.file, s.sha256],
            )
            .map_err(e)?;
        }
        for (i, p) in r.parameters.iter().enumerate() {
            let std = p.std_um.is_finite().then_some(p.std_um);
            tx.execute(
                "INSERT INTO parameters (record_id, position, name, value_um, std_um) VALUES (?1, ?2, ?3, ?4, ?5)",
                params![id, i as i64, p.name, p.value_um, std],
            )
            .map_err(e)?;
        }
        for (i, (name, v)) in r.figures.iter().enumerate() {
            tx.execute(
                "INSERT INTO figures (record_id, position, name, value) VALUES (?1, ?2, ?3, ?4)",
                params![id, i as i64, name, v],
            )
            .map_err(e)?;
        }
        tx.commit().map_err(e)?;
        Ok(Added::New(id))
    }

    fn list(&self, machine: Option<&str>) -> Result<Vec<Record>, HistoryError> {
        if !self.has_schema()? {
            return Ok(Vec::new());
        }
        let ids: Vec<i64> = {
            let mut st = self
                .conn
                .prepare(
                    "SELECT id FROM records WHERE ?1 IS NULL OR machine = ?1 ORDER BY date, id",
                )
                .map_err(|e| self.err(e))?;
            st.query_map([machine], |r| r.get(0))
                .and_then(|rows| rows.collect())
                .map_err(|e| self.err(e))?
        };
        ids.into_iter()
            .filter_map(|id| self.load(id).transpose())
            .collect()
    }

    fn get(&self, id: i64) -> Result<Option<Record>, HistoryError> {
        if !self.has_schema()? {
            return Ok(None);
        }
        self.load(id)
    }

    fn remove(&mut self, id: i64) -> Result<bool, HistoryError> {
        if !self.has_schema()? {
            return Ok(false);
        }
        let file = self.file.clone();
        let tx = immediate(&self.conn).map_err(|e| sql_error(&file, e))?;
        let n = tx
            .execute("DELETE FROM records WHERE id = ?1", [id])
            .map_err(|e| sql_error(&file, e))?;
        tx.commit().map_err(|e| sql_error(&file, e))?;
        Ok(n > 0)
    }

    fn add_export(&mut self, record_id: i64, x: &Export) -> Result<bool, HistoryError> {
        let file = self.file.clone();
        let e = |e| sql_error(&file, e);
        let tx = immediate(&self.conn).map_err(e)?;
        let kind: Option<String> = tx
            .query_row("SELECT kind FROM records WHERE id = ?1", [record_id], |r| {
                r.get(0)
            })
            .optional()
            .map_err(e)?;
        match kind.as_deref() {
            Some("calibration") => {}
            Some(k) => {
                return Err(HistoryError {
                    file: file.clone(),
                    message: format!(
                        "record {record_id} is a{} {k}: a compensation is exported from a calibration",
                        if k.starts_with('i') { "n" } else { "" }
                    ),
                });
            }
            None => {
                return Err(HistoryError {
                    file: file.clone(),
                    message: format!("no record {record_id}"),
                });
            }
        }
        let n = tx
            .execute(
                "INSERT OR IGNORE INTO exports (record_id, exported_at, format, file, sha256, \
                 params_sha256) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                params![
                    record_id,
                    x.exported_at,
                    x.format,
                    x.file,
                    x.sha256,
                    x.params_sha256
                ],
            )
            .map_err(e)?;
        tx.commit().map_err(e)?;
        Ok(n > 0)
    }
}

impl SqliteStore {
    /// Whether the schema is there (a new, empty file opened to read has none).
    fn has_schema(&self) -> Result<bool, HistoryError> {
        self.conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'records'",
                [],
                |r| r.get::<_, i64>(0),
            )
            .map(|n| n > 0)
            .map_err(|e| self.err(e))
    }
}

/// `f` again while SQLite says the file is busy or locked, for as long as a writer waits (some
/// lock changes, such as switching the journal to WAL, say busy at once instead of waiting).
fn retry_busy<T>(mut f: impl FnMut() -> rusqlite::Result<T>) -> rusqlite::Result<T> {
    let started = std::time::Instant::now();
    loop {
        match f() {
            Err(e)
                if matches!(
                    e.sqlite_error_code(),
                    Some(rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked)
                ) && started.elapsed() < BUSY_WAIT =>
            {
                std::thread::sleep(Duration::from_millis(15));
            }
            other => return other,
        }
    }
}

/// An immediate transaction (the write lock taken at its start), waited for while another
/// writer holds the file.
fn immediate(conn: &Connection) -> rusqlite::Result<rusqlite::Transaction<'_>> {
    retry_busy(|| rusqlite::Transaction::new_unchecked(conn, TransactionBehavior::Immediate))
}

/// How long a writer waits for another to finish.
const BUSY_WAIT: Duration = Duration::from_secs(10);

/// Whether the file's permissions forbid writing it.
fn is_read_only(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.permissions().readonly())
}

/// A FIFO or a device is refused before SQLite opens it.
fn refuse_special(path: &Path) -> Result<(), HistoryError> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => Err(HistoryError {
            file: path.display().to_string(),
            message: "expected a history file, found a folder, FIFO or device".into(),
        }),
        _ => Ok(()),
    }
}

fn sql_error(file: &str, e: rusqlite::Error) -> HistoryError {
    let hint = match e.sqlite_error_code() {
        Some(rusqlite::ErrorCode::ReadOnly) => {
            " (the file or its folder is read-only; nothing was written)"
        }
        Some(rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked) => {
            " (another program holds it; nothing was written)"
        }
        Some(rusqlite::ErrorCode::DiskFull) => " (the disk is full; nothing was written)",
        _ => "",
    };
    HistoryError {
        file: file.to_string(),
        message: format!("{e}{hint}"),
    }
}

/// The history's default file: `hexacal/history.sqlite` in the platform's data folder
/// (`~/.local/share` on Linux).
pub fn default_path() -> Option<std::path::PathBuf> {
    directories::ProjectDirs::from("", "", "hexacal").map(|d| d.data_dir().join("history.sqlite"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(note: String) -> NewRecord {
        NewRecord {
            machine: "m".into(),
            serial: String::new(),
            date: "2026-12-20".into(),
            kind: Kind::Calibration,
            scheme: "proposed".into(),
            plan: "table2".into(),
            sources: vec![InputFile {
                file: "a.csv".into(),
                sha256: format!("{:064x}", note.len()),
            }],
            parameters: vec![Parameter {
                name: "dL1".into(),
                value_um: 1.0,
                std_um: f64::NAN,
            }],
            correlation: vec![vec![1.0]],
            figures: vec![],
            compensation_sha256: None,
            hexacal: "test".into(),
            note,
        }
    }

    #[test]
    fn a_full_disk_fails_the_record_and_the_history_keeps_what_it_had() {
        let dir = tempfile::tempdir().expect("tmp");
        let mut store = SqliteStore::open(&dir.path().join("h.sqlite")).expect("open");
        assert_eq!(store.add(&record("first".into())), Ok(Added::New(1)));
        // The file may not grow: what a full disk is to SQLite.
        let pages: i64 = store
            .conn
            .query_row("PRAGMA page_count", [], |r| r.get(0))
            .expect("pages");
        store
            .conn
            .query_row(&format!("PRAGMA max_page_count = {pages}"), [], |r| {
                r.get::<_, i64>(0)
            })
            .expect("cap");
        let e = store.add(&record("x".repeat(1 << 20))).expect_err("full");
        assert!(e.message.contains("nothing was written"), "{e}");
        let all = store.list(None).expect("list");
        assert_eq!(all.len(), 1);
        assert_eq!(all[0].data.note, "first");
        // A σ that is not known reads back as not known.
        assert!(all[0].data.parameters[0].std_um.is_nan());
    }
}
