//! The `hexacal` binary end to end: JSON output, files on disk, and clear errors (file, line,
//! field; non-zero exit; nothing overwritten) for bad input.

use std::path::Path;
use std::process::Command;

mod common;

use common::{fails_with, hexacal};

fn asset(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).expect("asset")
}

#[test]
fn reproduce_json_has_the_documented_fields() {
    let dir = tempfile::tempdir().expect("tmp");
    let (code, out, err) = hexacal(&["reproduce", "--json"], dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let schemes = v["schemes"].as_array().expect("schemes");
    let by = |k: &str| schemes.iter().find(|s| s["scheme"] == k).expect(k).clone();
    let p = by("proposed");
    assert_eq!(p["rank"], 23);
    assert!(
        p["blind_directions"][0]
            .as_str()
            .expect("name")
            .starts_with("common Z shift")
    );
    assert_eq!(by("conv-a")["rank"], 18);
    assert_eq!(by("conv-b")["rank"], 18);
    for s in schemes {
        let positions = s["positions"].as_array().expect("positions");
        assert_eq!(positions.len(), 8);
        for pos in positions {
            for key in ["center_deviation_um", "mean_radial_um", "circularity_um"] {
                assert!(pos[key].is_f64(), "{key} in {pos}");
            }
        }
        assert!(s["flatness_um"].is_f64() && s["parallelity_um"].is_f64());
    }
    assert!(
        p["mean_center_deviation_um"].as_f64() < by("conv-a")["mean_center_deviation_um"].as_f64()
    );
}

#[test]
fn simulate_then_calibrate_through_files_recovers_a_noise_free_truth() {
    let dir = tempfile::tempdir().expect("tmp");
    let scenario = "name = \"clean\"\n[truth]\ndL_um = [30, -20, 10, 40, -50, 25]\n\
        dQ_um = [[50, -20, 0], [-30, 60, 10], [20, 20, -20], [-70, 10, 5], [40, -40, 15], [0, 30, -10]]\n";
    std::fs::write(dir.path().join("clean.toml"), scenario).expect("write");
    let (code, _, err) = hexacal(
        &[
            "simulate",
            "--scenario",
            "clean.toml",
            "--out",
            "tr",
            "--samples",
            "72",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(dir.path().join("tr/manifest.toml").exists());
    assert!(dir.path().join("tr/k-cw.csv").exists());
    let (code, out, err) = hexacal(
        &[
            "calibrate",
            "tr",
            "--truth",
            "clean.toml",
            "--json",
            "--save",
            "id.toml",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["rank"], 23);
    // The truth's common Z shift is (0+10-20+5+15-10)/6 = 0, so recovery is exact; the CSV
    // keeps 1e-6 µm, far below the 1 nm bar.
    let err_um = v["observable_error_um"].as_f64().expect("error");
    assert!(err_um < 1e-3, "observable error {err_um} µm");
    // The saved model evaluates; the folder and file are never overwritten.
    let (code, out, err) = hexacal(
        &[
            "evaluate",
            "--scenario",
            "clean.toml",
            "--params",
            "id.toml",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let e: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert!(e["mean_center_deviation_um"].as_f64().expect("cd") < 0.01);
    fails_with(
        &["simulate", "--scenario", "clean.toml", "--out", "tr"],
        dir.path(),
        &["tr", "already"],
    );
    fails_with(
        &["calibrate", "tr", "--save", "id.toml"],
        dir.path(),
        &["id.toml", "exists"],
    );
}

#[test]
fn bad_machine_files_name_the_file_line_and_field() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    fails_with(
        &["reproduce", "--machine", "missing.toml"],
        d,
        &["missing.toml", "cannot read"],
    );
    std::fs::write(
        d.join("broken.toml"),
        "name = \"x\"\nbase_joints_mm = [[1, 2, 3]\n",
    )
    .expect("w");
    fails_with(
        &["reproduce", "--machine", "broken.toml"],
        d,
        &["broken.toml:2:"],
    );
    let machine = asset("assets/machines/pm600-like.toml");
    let five = machine.replacen("    [537.9812, -114.3514, 1300.0000],\n", "", 1);
    std::fs::write(d.join("five.toml"), five).expect("w");
    fails_with(
        &["reproduce", "--machine", "five.toml"],
        d,
        &["five.toml", "base_joints_mm", "expected 6", "found 5"],
    );
    std::fs::write(
        d.join("nan.toml"),
        machine.replace(
            "[133.8261, -148.6290, 200.0000]",
            "[nan, -148.6290, 200.0000]",
        ),
    )
    .expect("w");
    fails_with(
        &["reproduce", "--machine", "nan.toml"],
        d,
        &["nan.toml", "platform_joints_mm[0]", "finite"],
    );
    std::fs::write(
        d.join("short.toml"),
        machine.replace("max_mm = 1300.0", "max_mm = 1000.0"),
    )
    .expect("w");
    fails_with(
        &["reproduce", "--machine", "short.toml"],
        d,
        &["test a", "outside its stroke"],
    );
}

#[test]
fn bad_plans_and_scenarios_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let plan = asset("assets/plans/table2.toml");
    std::fs::write(
        d.join("tilt.toml"),
        plan.replacen("a_deg = 10.0", "a_deg = 40.0", 1),
    )
    .expect("w");
    fails_with(
        &["reproduce", "--plan", "tilt.toml"],
        d,
        &["test b", "A = 40.000°", "25°"],
    );
    std::fs::write(
        d.join("far.toml"),
        plan.replace("xy_mm = [100.0, 100.0]", "xy_mm = [300.0, 300.0]"),
    )
    .expect("w");
    fails_with(
        &["reproduce", "--plan", "far.toml"],
        d,
        &["test b", "beyond the 300 mm radius"],
    );
    std::fs::write(
        d.join("bore.toml"),
        plan.replacen("bore = 4", "bore = 12", 1),
    )
    .expect("w");
    fails_with(
        &["reproduce", "--plan", "bore.toml"],
        d,
        &["bore.toml", "tests[1] (b)", "bore 12"],
    );
    // A plan too small to identify anything: one test, 8 samples, one direction.
    let cut = plan.find("[[tests]]\nname = \"b\"").expect("test b");
    let eval = plan.find("# Section IV").expect("evaluation");
    let one = format!("{}{}", &plan[..cut], &plan[eval..])
        .replace(
            "positions = [\"a\", \"d\", \"f\", \"h\", \"j\", \"k\", \"l\", \"n\"]",
            "positions = [\"a\"]",
        )
        .replace("directions = [\"ccw\", \"cw\"]", "directions = [\"ccw\"]");
    std::fs::write(d.join("one.toml"), one).expect("w");
    fails_with(
        &["reproduce", "--plan", "one.toml", "--samples", "8"],
        d,
        &["8 samples", "24 free parameters", "too few"],
    );
    // Sizes that would exhaust memory or time are refused by the plan, naming the field.
    for (name, from, to, field) in [
        (
            "huge.toml",
            "samples_per_circle = 360",
            "samples_per_circle = 100000000000",
            "samples_per_circle",
        ),
        (
            "slow.toml",
            "feed_mm_per_min = 1000.0",
            "feed_mm_per_min = 1e-300",
            "feed_mm_per_min",
        ),
        (
            "step.toml",
            "step_mm = ",
            "step_mm = 1e-7 #",
            "evaluation.parallelity",
        ),
        (
            "twice.toml",
            "{ number = 2, xy_mm",
            "{ number = 1, xy_mm",
            "bore number 1 appears twice",
        ),
        (
            "nopos.toml",
            "positions = [\"a\", \"d\", \"f\", \"h\", \"j\", \"k\", \"l\", \"n\"]",
            "positions = []",
            "evaluation.positions",
        ),
    ] {
        assert!(plan.contains(from), "{from}");
        std::fs::write(d.join(name), plan.replacen(from, to, 1)).expect("w");
        fails_with(&["reproduce", "--plan", name], d, &[name, field]);
        fails_with(&["reproduce", "--raw", "--plan", name], d, &[name, field]);
    }
    std::fs::write(
        d.join("neg.toml"),
        "name = \"n\"\n[ballbar]\nnoise_sigma_um = -1.0\n",
    )
    .expect("w");
    fails_with(
        &["reproduce", "--scenario", "neg.toml"],
        d,
        &["neg.toml", "ballbar.noise_sigma_um", "≥ 0"],
    );
    std::fs::write(
        d.join("six.toml"),
        "name = \"n\"\n[truth]\ndL_um = [1, 2, 3]\n",
    )
    .expect("w");
    fails_with(
        &["reproduce", "--scenario", "six.toml"],
        d,
        &["six.toml", "truth.dL_um", "expected 6"],
    );
    std::fs::write(
        d.join("typo.toml"),
        "name = \"n\"\n[ballbar]\nnoise_um = 1.0\n",
    )
    .expect("w");
    fails_with(
        &["reproduce", "--scenario", "typo.toml"],
        d,
        &["typo.toml:3:", "noise_um"],
    );
}

#[test]
fn bad_trace_files_report_file_line_and_column() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, _, err) = hexacal(&["simulate", "--out", "tr", "--samples", "36"], d);
    assert_eq!(code, 0, "{err}");
    let csv = d.join("tr/d-ccw.csv");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[4] = "40.0,12.x".into();
    std::fs::write(&csv, lines.join("\n")).expect("w");
    fails_with(
        &["calibrate", "tr"],
        d,
        &["d-ccw.csv:5:2", "deviation_um", "12.x"],
    );
    lines[4] = "40.0,NaN".into();
    std::fs::write(&csv, lines.join("\n")).expect("w");
    fails_with(&["calibrate", "tr"], d, &["d-ccw.csv:5:2", "finite"]);
    lines[4] = "40.0".into();
    std::fs::write(&csv, lines.join("\n")).expect("w");
    fails_with(&["calibrate", "tr"], d, &["d-ccw.csv:5", "2 fields"]);
    std::fs::write(&csv, "angle,dev\n1,2\n").expect("w");
    fails_with(
        &["calibrate", "tr"],
        d,
        &["d-ccw.csv:1", "angle_deg,deviation_um"],
    );
    std::fs::remove_file(&csv).expect("rm");
    fails_with(&["calibrate", "tr"], d, &["d-ccw.csv", "cannot read"]);
    // A trace that is a link to a device, or a FIFO, is refused, never read (it would not end,
    // or block for ever).
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("/dev/zero", &csv).expect("symlink");
        fails_with(
            &["calibrate", "tr"],
            d,
            &["d-ccw.csv", "outside the trace folder"],
        );
        std::fs::remove_file(&csv).expect("rm");
        let made = Command::new("mkfifo").arg(&csv).status().expect("mkfifo");
        assert!(made.success());
        fails_with(
            &["calibrate", "tr"],
            d,
            &["d-ccw.csv", "not a regular file"],
        );
        std::fs::remove_file(&csv).expect("rm");
    }
    let manifest = d.join("tr/manifest.toml");
    let m = std::fs::read_to_string(&manifest).expect("manifest");
    std::fs::write(
        &manifest,
        m.replacen("scheme = \"proposed\"", "scheme = \"conv-c\"", 1),
    )
    .expect("w");
    fails_with(&["calibrate", "tr"], d, &["manifest.toml:", "conv-c"]);
    fails_with(&["calibrate", "nowhere"], d, &["nowhere", "manifest.toml"]);
}

#[test]
fn kinematics_commands_round_trip() {
    let dir = tempfile::tempdir().expect("tmp");
    let (code, out, err) = hexacal(
        &["inverse", "--pose", "50,-30,150,10,-5,2", "--json"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["reachable"], true);
    // A tool of no length is refused, not turned into null lengths; a negative one is a
    // number, not an option.
    for bad in ["nan", "inf", "-inf"] {
        fails_with(
            &["inverse", "--pose", "0,0,200,0,0,0", "--tool", bad],
            dir.path(),
            &["--tool", "finite"],
        );
    }
    let (code, _, err) = hexacal(
        &["inverse", "--pose", "0,0,200,0,0,0", "--tool", "-5"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let lengths: Vec<String> = v["lengths_mm"]
        .as_array()
        .expect("l")
        .iter()
        .map(|l| format!("{}", l.as_f64().expect("f")))
        .collect();
    let (code, out, err) = hexacal(
        &["forward", "--lengths", &lengths.join(","), "--json"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let f: serde_json::Value = serde_json::from_str(&out).expect("json");
    let pose: Vec<f64> = f["pose"]
        .as_array()
        .expect("pose")
        .iter()
        .map(|x| x.as_f64().expect("f"))
        .collect();
    for (a, b) in pose.iter().zip([50.0, -30.0, 150.0, 10.0, -5.0, 2.0]) {
        assert!((a - b).abs() < 1e-9, "{pose:?}");
    }
    fails_with(
        &["inverse", "--pose", "1,2,3"],
        dir.path(),
        &["--pose", "expected 6"],
    );
    fails_with(
        &["forward", "--lengths", "1,2,3,4,5,x"],
        dir.path(),
        &["--lengths", "value 6"],
    );
    fails_with(
        &["forward", "--lengths", "10,10,10,10,10,10"],
        dir.path(),
        &["L1 = 10 mm", "outside the stroke"],
    );
}

#[test]
fn snapshot_refuses_bad_states_before_rendering_anything() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let out = d.join("x.png");
    let out = out.to_str().expect("utf-8");
    fails_with(
        &["snapshot", "--size", "0x800", "--out", out],
        d,
        &["--size", "0x800"],
    );
    fails_with(
        &["snapshot", "--size", "100000x800", "--out", out],
        d,
        &["--size", "16–8192"],
    );
    fails_with(
        &["snapshot", "--size", "big", "--out", out],
        d,
        &["WIDTHxHEIGHT"],
    );
    fails_with(
        &["snapshot", "--test", "z", "--out", out],
        d,
        &["unknown test `z`", "a, b, c"],
    );
    fails_with(
        &["snapshot", "--scheme", "conv-c", "--out", out],
        d,
        &["--scheme", "conv-c"],
    );
    fails_with(
        &["snapshot", "--camera", "side", "--out", out],
        d,
        &["--camera", "iso, top"],
    );
    fails_with(
        &["snapshot", "--magnification", "5", "--out", out],
        d,
        &["--magnification"],
    );
    fails_with(
        &["snapshot", "--iteration", "next", "--out", out],
        d,
        &["--iteration"],
    );
    fails_with(
        &["snapshot", "--hide", "struts", "--out", out],
        d,
        &["unknown layer `struts`"],
    );
    fails_with(
        &["snapshot", "--animate", "spin", "--out", out],
        d,
        &["--animate"],
    );
    fails_with(
        &[
            "snapshot", "--eye", "0,0,1000", "--target", "0,0,1000", "--out", out,
        ],
        d,
        &["same point"],
    );
    assert!(!Path::new(out).exists(), "a refused snapshot wrote a file");
}

#[test]
fn snapshot_writes_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("shots/k.png");
    let (code, stdout, stderr) = hexacal(
        &[
            "snapshot",
            "--test",
            "k",
            "--scheme",
            "default",
            "--camera",
            "top",
            "--size",
            "320x200",
            "--out",
            out.to_str().expect("utf-8"),
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let image = image::open(&out).expect("png").to_rgba8();
    assert_eq!(image.dimensions(), (320, 200));
}

#[test]
fn snapshot_without_an_adapter_says_how_to_get_one() {
    // Only DX12 allowed: no adapter on Linux, which is what a machine without any Vulkan
    // driver sees too.
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.png");
    let run = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(["snapshot", "--out", out.to_str().expect("utf-8")])
        .env("WGPU_BACKEND", "dx12")
        .current_dir(dir.path())
        .output()
        .expect("run hexacal");
    let err = String::from_utf8_lossy(&run.stderr);
    assert_ne!(run.status.code(), Some(0), "{err}");
    assert!(err.contains("no GPU adapter"), "{err}");
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists());
}
