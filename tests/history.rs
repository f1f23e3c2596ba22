//! The machine history: calibrations recorded from the command line into one SQLite file,
//! listed, compared in units of their combined σ and trended; the same data not recorded
//! twice; two writers at once both landing; the file read by the `sqlite3` tool with the
//! documented schema; a foreign, corrupt or newer file refused, named, and left as it was.

mod common;

use std::path::Path;
use std::process::Command;

use common::history::{a_record, json, sqlite3};
use common::{fails_with, hexacal_ok};
use hexacal::history::sqlite::SqliteStore;
use hexacal::history::{Added, Store};
use serde_json::Value;

/// Simulated Proposed traces of the built-in study in `dir/a`, and in `dir/b` of a scenario
/// where strut 3 is 60 µm longer (and the set-up errors and noise drawn anew).
fn two_measurements(dir: &Path) {
    let crash = hexacal::measurement::scenario::BUILTIN_SCENARIO_TOML
        .replace(
            "dL_um = [103.7, 197.2, 63.9",
            "dL_um = [103.7, 197.2, 123.9",
        )
        .replace("seed = 20061", "seed = 777")
        .replace("name = \"default\"", "name = \"after-crash\"");
    assert!(crash.contains("123.9") && crash.contains("seed = 777"));
    std::fs::write(dir.join("crash.toml"), crash).expect("write");
    hexacal_ok(&["simulate", "--out", "a"], dir);
    hexacal_ok(&["simulate", "--scenario", "crash.toml", "--out", "b"], dir);
}

