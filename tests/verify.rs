//! The round trip of a compensation: simulate the machine → calibrate → export the identified
//! model as a machine file → simulate the same machine with its controller running that model
//! → verify. The after-measurement's figures are what the identified model predicted for them
//! (the residual of the fit), and what the Section IV evaluation of the same model gives,
//! within the noise; the centre deviation falls by an order of magnitude.

use std::path::Path;
use std::process::Command;

fn hexacal(args: &[&str], dir: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hexacal");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn simulate_calibrate_export_remeasure_and_verify() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    hexacal(&["simulate", "--out", "before"], d);
    hexacal(
        &[
            "calibrate",
            "before",
            "--no-validation",
            "--save",
            "id.toml",
        ],
        d,
    );
    hexacal(
        &[
            "export",
            "--params",
            "id.toml",
            "--format",
            "machine",
            "--out",
            "model.toml",
        ],
        d,
    );
    hexacal(
        &["simulate", "--controller", "model.toml", "--out", "after"],
        d,
    );
    let v: serde_json::Value = serde_json::from_str(&hexacal(
        &[
            "verify", "--before", "before", "--after", "after", "--params", "id.toml", "--json",
        ],
        d,
    ))
    .expect("json");
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 15);
    let f = |row: &serde_json::Value, side: &str, key: &str| {
        row[side][key]
            .as_f64()
            .unwrap_or_else(|| panic!("{side}.{key} in {row}"))
    };
    for row in rows {
        for key in ["circularity_um", "center_deviation_um"] {
            let (after, predicted) = (f(row, "after", key), f(row, "predicted", key));
            assert!(
                (after - predicted).abs() < 0.5,
                "{}: {key} {after} vs {predicted}",
                row["test"]
            );
        }
    }
    let mean = |k: &str, i: usize| v[k][i].as_f64().expect("mean");
    assert!(
        mean("mean_center_deviation_um", 1) < mean("mean_center_deviation_um", 0) / 10.0,
        "{v}"
    );
    // The Section IV evaluation of the same model, with the same scenario.
    let e: serde_json::Value =
        serde_json::from_str(&hexacal(&["evaluate", "--params", "id.toml", "--json"], d))
            .expect("json");
    for p in e["positions"].as_array().expect("positions") {
        let test = p["test"].as_str().expect("test");
        let row = rows.iter().find(|r| r["test"] == test).expect("row");
        for (key, ours) in [
            ("circularity_um", "circularity_um"),
            ("center_deviation_um", "center_deviation_um"),
        ] {
            let evaluated = p[key].as_f64().expect("value");
            let after = f(row, "after", ours);
            // Two measurements with independent noise and jig draws (σ 0.3 µm and 1–3 µm).
            assert!(
                (after - evaluated).abs() < 4.0,
                "{test}: {key} after {after} vs evaluation {evaluated}"
            );
        }
    }
}
