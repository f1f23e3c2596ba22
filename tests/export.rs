//! `hexacal export`: the machine file of the identified model loads as a machine and gives the
//! identified parameters back; JSON and CSV carry them; the provenance (machine, input files
//! with their SHA-256) heads every format; parameters of another machine, a file in the way
//! and an unknown format are refused.

mod common;

use std::path::Path;
use std::process::Command;

use hexacal::model::{KinematicParams, Machine};

fn run(args: &[&str], dir: &Path) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hexacal");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_format_carries_the_identified_model_and_its_provenance() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    common::identification_to_export(d);
    let params = KinematicParams::load(&d.join("id.toml")).expect("params");
    let manifest_hash = hexacal::input::sha256_hex(&d.join("tr/manifest.toml")).expect("hash");
    // The machine file: a model of the built-in machine, the parameters folded in.
    let (ok, _, err) = run(
        &[
            "export", "--params", "id.toml", "--format", "machine", "--out", "m.toml",
        ],
        d,
    );
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(d.join("m.toml")).expect("m");
    assert!(text.contains(&manifest_hash), "{text}");
    let model = Machine::load(&d.join("m.toml")).expect("loads as a machine");
    let back = Machine::builtin()
        .params_of(&model)
        .expect("a model of the machine");
    let (a, b) = (back.to_vector(), params.to_vector());
    assert!((a - b).amax() < 1e-9, "{a} vs {b}");
    // JSON and CSV.
    let (ok, json, _) = run(&["export", "--params", "id.toml", "--format", "json"], d);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(v["machine"], "pm600-like");
    let dl = v["dL_um"][2].as_f64().expect("dL3");
    assert!((dl - params.dl_mm[2] * 1e3).abs() < 1e-9);
    assert!(json.contains(&manifest_hash));
    let (ok, csv, _) = run(&["export", "--params", "id.toml", "--format", "csv"], d);
    assert!(ok);
    let row: Vec<&str> = csv
        .lines()
        .find(|l| l.starts_with("4,"))
        .expect("strut 4")
        .split(',')
        .collect();
    let dq4y: f64 = row[3].parse().expect("dQ4.y");
    assert!((dq4y - params.dq_mm[3][1] * 1e3).abs() < 1e-5);
    // LinuxCNC: the header names the inputs.
    let (ok, hal, _) = run(
        &["export", "--params", "id.toml", "--format", "linuxcnc"],
        d,
    );
    assert!(ok && hal.contains(&manifest_hash) && hal.contains("setp genhexkins.base.5.z"));
}

#[test]
fn another_machines_parameters_a_file_in_the_way_and_unknown_formats_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    std::fs::write(
        d.join("other.toml"),
        "format = \"hexacal-params/1\"\nmachine = \"shop-floor-2\"\ndL_um = [0, 0, 0, 0, 0, 0]\ndQ_um = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]\n",
    )
    .expect("w");
    let (ok, _, err) = run(
        &["export", "--params", "other.toml", "--format", "linuxcnc"],
        d,
    );
    assert!(
        !ok && err.contains("shop-floor-2") && err.contains("--machine"),
        "{err}"
    );
    std::fs::write(d.join("taken.hal"), "keep").expect("w");
    let zero = "format = \"hexacal-params/1\"\ndL_um = [0, 0, 0, 0, 0, 0]\ndQ_um = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]\n";
    std::fs::write(d.join("zero.toml"), zero).expect("w");
    let (ok, _, err) = run(
        &[
            "export",
            "--params",
            "zero.toml",
            "--format",
            "linuxcnc",
            "--out",
            "taken.hal",
        ],
        d,
    );
    assert!(!ok && err.contains("exists"), "{err}");
    assert_eq!(
        std::fs::read_to_string(d.join("taken.hal")).expect("r"),
        "keep"
    );
    let (ok, _, err) = run(&["export", "--params", "zero.toml", "--format", "fanuc"], d);
    assert!(!ok && err.contains("linuxcnc, machine, json, csv"), "{err}");
}

/// The `machine` export, run as the controller (`simulate --controller`'s model: commanded
/// lengths from the exported file for the tool in use), puts the true machine's tool where it
/// was commanded as closely with a 250 mm tool as with the reference tool, and exactly where
/// the identified parameters say; `simulate --controller` takes the file and measures with it
/// what it measures with the parameters themselves.
#[test]
fn the_exported_machine_as_controller_puts_the_true_tool_where_commanded_for_every_tool() {
    use hexacal::measurement::scenario::Scenario;
    use hexacal::model::StrutModel;
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    common::identification_to_export(d);
    let (ok, _, err) = run(
        &[
            "export", "--params", "id.toml", "--format", "machine", "--out", "m.toml",
        ],
        d,
    );
    assert!(ok, "{err}");
    let nominal = Machine::builtin();
    let exported = Machine::load(&d.join("m.toml")).expect("exported machine");
    let identified = KinematicParams::load(&d.join("id.toml")).expect("params");
    let scenario = Scenario::builtin();
    let reference = nominal.workspace.reference_tool_mm;
    let mut worst = Vec::new();
    for tool in [reference, 250.0] {
        let controller = StrutModel::new(&exported, tool, &KinematicParams::zero());
        let by_params = StrutModel::new(&nominal, tool, &identified);
        let truth = StrutModel::real(&nominal, tool, &scenario.truth, &scenario.platform_errors);
        let mut w: f64 = 0.0;
        for p in common::REFERENCE_TOOL_POSES {
            let pose = common::for_longer_tool(p, tool - reference);
            let lengths = controller.command(&pose);
            let expected = by_params.command(&pose);
            for i in 0..6 {
                assert!(
                    (lengths[i] - expected[i]).abs() < 1e-6,
                    "tool {tool}: strut {i}"
                );
            }
            let tip = truth
                .realise(&lengths, &pose)
                .expect("reached")
                .pose
                .position;
            w = w.max((tip - pose.position).norm());
        }
        worst.push(w);
    }
    assert!(worst[0] < 0.5, "reference tool: {:.1} µm", worst[0] * 1e3);
    assert!(
        worst[1] <= 1.2 * worst[0],
        "250 mm tool {:.1} µm against {:.1} µm",
        worst[1] * 1e3,
        worst[0] * 1e3
    );
    // The CLI takes the file as the controller and measures what the parameters give.
    for (controller, out) in [("m.toml", "by-file"), ("id.toml", "by-params")] {
        let (ok, _, err) = run(
            &[
                "simulate",
                "--out",
                out,
                "--samples",
                "90",
                "--controller",
                controller,
            ],
            d,
        );
        assert!(ok, "{err}");
    }
    for t in ["k", "o"] {
        let read = |dir: &str| -> Vec<f64> {
            let text =
                std::fs::read_to_string(d.join(dir).join(format!("{t}-ccw.csv"))).expect("trace");
            text.lines()
                .filter_map(|l| l.split(',').nth(1)?.trim().parse().ok())
                .collect()
        };
        let (a, b) = (read("by-file"), read("by-params"));
        assert!(!a.is_empty() && a.len() == b.len());
        // The same readings, to the bar's 0.1 µm resolution (a nanometre's difference in a
        // command may tip one reading into the next step).
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 0.1 + 1e-6, "test {t}: {x} vs {y} µm");
        }
    }
}
