//! The history as one SQLite file: a versioned schema (`PRAGMA user_version`, migrated
//! forward in a transaction), marked as hexacal's (`PRAGMA application_id`), in WAL mode so
//! that readers never block a writer, and every record written in one immediate transaction,
//! so that two processes recording at once both land whole. The schema is in
//! `docs/history.md`.

use std::path::Path;
use std::time::Duration;

use rusqlite::{Connection, OpenFlags, OptionalExtension, TransactionBehavior, params};

use super::{Added, HistoryError, Kind, NewRecord, Parameter, Record, Store, sources_key};
use crate::input::InputFile;

/// `PRAGMA application_id` of a hexacal history: "HXCL".
pub const APPLICATION_ID: i32 = 0x4858_434C;
/// The schema this hexacal writes and the newest it reads.
pub const SCHEMA_VERSION: i32 = 1;

/// Migration `i` takes the schema from version `i` to `i + 1`.
const MIGRATIONS: [&str; SCHEMA_VERSION as usize] = ["
CREATE TABLE records (
    id INTEGER PRIMARY KEY,
    recorded_at TEXT NOT NULL,
    machine TEXT NOT NULL,
    serial TEXT NOT NULL DEFAULT '',
    date TEXT NOT NULL,
    kind TEXT NOT NULL CHECK (kind IN ('calibration', 'verification', 'import')),
    scheme TEXT NOT NULL,
    plan TEXT NOT NULL,
    sources_key TEXT NOT NULL,
    correlation TEXT NOT NULL DEFAULT '[]',
    compensation_sha256 TEXT,
    hexacal TEXT NOT NULL,
    note TEXT NOT NULL DEFAULT '',
    UNIQUE (machine, serial, kind, sources_key)
);
CREATE INDEX records_by_machine ON records (machine, serial, date);
CREATE TABLE sources (
    record_id INTEGER NOT NULL REFERENCES records (id) ON DELETE CASCADE,
    file TEXT NOT NULL,
    sha256 TEXT NOT NULL
);
CREATE TABLE parameters (
    record_id INTEGER NOT NULL REFERENCES records (id) ON DELETE CASCADE,
    position INTEGER NOT NULL,
    name TEXT NOT NULL,
    value_um REAL NOT NULL,
    std_um REAL,
    PRIMARY KEY (record_id, name)
);
CREATE TABLE figures (
    record_id INTEGER NOT NULL REFERENCES records (id) ON DELETE CASCADE,
    position INTEGER NOT NULL,
    name TEXT NOT NULL,
    value REAL NOT NULL,
    PRIMARY KEY (record_id, name)
);
"];

/// A history file.
pub struct SqliteStore {
    conn: Connection,
    file: String,
}

impl SqliteStore {
    /// Opens the history at `path` to record into, made (with its folder) when missing and
    /// migrated to [`SCHEMA_VERSION`].
    pub fn open(path: &Path) -> Result<Self, HistoryError> {
        refuse_special(path)?;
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
        let mut store = Self::connect(path, OpenFlags::SQLITE_OPEN_READ_WRITE)?;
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
        Ok(Self { conn, file })
    }

    fn err(&self, e: rusqlite::Error) -> HistoryError {
        sql_error(&self.file, e)
    }

    /// Checks that the file is a hexacal history this binary can read, and (when `write`)
    /// brings a new or older one to [`SCHEMA_VERSION`].
    fn check_and_migrate(&mut self, write: bool) -> Result<(), HistoryError> {
        let not_ours = |message: String| HistoryError {
            file: self.file.clone(),
            message,
        };
        // One statement, so that the three are read at one moment: another process may be
        // making the file meanwhile.
        let (application_id, version, tables): (i32, i32, Option<String>) = retry_busy(|| {
            self.conn.query_row(
                "SELECT (SELECT application_id FROM pragma_application_id), \
                 (SELECT user_version FROM pragma_user_version), \
                 (SELECT group_concat(name, ', ') FROM \
                  (SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name))",
                [],
                |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
            )
        })
        .map_err(|e| match e.sqlite_error_code() {
            Some(rusqlite::ErrorCode::NotADatabase) => HistoryError {
                file: self.file.clone(),
                message: "not a hexacal history: the file is not an SQLite database".into(),
            },
            _ => sql_error(&self.file, e),
        })?;
        let tables: Vec<String> = tables
            .map(|t| t.split(", ").map(str::to_string).collect())
            .unwrap_or_default();
        let fresh = application_id == 0 && version == 0 && tables.is_empty();
        if !fresh && application_id != APPLICATION_ID {
            return Err(not_ours(format!(
                "not a hexacal history: an SQLite database of another program (application_id {application_id:#x}, tables: {})",
                if tables.is_empty() {
                    "none".to_string()
                } else {
                    tables.join(", ")
                }
            )));
        }
        if version > SCHEMA_VERSION {
            return Err(not_ours(format!(
                "written by a newer hexacal (schema {version}; this one knows schemas up to {SCHEMA_VERSION}): update hexacal to read it (the file is left as it is)"
            )));
        }
        if !write {
            if version < SCHEMA_VERSION && !fresh {
                return Err(not_ours(format!(
                    "schema {version}, older than this hexacal's {SCHEMA_VERSION}: record into it once (calibrate --record) to bring it up to date"
                )));
            }
            return self
                .conn
                .execute_batch("PRAGMA foreign_keys = ON;")
                .map_err(|e| self.err(e));
        }
        // WAL persists in the file: readers and one writer at a time, never a torn record.
        // Switching to it needs the file alone, and SQLite says busy at once rather than wait.
        retry_busy(|| {
            self.conn
                .query_row("PRAGMA journal_mode = WAL", [], |r| r.get::<_, String>(0))
        })
        .map_err(|e| self.err(e))?;
        self.conn
            .execute_batch("PRAGMA foreign_keys = ON;")
            .map_err(|e| self.err(e))?;
        let file = self.file.clone();
        // Two processes making one file: the second waits for the first's schema.
        let tx = immediate(&self.conn).map_err(|e| sql_error(&file, e))?;
        // Read again inside the transaction: another process may have migrated meanwhile.
        let version: i32 = tx
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(|e| sql_error(&file, e))?;
        for (from, sql) in MIGRATIONS.iter().enumerate().skip(version as usize) {
            tx.execute_batch(sql).map_err(|e| sql_error(&file, e))?;
            tx.execute_batch(&format!(
                "PRAGMA user_version = {}; PRAGMA application_id = {APPLICATION_ID};",
                from + 1
            ))
            .map_err(|e| sql_error(&file, e))?;
        }
        tx.commit().map_err(|e| sql_error(&file, e))
    }

    fn load(&self, id: i64) -> Result<Option<Record>, HistoryError> {
        let head = self
            .conn
            .query_row(
                "SELECT recorded_at, machine, serial, date, kind, scheme, plan, correlation, \
                 compensation_sha256, hexacal, note FROM records WHERE id = ?1",
                [id],
                |r| {
                    Ok((
                        r.get::<_, String>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                        r.get::<_, String>(3)?,
                        r.get::<_, String>(4)?,
                        r.get::<_, String>(5)?,
                        r.get::<_, String>(6)?,
                        r.get::<_, String>(7)?,
                        r.get::<_, Option<String>>(8)?,
                        r.get::<_, String>(9)?,
                        r.get::<_, String>(10)?,
                    ))
                },
            )
            .optional()
            .map_err(|e| self.err(e))?;
        let Some((
            recorded_at,
            machine,
            serial,
            date,
            kind,
            scheme,
            plan,
            corr,
            comp,
            hexacal,
            note,
        )) = head
        else {
            return Ok(None);
        };
        let kind = Kind::parse(&kind).ok_or_else(|| HistoryError {
            file: self.file.clone(),
            message: format!("record {id}: kind {kind:?} is none this hexacal knows"),
        })?;
        let correlation: Vec<Vec<f64>> = serde_json::from_str(&corr).map_err(|e| HistoryError {
            file: self.file.clone(),
            message: format!("record {id}: correlation: {e}"),
        })?;
        let rows = |sql: &str| -> Result<Vec<(String, f64, Option<f64>)>, HistoryError> {
            let mut st = self.conn.prepare(sql).map_err(|e| self.err(e))?;
            st.query_map([id], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
                .and_then(|rows| rows.collect())
                .map_err(|e| self.err(e))
        };
        let parameters = rows(
            "SELECT name, value_um, std_um FROM parameters WHERE record_id = ?1 ORDER BY position",
        )?
        .into_iter()
        .map(|(name, value_um, std)| Parameter {
            name,
            value_um,
            std_um: std.unwrap_or(f64::NAN),
        })
        .collect();
        let figures =
            rows("SELECT name, value, NULL FROM figures WHERE record_id = ?1 ORDER BY position")?
                .into_iter()
                .map(|(n, v, _)| (n, v))
                .collect();
        let sources = {
            let mut st = self
                .conn
                .prepare("SELECT file, sha256 FROM sources WHERE record_id = ?1 ORDER BY rowid")
                .map_err(|e| self.err(e))?;
            st.query_map([id], |r| {
                Ok(InputFile {
                    file: r.get(0)?,
                    sha256: r.get(1)?,
                })
            })
            .and_then(|rows| rows.collect())
            .map_err(|e| self.err(e))?
        };
        Ok(Some(Record {
            id,
            recorded_at,
            data: NewRecord {
                machine,
                serial,
                date,
                kind,
                scheme,
                plan,
                sources,
                parameters,
                correlation,
                figures,
                compensation_sha256: comp,
                hexacal,
                note,
            },
        }))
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

/// Now, UTC, RFC 3339 to the second.
fn utc_now() -> String {
    let secs = web_time::SystemTime::now()
        .duration_since(web_time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let day = crate::input::utc_date(secs);
    let s = secs % 86_400;
    format!("{day}T{:02}:{:02}:{:02}Z", s / 3600, s / 60 % 60, s % 60)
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