#[test]
fn two_calibrations_are_recorded_listed_compared_and_read_by_sqlite3() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    two_measurements(d);
    let rec = |traces: &str, note: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_hexacal"))
            .args(["calibrate", traces, "--no-validation", "--record"])
            .args(["--history", "h.sqlite", "--serial", "SN-7", "--note", note])
            .current_dir(d)
            .output()
            .expect("run");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    assert!(rec("a", "installation").contains("recorded as 1"));
    assert!(rec("b", "after the crash").contains("recorded as 2"));
    // The same data again: recognised by their hashes.
    assert!(rec("a", "again").contains("already recorded as 1"));

    let list = json(&["history", "--history", "h.sqlite", "--json"], d);
    let records = list.as_array().expect("records");
    assert_eq!(records.len(), 2);
    assert_eq!(records[0]["note"], "installation");
    assert_eq!(records[1]["note"], "after the crash");
    for r in records {
        assert_eq!(r["machine"], "pm600-like");
        assert_eq!(r["serial"], "SN-7");
        assert_eq!(r["kind"], "calibration");
        assert_eq!(r["parameters"].as_array().map(Vec::len), Some(24));
        assert!(r["sources"].as_array().is_some_and(|s| s.len() > 10));
    }

    // Only strut 3's reference length changed, by 60 µm: only dL3 is significant.
    let c = json(
        &[
            "history",
            "compare",
            "1",
            "2",
            "--history",
            "h.sqlite",
            "--json",
        ],
        d,
    );
    let changes = c["changes"].as_array().expect("changes");
    assert_eq!(changes.len(), 24);
    let significant: Vec<&str> = changes
        .iter()
        .filter(|c| c["significant"] == Value::Bool(true))
        .filter_map(|c| c["name"].as_str())
        .collect();
    assert_eq!(significant, ["dL3"]);
    let dl3 = changes.iter().find(|c| c["name"] == "dL3").expect("dL3");
    let delta = dl3["delta_um"].as_f64().expect("delta");
    let sigma = dl3["sigma_um"].as_f64().expect("sigma");
    assert!((delta - 60.0).abs() < 4.0 * sigma, "{delta} ± {sigma}");
    let text = hexacal_ok(
        &["history", "compare", "1", "2", "--history", "h.sqlite"],
        d,
    );
    assert!(text.contains("significant changes: dL3"), "{text}");

    // The trend: every parameter and figure over both records.
    let t = json(
        &[
            "history",
            "trend",
            "--machine",
            "pm600-like",
            "--history",
            "h.sqlite",
            "--json",
        ],
        d,
    );
    let series = t.as_array().expect("series");
    let s = series.iter().find(|s| s["name"] == "dL3").expect("dL3");
    assert_eq!(s["points"].as_array().map(Vec::len), Some(2));
    assert!(series.iter().any(|s| s["name"] == "rms_um"));

    // The file as the sqlite3 tool sees it: the documented schema and the same figures.
    let file = d.join("h.sqlite");
    assert_eq!(
        sqlite3(&file, "PRAGMA user_version; PRAGMA application_id;").trim(),
        format!(
            "{}\n{}",
            hexacal::history::sqlite::SCHEMA_VERSION,
            hexacal::history::sqlite::APPLICATION_ID
        )
    );
    assert_eq!(
        sqlite3(&file, ".tables")
            .split_whitespace()
            .collect::<Vec<_>>(),
        ["exports", "figures", "parameters", "records", "sources"]
    );
    let dl3_after: f64 = sqlite3(
        &file,
        "SELECT value_um FROM parameters WHERE record_id = 2 AND name = 'dL3';",
    )
    .trim()
    .parse()
    .expect("a number");
    let from_json = records[1]["parameters"]
        .as_array()
        .and_then(|p| p.iter().find(|p| p["name"] == "dL3"))
        .and_then(|p| p["value_um"].as_f64())
        .expect("dL3");
    assert!((dl3_after - from_json).abs() < 1e-9);

    // The report of this machine gets its history: the calibrations side by side, and the
    // last two compared.
    hexacal_ok(
        &[
            "report",
            "--history",
            "h.sqlite",
            "--out",
            "r.html",
            "--cpu",
        ],
        d,
    );
    let html = std::fs::read_to_string(d.join("r.html")).expect("report");
    assert!(html.contains("<h2>Machine history</h2>"));
    assert!(html.contains("2 records of this machine"));
    assert!(
        html.contains("changed beyond 3σ of the two calibrations combined: dL3 ("),
        "the report's comparison"
    );

    // A verification and an import are records too: the verification with its figures and
    // the hash of the parameters the controller ran.
    hexacal_ok(
        &["calibrate", "a", "--no-validation", "--save", "id.toml"],
        d,
    );
    hexacal_ok(
        &[
            "verify",
            "--before",
            "a",
            "--after",
            "b",
            "--params",
            "id.toml",
            "--record",
            "--history",
            "h.sqlite",
        ],
        d,
    );
    hexacal_ok(&["simulate", "--raw-capture", "--out", "raw"], d);
    for _ in 0..2 {
        hexacal_ok(
            &[
                "import",
                "raw",
                "--out",
                "imported",
                "--record",
                "--history",
                "h.sqlite",
            ],
            d,
        );
        std::fs::remove_dir_all(d.join("imported")).expect("rm");
    }
    let list = json(&["history", "--history", "h.sqlite", "--json"], d);
    let kinds: Vec<&str> = list
        .as_array()
        .expect("records")
        .iter()
        .filter_map(|r| r["kind"].as_str())
        .collect();
    assert_eq!(
        kinds,
        ["calibration", "calibration", "verification", "import"]
    );
    let verification = &list[2];
    let sha = hexacal::input::sha256_hex(&d.join("id.toml")).expect("sha");
    // No recorded export was made from id.toml: the listing names the file by its hash.
    let text = hexacal_ok(&["history", "--history", "h.sqlite"], d);
    assert!(
        text.contains(&format!("ran parameters {}…", &sha[..8])),
        "{text}"
    );
    assert_eq!(verification["compensation_sha256"], Value::String(sha));
    let figures = verification["figures"].as_array().expect("figures");
    assert!(
        figures
            .iter()
            .any(|f| f[0] == "mean_centre_deviation_after_um" && f[1].as_f64().is_some())
    );
    // Comparing a verification as a calibration is refused, naming the record.
    fails_with(
        &["history", "compare", "1", "3", "--history", "h.sqlite"],
        d,
        &["h.sqlite", "record 3 is a verification, not a calibration"],
    );

    // A record is removed only by its id.
    fails_with(
        &["history", "remove", "9", "--history", "h.sqlite"],
        d,
        &["h.sqlite", "no record 9", "nothing was removed"],
    );
    hexacal_ok(&["history", "remove", "1", "--history", "h.sqlite"], d);
    let left = json(&["history", "--history", "h.sqlite", "--json"], d);
    let ids: Vec<i64> = left
        .as_array()
        .expect("records")
        .iter()
        .filter_map(|r| r["id"].as_i64())
        .collect();
    assert_eq!(ids, [2, 3, 4]);
}

