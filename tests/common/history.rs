//! Helpers of the machine-history tests: the `sqlite3` tool, a command's JSON, a record.

use std::path::Path;
use std::process::Command;

use hexacal::history::{Kind, NewRecord};
use serde_json::Value;

/// `hexacal args` in `dir`, its standard output read as JSON.
pub fn json(args: &[&str], dir: &Path) -> Value {
    serde_json::from_str(&super::hexacal_ok(args, dir)).expect("JSON")
}

/// `sqlite3 file sql`, its output.
pub fn sqlite3(file: &Path, sql: &str) -> String {
    let out = Command::new("sqlite3")
        .arg(file)
        .arg(sql)
        .output()
        .expect("sqlite3 must be installed (Debian's sqlite3; .ci/run installs it)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A small calibration record of machine `m`, its one source named by `n`.
pub fn a_record(n: usize) -> NewRecord {
    NewRecord {
        machine: "m".into(),
        serial: String::new(),
        date: "2026-12-20".into(),
        kind: Kind::Calibration,
        scheme: "proposed".into(),
        plan: "table2".into(),
        sources: vec![hexacal::input::InputFile {
            file: format!("t{n}.csv"),
            sha256: format!("{n:064x}"),
        }],
        parameters: vec![hexacal::history::Parameter {
            name: "dL1".into(),
            value_um: n as f64,
            std_um: 1.0,
        }],
        correlation: vec![vec![1.0]],
        figures: vec![("rms_um".into(), 0.5)],
        compensation_sha256: None,
        hexacal: "test".into(),
        note: String::new(),
    }
}
