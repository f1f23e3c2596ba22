//! The round trip of a compensation: simulate the machine → calibrate → export the identified
//! model as a machine file → simulate the same machine with its controller running that model
//! → verify. The after-measurement's figures are what the identified model predicted for them
//! (the residual of the fit), and what the Section IV evaluation of the same model gives,
//! within the noise; the centre deviation falls by an order of magnitude.

mod common;

use common::hexacal_ok;

#[test]
fn simulate_calibrate_export_remeasure_and_verify() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    hexacal_ok(&["simulate", "--out", "before"], d);
    hexacal_ok(
        &[
            "calibrate",
            "before",
            "--no-validation",
            "--save",
            "id.toml",
        ],
        d,
    );
    hexacal_ok(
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
    hexacal_ok(
        &["simulate", "--controller", "model.toml", "--out", "after"],
        d,
    );
    let v: serde_json::Value = serde_json::from_str(&hexacal_ok(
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
    let e: serde_json::Value = serde_json::from_str(&hexacal_ok(
        &["evaluate", "--params", "id.toml", "--json"],
        d,
    ))
    .expect("json");
    // Two measurements of the same compensated machine with independent draws of the noise
    // (σ 0.3 µm) and of the holders' seating in their bores (mean 1.0 µm short, 3.2 µm long):
    // each position within three times the long holder's repeatability, and the means over
    // the positions (what Table III quotes) within it.
    let mut sums = [[0.0f64; 2]; 2];
    let positions = e["positions"].as_array().expect("positions");
    for p in positions {
        let test = p["test"].as_str().expect("test");
        let row = rows.iter().find(|r| r["test"] == test).expect("row");
        for (k, key) in ["circularity_um", "center_deviation_um"].iter().enumerate() {
            let evaluated = p[*key].as_f64().expect("value");
            let after = f(row, "after", key);
            assert!(
                (after - evaluated).abs() < 9.6,
                "{test}: {key} after {after} vs evaluation {evaluated}"
            );
            sums[k][0] += after;
            sums[k][1] += evaluated;
        }
    }
    for (k, key) in ["circularity", "centre deviation"].iter().enumerate() {
        let n = positions.len() as f64;
        let (after, evaluated) = (sums[k][0] / n, sums[k][1] / n);
        assert!(
            (after - evaluated).abs() < 3.2,
            "mean {key}: after {after} vs evaluation {evaluated}"
        );
    }
}

/// The after-measurement is judged against the prediction by the set-up's own scatter. A
/// remeasurement with its own draws of the holders' seating and the moving ball's mounting
/// (another seed) is within the noise at most tests (95 % each); one on a machine with an
/// error the model does not hold (a strut 30 µm longer since the calibration) is not.
#[test]
fn verify_judges_the_after_measurement_by_the_noise_of_the_set_up() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let scenario = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/default.toml"),
    )
    .expect("scenario");
    let reseeded = scenario.replacen("seed = 20061", "seed = 777", 1);
    assert_ne!(reseeded, scenario);
    std::fs::write(d.join("again.toml"), &reseeded).expect("write");
    hexacal_ok(&["simulate", "--out", "before"], d);
    hexacal_ok(
        &[
            "calibrate",
            "before",
            "--no-validation",
            "--save",
            "id.toml",
        ],
        d,
    );
    let verdict = |after: &str| -> (u64, u64, String) {
        let out = hexacal_ok(
            &[
                "verify", "--before", "before", "--after", after, "--params", "id.toml", "--json",
            ],
            d,
        );
        let v: serde_json::Value = serde_json::from_str(&out).expect("json");
        let w = &v["within_noise"];
        (
            w[0].as_u64().expect("n"),
            w[1].as_u64().expect("m"),
            hexacal_ok(
                &[
                    "verify", "--before", "before", "--after", after, "--params", "id.toml",
                ],
                d,
            ),
        )
    };
    hexacal_ok(
        &[
            "simulate",
            "--controller",
            "id.toml",
            "--scenario",
            "again.toml",
            "--out",
            "after",
        ],
        d,
    );
    let (n, m, text) = verdict("after");
    assert_eq!(m, 15, "{text}");
    assert!(n >= 12, "{n} of {m} within the noise:\n{text}");
    assert!(text.contains("within the noise: "), "{text}");
    // The same machine, but strut 1 is 30 µm longer than when it was calibrated.
    let grown = reseeded.replacen("dL_um = [103.7,", "dL_um = [133.7,", 1);
    assert_ne!(grown, reseeded);
    std::fs::write(d.join("grown.toml"), grown).expect("write");
    hexacal_ok(
        &[
            "simulate",
            "--controller",
            "id.toml",
            "--scenario",
            "grown.toml",
            "--out",
            "grown",
        ],
        d,
    );
    let (n, m, text) = verdict("grown");
    assert!(
        n + 5 <= m,
        "{n} of {m} within the noise with a grown strut:\n{text}"
    );
    assert!(text.contains("beyond the noise"), "{text}");
}
