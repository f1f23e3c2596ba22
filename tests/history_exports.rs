//! The machine history over a compensation's life: an export recorded (by its SHA-256) with
//! the calibration its parameter file came from, and a verification of that parameter file
//! tied back to it; a history written by an older hexacal (schema 1) brought forward with its
//! records; a read-only history read and never written.

mod common;

use std::path::Path;

use common::history::{json, sqlite3};
use common::{fails_with, hexacal, hexacal_ok};
use serde_json::Value;

fn sha(path: &Path) -> String {
    hexacal::input::sha256_hex(path).expect("sha")
}

/// `hexacal args` succeeding, its standard error (where the commands say what they recorded).
fn said(args: &[&str], dir: &Path) -> String {
    let (code, _, err) = hexacal(args, dir);
    assert_eq!(code, 0, "{args:?}: {err}");
    err
}

const H: [&str; 2] = ["--history", "h.sqlite"];

fn with_history<'a>(args: &[&'a str]) -> Vec<&'a str> {
    args.iter().copied().chain(H).collect()
}

#[test]
fn an_export_is_recorded_with_its_calibration_and_its_verification_names_it() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    hexacal_ok(&["simulate", "--out", "a", "--samples", "90"], d);
    let export = ["export", "--params", "id.toml", "--format", "linuxcnc"];
    let calibrate = ["calibrate", "a", "--no-validation", "--save", "id.toml"];
    hexacal_ok(&calibrate, d);
    // No history yet: the export is refused before anything is written.
    let mut args = with_history(&export);
    args.extend(["--out", "x.hal", "--record"]);
    fails_with(&args, d, &["h.sqlite", "no history here yet"]);
    assert!(!d.join("x.hal").exists());
    // A history without this calibration: refused the same way.
    hexacal_ok(&["simulate", "--out", "other", "--samples", "120"], d);
    said(
        &with_history(&["calibrate", "other", "--no-validation", "--record"]),
        d,
    );
    fails_with(
        &args,
        d,
        &[
            "h.sqlite",
            "no calibration of pm600-like was recorded from the data id.toml",
        ],
    );
    assert!(!d.join("x.hal").exists());

    // The calibration recorded; the export then lands with it.
    std::fs::remove_file(d.join("id.toml")).expect("rm");
    let mut rec = with_history(&calibrate);
    rec.extend(["--record", "--serial", "SN-7"]);
    assert!(said(&rec, d).contains("recorded as 2"));
    let mut with_serial = args.clone();
    with_serial.extend(["--serial", "SN-7"]);
    assert!(said(&args, d).contains("recorded with calibration 2 in h.sqlite"));
    // The same output again (to standard output this time) is not recorded twice; another
    // format is a second export.
    let again = said(&[with_history(&export), vec!["--record"]].concat(), d);
    assert!(
        again.contains("already recorded with calibration 2"),
        "{again}"
    );
    let mut machine = with_history(&[
        "export", "--params", "id.toml", "--format", "machine", "--out", "m.toml",
    ]);
    machine.push("--record");
    said(&machine, d);

    let list = json(&with_history(&["history", "--json"]), d);
    let cal = &list[1];
    assert_eq!(cal["id"], 2);
    let exports = cal["exports"].as_array().expect("exports");
    assert_eq!(exports.len(), 2, "{exports:?}");
    assert_eq!(exports[0]["format"], "linuxcnc");
    assert_eq!(exports[0]["sha256"], Value::String(sha(&d.join("x.hal"))));
    assert_eq!(
        exports[0]["params_sha256"],
        Value::String(sha(&d.join("id.toml")))
    );
    assert!(
        exports[0]["file"]
            .as_str()
            .is_some_and(|f| f.ends_with("x.hal") && Path::new(f).is_absolute())
    );
    assert_eq!(exports[1]["format"], "machine");
    assert_eq!(exports[1]["sha256"], Value::String(sha(&d.join("m.toml"))));
    assert_eq!(list[0]["exports"].as_array().map(Vec::len), Some(0));
    // The sqlite3 tool sees the same.
    assert_eq!(
        sqlite3(
            &d.join("h.sqlite"),
            "SELECT record_id, format FROM exports ORDER BY rowid;"
        )
        .trim(),
        "2|linuxcnc\n2|machine"
    );

    // Another tool is another export of the same format (the listing names each format once).
    let mut tool = with_history(&export);
    tool.extend(["--tool", "150", "--out", "x150.hal", "--record"]);
    assert!(said(&tool, d).contains("recorded with calibration 2"));

    // The same data calibrated for a second machine of the name: the export must say which.
    let mut rec8 = with_history(&["calibrate", "a", "--no-validation", "--record"]);
    rec8.extend(["--serial", "SN-8"]);
    assert!(said(&rec8, d).contains("recorded as 3"));
    std::fs::remove_file(d.join("x.hal")).expect("rm");
    fails_with(
        &args,
        d,
        &[
            "calibrations 2, 3 of pm600-like",
            "--serial",
            "\"SN-7\", \"SN-8\"",
        ],
    );
    assert!(!d.join("x.hal").exists());
    assert!(said(&with_serial, d).contains("already recorded with calibration 2"));

    // The controller ran id.toml: its verification names calibration 2 (SN-7's), in the
    // listing and in the report.
    let mut verify = with_history(&[
        "verify", "--before", "a", "--after", "other", "--params", "id.toml", "--record",
    ]);
    verify.extend(["--serial", "SN-7"]);
    said(&verify, d);
    let text = hexacal_ok(&with_history(&["history"]), d);
    let line = |id: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(id))
            .unwrap_or_default()
            .to_string()
    };
    assert!(line("2").contains("exported: linuxcnc, machine"), "{text}");
    assert!(
        !line("2").contains("machine, linuxcnc"),
        "each format once: {text}"
    );
    assert!(line("4").contains("verifies record 2"), "{text}");
    assert!(!line("3").contains("exported"), "{text}");
    hexacal_ok(&with_history(&["report", "--out", "r.html", "--cpu"]), d);
    let html = std::fs::read_to_string(d.join("r.html")).expect("report");
    assert!(html.contains("<td>verifies record 2</td>"));
    assert!(html.contains("<td>exported: linuxcnc, machine</td>"));
    // What the compensation did, as the verification measured it.
    let list = json(&with_history(&["history", "--json"]), d);
    let figure = |name: &str| {
        list[3]["figures"]
            .as_array()
            .and_then(|f| f.iter().find(|f| f[0] == name))
            .and_then(|f| f[1].as_f64())
            .map(hexacal::report::fmt_1m)
            .expect(name)
    };
    let centre = format!(
        "<td>{} → {} ({})</td>",
        figure("mean_centre_deviation_before_um"),
        figure("mean_centre_deviation_after_um"),
        figure("mean_centre_deviation_predicted_um")
    );
    assert!(html.contains("<h3>Verifications: what each compensation did"));
    assert!(html.contains(&centre), "{centre}");

    // A compensation is exported from a calibration, and a parameter file that names no
    // data cannot be tied to one.
    let text = std::fs::read_to_string(d.join("id.toml")).expect("read");
    let cut = text.find("[[inputs]]").expect("the provenance's inputs");
    std::fs::write(d.join("bare.toml"), &text[..cut]).expect("write");
    fails_with(
        &with_history(&[
            "export",
            "--params",
            "bare.toml",
            "--format",
            "json",
            "--record",
            "--out",
            "b.json",
        ]),
        d,
        &["bare.toml", "names no data files", "nothing was written"],
    );
    assert!(!d.join("b.json").exists());
}

