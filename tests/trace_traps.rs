//! A trace folder that would be read in a way its author did not mean is refused, naming the
//! file and the field: each trap here was found by reading folders as a careless user writes
//! them (CW angles counted clockwise, another machine, units, entries twice, paths outside).

use std::path::Path;
use std::process::Command;

fn hexacal(args: &[&str], dir: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hexacal");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh folder of simulated Proposed traces, 36 samples a circle.
fn traces(dir: &Path) -> std::path::PathBuf {
    let (code, err) = hexacal(&["simulate", "--out", "tr", "--samples", "36"], dir);
    assert_eq!(code, 0, "{err}");
    dir.join("tr")
}

fn refused(dir: &Path, args: &[&str], fragments: &[&str]) {
    let (code, err) = hexacal(args, dir);
    assert_ne!(code, 0, "{args:?} was accepted");
    assert!(!err.contains("panicked"), "{err}");
    for f in fragments {
        assert!(err.contains(f), "expected `{f}` in: {err}");
    }
}

fn rewrite_csv(path: &Path, f: impl Fn(f64, f64) -> (f64, f64)) {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut out = String::from("angle_deg,deviation_um\n");
    for line in text.lines().skip(1) {
        let mut it = line.split(',').map(|v| v.parse::<f64>().expect("number"));
        let (a, d) = (it.next().expect("a"), it.next().expect("d"));
        let (a, d) = f(a, d);
        out.push_str(&format!("{a},{d}\n"));
    }
    std::fs::write(path, out).expect("write");
}

fn edit_manifest(tr: &Path, from: &str, to: &str) {
    let path = tr.join("manifest.toml");
    let text = std::fs::read_to_string(&path).expect("manifest");
    assert!(text.contains(from), "{from} not in the manifest");
    std::fs::write(&path, text.replacen(from, to, 1)).expect("write");
}

#[test]
fn the_untouched_folder_is_accepted() {
    let dir = tempfile::tempdir().expect("tmp");
    traces(dir.path());
    let (code, err) = hexacal(&["calibrate", "tr"], dir.path());
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_cw_trace_counted_clockwise_is_refused_with_the_convention() {
    let dir = tempfile::tempdir().expect("tmp");
    let tr = traces(dir.path());
    // Its angles now run 0, 10, 20, …: counted clockwise, as some instruments write them.
    rewrite_csv(&tr.join("d-cw.csv"), |a, d| ((360.0 - a) % 360.0, d));
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &[
            "d-cw.csv:3:1",
            "increase",
            "counter-clockwise from +X",
            "CW trace's angles decrease",
        ],
    );
}

#[test]
fn angles_in_radians_and_deviations_in_mm_or_bar_lengths_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let tr = traces(dir.path());
    let csv = tr.join("d-ccw.csv");
    let original = std::fs::read_to_string(&csv).expect("csv");
    rewrite_csv(&csv, |a, d| (a.to_radians(), d));
    refused(dir.path(), &["calibrate", "tr"], &["d-ccw.csv", "radians"]);
    std::fs::write(&csv, &original).expect("restore");
    rewrite_csv(&csv, |a, d| (a, d * 1e-3));
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["d-ccw.csv", "is this trace in mm?"],
    );
    std::fs::write(&csv, &original).expect("restore");
    // The bar's length in mm, and in µm.
    rewrite_csv(&csv, |a, d| (a, 150.0 + d * 1e-3));
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["d-ccw.csv", "not the bar length in mm"],
    );
    std::fs::write(&csv, &original).expect("restore");
    rewrite_csv(&csv, |a, d| (a, 150_000.0 + d));
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["d-ccw.csv:2:2", "ball bar's range"],
    );
    // The whole folder in mm.
    for entry in std::fs::read_dir(&tr).expect("dir") {
        let p = entry.expect("entry").path();
        if p.extension().is_some_and(|e| e == "csv") && p != csv {
            rewrite_csv(&p, |a, d| (a, d * 1e-3));
        }
    }
    std::fs::write(&csv, &original).expect("restore");
    rewrite_csv(&csv, |a, d| (a, d * 1e-3));
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["are the deviations in mm?"],
    );
}

#[test]
fn another_machines_folder_needs_that_machine() {
    let dir = tempfile::tempdir().expect("tmp");
    let tr = traces(dir.path());
    edit_manifest(
        &tr,
        "machine = \"pm600-like\"",
        "machine = \"shop-floor-2\"",
    );
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &[
            "manifest.toml",
            "\"shop-floor-2\"",
            "\"pm600-like\"",
            "--machine",
        ],
    );
}

#[test]
fn unknown_tests_repeated_entries_and_paths_outside_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let tr = traces(dir.path());
    let manifest = std::fs::read_to_string(tr.join("manifest.toml")).expect("m");
    edit_manifest(&tr, "test = \"d\"", "test = \"z\"");
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["manifest.toml", "\"z\" is not a test of plan \"table2\""],
    );
    std::fs::write(tr.join("manifest.toml"), &manifest).expect("restore");
    edit_manifest(&tr, "test = \"e\"", "test = \"d\"");
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["test d ccw is listed twice"],
    );
    std::fs::write(tr.join("manifest.toml"), &manifest).expect("restore");
    edit_manifest(&tr, "file = \"e-ccw.csv\"", "file = \"d-ccw.csv\"");
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["\"d-ccw.csv\" is listed twice"],
    );
    std::fs::write(tr.join("manifest.toml"), &manifest).expect("restore");
    std::fs::copy(tr.join("d-ccw.csv"), dir.path().join("x.csv")).expect("copy");
    edit_manifest(&tr, "file = \"d-ccw.csv\"", "file = \"../x.csv\"");
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["../x.csv", "inside the trace folder"],
    );
}

#[test]
fn the_fixed_ball_is_required_for_proposed_only() {
    let dir = tempfile::tempdir().expect("tmp");
    let tr = traces(dir.path());
    let path = tr.join("manifest.toml");
    let text = std::fs::read_to_string(&path).expect("m");
    let without: String = text
        .lines()
        .filter(|l| !l.starts_with("fixed_ball_mm"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&path, &without).expect("w");
    refused(
        dir.path(),
        &["calibrate", "tr"],
        &["fixed_ball_mm", "Proposed"],
    );
    std::fs::write(
        &path,
        without.replacen("scheme = \"proposed\"", "scheme = \"conv-b\"", 1),
    )
    .expect("w");
    let (code, err) = hexacal(&["calibrate", "tr"], dir.path());
    assert_eq!(code, 0, "{err}");
}
