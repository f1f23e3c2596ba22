//! The history file's schema: its versions, each migration, and the check that a file is a
//! hexacal history this binary can read before anything is written to it.

use super::{HistoryError, SqliteStore, immediate, retry_busy, sql_error};

/// `PRAGMA application_id` of a hexacal history: "HXCL".
pub const APPLICATION_ID: i32 = 0x4858_434C;
/// The schema this hexacal writes and the newest it reads.
pub const SCHEMA_VERSION: i32 = 2;

/// Migration `i` takes the schema from version `i` to `i + 1`.
const MIGRATIONS: [&str; SCHEMA_VERSION as usize] = [
    "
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
",
    // 2: the compensations exported from a calibration, several per record (one per format
    // or tool), each by its hash and its parameter file's; and the sources found by their
    // record without reading them all (a listing of 500 records took 200 ms without).
    "
CREATE INDEX sources_by_record ON sources (record_id);
CREATE TABLE exports (
    record_id INTEGER NOT NULL REFERENCES records (id) ON DELETE CASCADE,
    exported_at TEXT NOT NULL,
    format TEXT NOT NULL,
    file TEXT NOT NULL DEFAULT '',
    sha256 TEXT NOT NULL,
    params_sha256 TEXT NOT NULL,
    UNIQUE (record_id, sha256)
);
",
];

impl SqliteStore {
    /// Checks that the file is a hexacal history this binary can read, and (when `write`)
    /// brings a new or older one to [`SCHEMA_VERSION`].
    pub(super) fn check_and_migrate(&mut self, write: bool) -> Result<(), HistoryError> {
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
        // An older schema is brought forward even to be read (a migration only adds), unless
        // the file may not be written.
        let older = !fresh && version < SCHEMA_VERSION;
        if older && self.read_only {
            return Err(not_ours(format!(
                "schema {version}, older than this hexacal's {SCHEMA_VERSION}, and the file is read-only: make it writable once so that it is brought up to date"
            )));
        }
        if !write && !older {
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
}
