//! `hexacal program` writes, for every test of the plan, a capture program that LinuxCNC's own
//! interpreter (`rs274 -g`, from the `linuxcnc-uspace` package, which CI installs) runs with no
//! error, and whose canonical moves trace the plan's circle: the feed-in onto it at angle 0,
//! each direction's full circle about the test's centre at its Z and orientation, the
//! feed-out, and the dwells the importer expects.

use std::path::Path;
use std::process::Command;

use hexacal::measurement::TestPlan;

/// The numbers inside `NAME(…)` of a canonical call line.
fn args_of(line: &str, name: &str) -> Option<Vec<f64>> {
    let start = line.find(&format!("{name}("))? + name.len() + 1;
    let end = line[start..].find(')')? + start;
    line[start..end]
        .split(',')
        .map(|v| v.trim().parse().ok())
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    // The interpreter prints four decimals.
    (a - b).abs() < 6e-5
}

#[test]
fn every_capture_program_runs_in_linuxcnc_and_traces_its_circle() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(["program", "--out", "ngc"])
        .current_dir(dir.path())
        .output()
        .expect("run hexacal");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan = TestPlan::builtin();
    let r = plan.radius_mm;
    let f = plan.capture.feed_in_mm;
    for test in plan.resolved_tests() {
        let program = dir.path().join("ngc").join(format!("{}.ngc", test.name));
        let run = Command::new("rs274")
            .arg("-g")
            .arg(&program)
            .output()
            .expect("rs274 is needed (apt-get install --no-install-recommends linuxcnc-uspace)");
        let stdout = String::from_utf8_lossy(&run.stdout);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(run.status.success(), "{}: {stderr}", test.name);
        let unexpected: Vec<&str> = stderr
            .lines()
            .filter(|l| !l.trim().is_empty() && l.trim() != "executing")
            .collect();
        assert!(unexpected.is_empty(), "{}: {unexpected:?}", test.name);
        let [cx, cy, cz] = test.commanded_center_mm();
        let [a, b] = test.orientation_deg;
        let moves: Vec<(&str, Vec<f64>)> = stdout
            .lines()
            .filter_map(|l| {
                ["STRAIGHT_TRAVERSE", "STRAIGHT_FEED", "ARC_FEED", "DWELL"]
                    .into_iter()
                    .find_map(|n| Some((n, args_of(l, n)?)))
            })
            .collect();
        let names: Vec<&str> = moves.iter().map(|(n, _)| *n).collect();
        assert_eq!(
            names,
            [
                "STRAIGHT_TRAVERSE",
                "DWELL",
                "STRAIGHT_FEED",
                "DWELL",
                "ARC_FEED",
                "DWELL",
                "ARC_FEED",
                "DWELL",
                "STRAIGHT_FEED",
                "DWELL"
            ],
            "{}",
            test.name
        );
        let pose = |v: &[f64], x: f64| {
            close(v[0], x) && close(v[1], cy) && close(v[2], cz) && close(v[3], a) && close(v[4], b)
        };
        // The start pose at R + f, the feed-in onto the circle, the feed-out back.
        assert!(
            pose(&moves[0].1, cx + r + f),
            "{}: {:?}",
            test.name,
            moves[0]
        );
        assert!(pose(&moves[2].1, cx + r), "{}: {:?}", test.name, moves[2]);
        assert!(
            pose(&moves[8].1, cx + r + f),
            "{}: {:?}",
            test.name,
            moves[8]
        );
        // ARC_FEED(end x, end y, centre x, centre y, rotation, z, a, b, c): full circles
        // about the centre, CCW then CW.
        for (k, rotation) in [(4, 1.0), (6, -1.0)] {
            let v = &moves[k].1;
            assert!(
                close(v[0], cx + r) && close(v[1], cy) && close(v[2], cx) && close(v[3], cy),
                "{}: {v:?}",
                test.name
            );
            assert_eq!(v[4], rotation, "{}", test.name);
            assert!(
                close(v[5], cz) && close(v[6], a) && close(v[7], b),
                "{}: {v:?}",
                test.name
            );
        }
        for k in [1, 3, 5, 7, 9] {
            assert!(close(moves[k].1[0], plan.capture.dwell_s), "{}", test.name);
        }
        let text = std::fs::read_to_string(&program).expect("program");
        assert!(text.contains(&format!("F{:.4}", plan.feed_mm_per_min)));
        assert!(text.contains(&format!("bore {}", test.bore)), "{text}");
        assert!(text.contains(&format!("the {} holder", test.holder)));
    }
    // A second run onto the same folder overwrites nothing.
    let again = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(["program", "--out", "ngc"])
        .current_dir(dir.path())
        .output()
        .expect("run hexacal");
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("file exists"));
    assert!(Path::new(&dir.path().join("ngc/a.ngc")).exists());
}