/// The schema an older hexacal (schema 1) wrote, as its documentation gave it.
const SCHEMA_1: &str = "
CREATE TABLE records (id INTEGER PRIMARY KEY, recorded_at TEXT NOT NULL, machine TEXT NOT NULL,
    serial TEXT NOT NULL DEFAULT '', date TEXT NOT NULL,
    kind TEXT NOT NULL CHECK (kind IN ('calibration', 'verification', 'import')),
    scheme TEXT NOT NULL, plan TEXT NOT NULL, sources_key TEXT NOT NULL,
    correlation TEXT NOT NULL DEFAULT '[]', compensation_sha256 TEXT, hexacal TEXT NOT NULL,
    note TEXT NOT NULL DEFAULT '', UNIQUE (machine, serial, kind, sources_key));
CREATE INDEX records_by_machine ON records (machine, serial, date);
CREATE TABLE sources (record_id INTEGER NOT NULL REFERENCES records (id) ON DELETE CASCADE,
    file TEXT NOT NULL, sha256 TEXT NOT NULL);
CREATE TABLE parameters (record_id INTEGER NOT NULL REFERENCES records (id) ON DELETE CASCADE,
    position INTEGER NOT NULL, name TEXT NOT NULL, value_um REAL NOT NULL, std_um REAL,
    PRIMARY KEY (record_id, name));
