//! Every reader of user files, fed what a careless user or a broken instrument writes: files
//! mutated at random (numbers replaced by huge, tiny, negative, non-finite or non-numeric
//! values, lines dropped or repeated, bytes cut off). Each read ends in a value or a clear
//! error, never a panic; and the command line, run on such files, never panics, hangs or
//! writes over its inputs.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::strategy::ValueTree;

use hexacal::measurement::capture::read_capture_csv;
use hexacal::measurement::trace_csv::read_trace_csv;
use hexacal::measurement::{Scenario, TestPlan};
use hexacal::model::{KinematicParams, Machine};

fn asset(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).expect("asset")
}

/// Replacement values for a number in a file.
fn hostile_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e-300".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("100000000000".to_string()),
        Just("\"text\"".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        (-1e6f64..1e6).prop_map(|v| format!("{v}")),
        (0u64..u64::MAX).prop_map(|v| format!("{v}")),
    ]
}

/// Mutations of a text: (kind, position, replacement).
fn mutation() -> impl Strategy<Value = (u8, usize, String)> {
    (0u8..4, any::<usize>(), hostile_number())
}

/// Applies mutations to `text`.
fn mutate(text: &str, muts: &[(u8, usize, String)]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for (kind, at, value) in muts {
        if lines.is_empty() {
            break;
        }
        let i = at % lines.len();
        match kind {
            // A number on the line replaced.
            0 => {
                let line = lines[i].clone();
                let start = line.find(|c: char| c.is_ascii_digit() || c == '-');
                if let Some(s) = start {
                    let end = line[s..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
                        .map_or(line.len(), |e| s + e);
                    lines[i] = format!("{}{}{}", &line[..s], value, &line[end..]);
                }
            }
            1 => {
                lines.remove(i);
            }
            2 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            // Cut off in the middle of the line.
            _ => {
                let l = &lines[i];
                let cut = l
                    .char_indices()
                    .nth(l.chars().count() / 2)
                    .map_or(0, |(b, _)| b);
                lines[i] = l[..cut].to_string();
                lines.truncate(i + 1);
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    #[test]
    fn machine_plan_scenario_and_params_readers_never_panic(muts in proptest::collection::vec(mutation(), 1..6)) {
        let p = Path::new("hostile.toml");
        let _ = Machine::from_toml_str(p, &mutate(&asset("assets/machines/pm600-like.toml"), &muts));
        let _ = TestPlan::from_toml_str(p, &mutate(&asset("assets/plans/table2.toml"), &muts));
        let _ = Scenario::from_toml_str(p, &mutate(&asset("assets/scenarios/default.toml"), &muts));
        let dir = tempfile::tempdir().expect("tmp");
        let params = "format = \"hexacal-params/1\"\ndL_um = [1, 2, 3, 4, 5, 6]\ndQ_um = [[1, 2, 3], [4, 5, 6], [7, 8, 9], [1, 2, 3], [4, 5, 6], [7, 8, 9]]\n";
        let f = dir.path().join("p.toml");
        std::fs::write(&f, mutate(params, &muts)).expect("w");
        let _ = KinematicParams::load(&f);
    }

    #[test]
    fn trace_and_capture_csv_readers_never_panic(
        rows in proptest::collection::vec((any::<i64>(), hostile_number()), 0..40),
        header in prop_oneof![
            Just("angle_deg,deviation_um"), Just("sample,deviation_um"),
            Just("time_s,deviation_um"), Just("x,y"), Just("")
        ],
        rate in prop_oneof![Just(1000.0f64), Just(1e-9), Just(1e9)],
    ) {
        let dir = tempfile::tempdir().expect("tmp");
        let mut text = format!("{header}\n");
        for (a, d) in &rows {
            text.push_str(&format!("{a},{d}\n"));
        }
        let f = dir.path().join("t.csv");
        std::fs::write(&f, &text).expect("w");
        let _ = read_trace_csv(&f);
        let _ = read_capture_csv(&f, rate);
    }
}

/// Runs the binary with a time limit; returns (exit code, stderr). A run past the limit is a
/// hang and fails the test.
fn run_limited(args: &[&str], dir: &Path) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let out = child.wait_with_output().expect("output");
            return (
                status.code(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            );
        }
        if started.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("{args:?} hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_command_line_on_hostile_files_never_panics_hangs_or_overwrites() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let files = [
        ("m.toml", asset("assets/machines/pm600-like.toml")),
        ("p.toml", asset("assets/plans/table2.toml")),
        ("s.toml", asset("assets/scenarios/default.toml")),
    ];
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 24,
        ..ProptestConfig::default()
    });
    let strategy = proptest::collection::vec(mutation(), 1..4);
    for case in 0..24 {
        let muts = strategy.new_tree(&mut runner).expect("case").current();
        for (name, text) in &files {
            std::fs::write(d.join(name), mutate(text, &muts)).expect("w");
        }
        let before: Vec<String> = files
            .iter()
            .map(|(n, _)| std::fs::read_to_string(d.join(n)).expect("r"))
            .collect();
        let out = format!("out{case}");
        let commands: [Vec<&str>; 5] = [
            vec![
                "reproduce",
                "--machine",
                "m.toml",
                "--plan",
                "p.toml",
                "--scenario",
                "s.toml",
                "--samples",
                "16",
            ],
            vec![
                "simulate",
                "--machine",
                "m.toml",
                "--plan",
                "p.toml",
                "--scenario",
                "s.toml",
                "--samples",
                "16",
                "--out",
                &out,
            ],
            vec!["inverse", "--machine", "m.toml", "--pose", "0,0,200,0,0,0"],
            vec![
                "program",
                "--machine",
                "m.toml",
                "--plan",
                "p.toml",
                "--out",
                &out,
            ],
            vec!["snapshot", "--machine", "m.toml", "--out", "m.toml"],
        ];
        for args in &commands {
            let (code, err) = run_limited(args, d);
            assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
            assert!(
                matches!(code, Some(0..=2)),
                "{args:?} ended with {code:?}: {err}"
            );
        }
        for ((n, _), b) in files.iter().zip(&before) {
            assert_eq!(
                &std::fs::read_to_string(d.join(n)).expect("r"),
                b,
                "{n} was written over"
            );
        }
    }
}

#[test]
fn degenerate_machines_out_of_stroke_lengths_and_outputs_onto_inputs_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let src = asset("assets/machines/pm600-like.toml");
    let base_start = src.find("base_joints_mm = [").expect("base");
    let base_end = base_start + src[base_start..].find("]\n\n").expect("end") + 1;
    let platform_start = src.find("platform_joints_mm = [").expect("platform");
    let platform_end = platform_start + src[platform_start..].find("]\n\n").expect("end") + 1;
    let on_a_line: String = [-500, -300, -100, 100, 300, 500]
        .iter()
        .map(|x| format!("    [{x}.0, 0.0, 1300.0],\n"))
        .collect();
    // A platform that is the base scaled down: parallel and similar, singular everywhere.
    let base_xy = [
        [537.9812, -114.3514],
        [537.9812, 114.3514],
        [-169.9593, 523.0811],
        [-368.0218, 408.7297],
        [-368.0218, -408.7297],
        [-169.9593, -523.0811],
    ];
    let similar: String = base_xy
        .iter()
        .map(|q| format!("    [{:.4}, {:.4}, 200.0],\n", q[0] * 0.4, q[1] * 0.4))
        .collect();
    let cases = [
        (
            "coincident.toml",
            src.replacen(
                "[537.9812, 114.3514, 1300.0000]",
                "[537.9812, -114.3514, 1300.0000]",
                1,
            ),
            "1 mm apart",
        ),
        (
            "line.toml",
            format!(
                "{}base_joints_mm = [\n{on_a_line}]{}",
                &src[..base_start],
                &src[base_end..]
            ),
            "on one line",
        ),
        (
            "similar.toml",
            format!(
                "{}platform_joints_mm = [\n{similar}]{}",
                &src[..platform_start],
                &src[platform_end..]
            ),
            "singular at its home pose",
        ),
    ];
    for (name, text, expected) in cases {
        std::fs::write(d.join(name), text).expect("w");
        let (code, err) = run_limited(
            &["inverse", "--machine", name, "--pose", "0,0,200,0,0,0"],
            d,
        );
        assert_eq!(code, Some(1), "{name}: {err}");
        assert!(
            err.contains(name) && err.contains(expected),
            "{name}: {err}"
        );
    }
    let (code, err) = run_limited(&["forward", "--lengths", "100,900,900,900,900,900"], d);
    assert!(
        code == Some(1) && err.contains("outside the stroke"),
        "{err}"
    );
    for (flag, value) in [
        ("--drop-burst", "5000"),
        ("--feed-error-pct", "nan"),
        ("--start-delay-s", "1e9"),
    ] {
        let (code, err) = run_limited(&["simulate", "--raw-capture", flag, value, "--out", "c"], d);
        assert!(
            code == Some(1) && err.contains(flag),
            "{flag} {value}: {err}"
        );
        assert!(!d.join("c").exists());
    }
    std::fs::write(d.join("m.toml"), &src).expect("w");
    for args in [
        vec!["snapshot", "--machine", "m.toml", "--out", "m.toml"],
        vec!["app", "--machine", "m.toml", "--screenshot", "m.toml"],
        vec!["plot", "polar", "--machine", "m.toml", "--out", "m.toml"],
        vec!["report", "--machine", "m.toml", "--out", "m.toml"],
    ] {
        let (code, err) = run_limited(&args, d);
        assert!(
            code == Some(1) && err.contains("is an input"),
            "{args:?}: {err}"
        );
        assert_eq!(std::fs::read_to_string(d.join("m.toml")).expect("r"), src);
    }
}

#[test]
fn an_identification_the_data_cannot_fix_is_an_error_not_a_result() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, err) = run_limited(
        &[
            "simulate",
            "--scheme",
            "conv-a",
            "--samples",
            "90",
            "--out",
            "ca",
        ],
        d,
    );
    assert_eq!(code, Some(0), "{err}");
    // A threshold that lets Conv-A's near-blind directions in.
    let (code, err) = run_limited(
        &[
            "calibrate",
            "ca",
            "--rank-threshold",
            "1e-14",
            "--no-validation",
            "--save",
            "p.toml",
        ],
        d,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("--rank-threshold") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!d.join("p.toml").exists());
}