#[test]
fn two_writers_at_once_both_land_whole() {
    let dir = tempfile::tempdir().expect("tmp");
    // Two processes recording into a history that does not exist yet: both make and migrate
    // it at once (the race is tried on several new files; the last one is kept).
    two_measurements(dir.path());
    let spawn = |traces: &str, file: &Path| {
        Command::new(env!("CARGO_BIN_EXE_hexacal"))
            .args([
                "calibrate",
                traces,
                "--no-validation",
                "--record",
                "--history",
            ])
            .arg(file)
            .current_dir(dir.path())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn")
    };
    let mut file = dir.path().join("h.sqlite");
    for round in 0..6 {
        file = dir.path().join(format!("h{round}.sqlite"));
        let (a, b) = (spawn("a", &file), spawn("b", &file));
        for child in [a, b] {
            let out = child.wait_with_output().expect("wait");
            assert!(
                out.status.success(),
                "round {round}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
    // And two connections writing a hundred records between them, interleaved.
    let writers: Vec<_> = (0..2)
        .map(|w| {
            let file = file.clone();
            std::thread::spawn(move || {
                let mut store = SqliteStore::open(&file).expect("open");
                for i in 0..50 {
                    let added = store.add(&a_record(1000 * (w + 1) + i)).expect("add");
                    assert!(matches!(added, Added::New(_)));
                }
            })
        })
        .collect();
    for w in writers {
        w.join().expect("writer");
    }
    let store = SqliteStore::open_existing(&file).expect("open");
    let all = store.list(None).expect("list");
    assert_eq!(all.len(), 102);
    let mut ids: Vec<i64> = all.iter().map(|r| r.id).collect();
    ids.dedup();
    assert_eq!(ids.len(), 102);
    // Each record whole: its parameter, figure and source are there.
    for r in all.iter().filter(|r| r.data.machine == "m") {
        assert_eq!(r.data.parameters.len(), 1);
        assert_eq!(r.data.figures.len(), 1);
        assert_eq!(r.data.sources.len(), 1);
    }
    assert_eq!(store.list(Some("pm600-like")).expect("list").len(), 2);
}

#[test]
fn a_foreign_corrupt_or_newer_file_is_refused_named_and_left_as_it_was() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    std::fs::write(d.join("notes.txt"), "not a database").expect("write");
    sqlite3(
        &d.join("other.db"),
        "CREATE TABLE t (x); INSERT INTO t VALUES (1);",
    );
    // A real history, then marked as written by a newer hexacal.
    let mut store = SqliteStore::open(&d.join("newer.sqlite")).expect("open");
    store.add(&a_record(1)).expect("add");
    drop(store);
    let newer = hexacal::history::sqlite::SCHEMA_VERSION + 1;
    sqlite3(
        &d.join("newer.sqlite"),
        &format!("PRAGMA user_version = {newer};"),
    );
    let cases = [
        ("notes.txt", "not an SQLite database"),
        ("other.db", "an SQLite database of another program"),
        (
            "newer.sqlite",
            &format!("written by a newer hexacal (schema {newer}"),
        ),
    ];
    for (file, why) in cases {
        let before = std::fs::read(d.join(file)).expect("read");
        fails_with(&["history", "--history", file], d, &[file, why]);
        // Recording into it is refused before any work, and it is left as it was.
        fails_with(
            &["calibrate", "nowhere", "--record", "--history", file],
            d,
            &[file, why],
        );
        assert_eq!(std::fs::read(d.join(file)).expect("read"), before, "{file}");
    }
    fails_with(
        &["history", "--history", "missing.sqlite"],
        d,
        &["missing.sqlite", "no history here yet"],
    );
    assert!(!d.join("missing.sqlite").exists());
    // A report refuses a history it is given that is none, and goes on without one it was
    // not given (the platform's file), saying why.
    fails_with(
        &[
            "report",
            "--history",
            "notes.txt",
            "--out",
            "r.html",
            "--cpu",
        ],
        d,
        &["notes.txt", "not an SQLite database"],
    );
    assert!(!d.join("r.html").exists());
    let data = d.join("data");
    std::fs::create_dir_all(data.join("hexacal")).expect("mkdir");
    std::fs::write(data.join("hexacal/history.sqlite"), "not a database").expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(["report", "--out", "r.html", "--cpu"])
        .env("XDG_DATA_HOME", &data)
        .current_dir(d)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: the report has no history section"),
        "{err}"
    );
    assert!(
        !std::fs::read_to_string(d.join("r.html"))
            .expect("report")
            .contains("Machine history")
    );
    // A folder is no history either.
    fails_with(
        &["history", "--history", "."],
        d,
        &["expected a history file"],
    );
}

#[test]
fn a_history_held_by_another_program_is_waited_for_then_refused_untouched() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let file = d.join("h.sqlite");
    SqliteStore::open(&file)
        .and_then(|mut s| s.add(&a_record(1)))
        .expect("a history");
    hexacal_ok(&["simulate", "--out", "a"], d);
    // Another program holds the file's write lock for longer than a writer waits.
    let holder = rusqlite::Connection::open(&file).expect("open");
    holder.execute_batch("BEGIN EXCLUSIVE;").expect("lock");
    fails_with(
        &[
            "calibrate",
            "a",
            "--no-validation",
            "--record",
            "--history",
            "h.sqlite",
        ],
        d,
        &["h.sqlite", "another program holds it; nothing was written"],
    );
    holder.execute_batch("ROLLBACK;").expect("unlock");
    drop(holder);
    let store = SqliteStore::open_existing(&file).expect("open");
    assert_eq!(store.list(None).expect("list").len(), 1);
}