CREATE TABLE figures (record_id INTEGER NOT NULL REFERENCES records (id) ON DELETE CASCADE,
    position INTEGER NOT NULL, name TEXT NOT NULL, value REAL NOT NULL,
    PRIMARY KEY (record_id, name));
INSERT INTO records VALUES (1, '2026-03-01T09:00:00Z', 'pm600-like', 'SN-7', '2026-03-01',
    'calibration', 'proposed', 'table2', 'k1', '[[1.0]]', NULL, '0.9', 'in March');
INSERT INTO sources VALUES (1, '/gone/manifest.toml', 'ab');
INSERT INTO parameters VALUES (1, 0, 'dL1', 101.5, 2.5);
INSERT INTO figures VALUES (1, 0, 'rms_um', 0.8);
PRAGMA application_id = 1213743948;
PRAGMA user_version = 1;
";

#[test]
fn a_history_of_schema_1_is_brought_forward_with_its_records() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    assert_eq!(1_213_743_948, hexacal::history::sqlite::APPLICATION_ID);
    sqlite3(&d.join("old.sqlite"), SCHEMA_1);
    // Read-only, it cannot be brought forward: said, and left as it is.
    let before = std::fs::read(d.join("old.sqlite")).expect("read");
    set_read_only(&d.join("old.sqlite"), true);
    fails_with(
        &["history", "--history", "old.sqlite"],
        d,
        &["old.sqlite", "schema 1, older", "read-only"],
    );
    assert_eq!(std::fs::read(d.join("old.sqlite")).expect("read"), before);
    set_read_only(&d.join("old.sqlite"), false);

    let list = json(&["history", "--history", "old.sqlite", "--json"], d);
    let r = &list[0];
    assert_eq!(r["note"], "in March");
    assert_eq!(r["serial"], "SN-7");
    assert_eq!(r["parameters"][0]["value_um"], 101.5);
    assert_eq!(r["figures"][0][1], 0.8);
    assert_eq!(r["exports"].as_array().map(Vec::len), Some(0));
    assert_eq!(
        sqlite3(&d.join("old.sqlite"), "PRAGMA user_version;").trim(),
        hexacal::history::sqlite::SCHEMA_VERSION.to_string()
    );
    // And it takes new records.
    hexacal_ok(&["simulate", "--out", "a", "--samples", "90"], d);
    said(
        &[
            "calibrate",
            "a",
            "--no-validation",
            "--record",
            "--history",
            "old.sqlite",
        ],
        d,
    );
    let list = json(&["history", "--history", "old.sqlite", "--json"], d);
    assert_eq!(list.as_array().map(Vec::len), Some(2));
}

fn set_read_only(path: &Path, read_only: bool) {
    let mut p = std::fs::metadata(path).expect("stat").permissions();
    p.set_readonly(read_only);
    std::fs::set_permissions(path, p).expect("chmod");
}

#[test]
fn a_read_only_history_is_read_and_never_written() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    hexacal_ok(&["simulate", "--out", "a", "--samples", "90"], d);
    said(
        &with_history(&[
            "calibrate",
            "a",
            "--no-validation",
            "--record",
            "--save",
            "id.toml",
        ]),
        d,
    );
    let file = d.join("h.sqlite");
    set_read_only(&file, true);
    let before = std::fs::read(&file).expect("read");
    // Read: listed, compared with itself, trended.
    let list = json(&with_history(&["history", "--json"]), d);
    assert_eq!(list.as_array().map(Vec::len), Some(1));
    hexacal_ok(
        &with_history(&["history", "trend", "--machine", "pm600-like"]),
        d,
    );
    // Never written, whichever command would write it (permissions honoured even for root).
    let refused = ["h.sqlite", "read-only", "nothing was written"];
    fails_with(
        &with_history(&[
            "calibrate",
            "a",
            "--no-validation",
            "--record",
            "--note",
            "x",
        ]),
        d,
        &refused,
    );
    fails_with(&with_history(&["history", "remove", "1"]), d, &refused);
    fails_with(
        &with_history(&[
            "export", "--params", "id.toml", "--format", "csv", "--record", "--out", "c.csv",
        ]),
        d,
        &refused,
    );
    assert!(!d.join("c.csv").exists());
    assert_eq!(std::fs::read(&file).expect("read"), before);
    set_read_only(&file, false);
    let list = json(&with_history(&["history", "--json"]), d);
    assert_eq!(list[0]["note"], "");
}
