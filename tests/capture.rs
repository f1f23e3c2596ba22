//! Raw captures end to end: simulated as a ball bar records the whole program (start delay,
//! feed-in, both circles, feed-out, a feed off by up to a per cent, acceleration ramps, a burst
//! of dropped samples), written in the documented format, read back and imported. Noise-free,
//! the identification from the imported traces recovers the truth to far below 10 nm; the
//! importer's feed estimate is the simulated feed; and captures it cannot read right are
//! refused with the file, the line where there is one, and the reason.

use std::path::Path;

mod common;

use hexacal::calibration::{Problem, SolverOptions, identify, identify_validated};
use hexacal::measurement::capture::import::import_captures;
use hexacal::measurement::capture::sim::{CaptureOptions, SimulatedCapture, simulate_captures};
use hexacal::measurement::capture::{CaptureToWrite, read_capture_set, write_capture_set};
use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::{KinematicParams, Machine};

/// A truth with no common Z shift of the base (blind to Proposed, see tests/identification.rs).
fn truth() -> KinematicParams {
    let mut t = KinematicParams::zero();
    t.dl_mm = [103.7, 197.2, 63.9, 149.1, 94.4, 124.1].map(|v| v * 1e-3);
    let dq = [
        [-130.7, -294.6, -39.1],
        [-227.8, -373.5, 380.5],
        [-39.1, -14.9, 194.2],
        [200.3, -179.0, 62.4],
        [-103.5, 101.5, -169.7],
        [-320.8, -149.9, -428.3],
    ];
    for (q, row) in t.dq_mm.iter_mut().zip(dq) {
        *q = row.map(|v| v * 1e-3);
    }
    t
}

fn write(dir: &Path, plan: &TestPlan, machine: &Machine, captures: &[SimulatedCapture]) {
    let to_write: Vec<CaptureToWrite<'_>> = captures
        .iter()
        .map(|c| CaptureToWrite {
            test: &c.test,
            fixed_ball_mm: Some(c.fixed_ball_mm),
            samples: &c.samples,
        })
        .collect();
    write_capture_set(
        dir,
        Scheme::Proposed,
        &machine.name,
        &plan.name,
        plan.ballbar_sample_rate_hz,
        &KinematicParams::zero(),
        &to_write,
    )
    .expect("write captures");
}

/// Every test of the built-in plan captured on the built-in machine under `scenario` with
/// `options`, written to a folder in the documented format and read back: the captures as
/// simulated, and the set as read (with the folder, which must outlive it).
fn captured(
    scenario: &Scenario,
    options: &CaptureOptions,
) -> (
    Machine,
    TestPlan,
    Vec<SimulatedCapture>,
    hexacal::measurement::capture::CaptureSet,
    tempfile::TempDir,
) {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let captures = simulate_captures(
        &machine,
        &plan,
        &plan.resolved_tests(),
        scenario,
        Scheme::Proposed,
        &KinematicParams::zero(),
        options,
    )
    .expect("simulate");
    let dir = tempfile::tempdir().expect("tmp");
    write(dir.path(), &plan, &machine, &captures);
    let set = read_capture_set(dir.path()).expect("read");
    (machine, plan, captures, set, dir)
}

#[test]
fn noise_free_captures_import_to_the_truth_and_the_feed_is_recovered() {
    let options = CaptureOptions {
        dropped_burst: 150,
        ..Default::default()
    };
    let scenario = Scenario::noise_free("captures", truth());
    let (machine, plan, captures, set, _dir) = captured(&scenario, &options);
    let (traces, findings) = import_captures(&set, &plan, &machine).expect("import");
    assert_eq!(traces.traces.len(), 2 * captures.len());
    for (c, f) in captures.iter().zip(&findings) {
        // The feed from the timing, to far better than the per cent it is off (10⁻⁵ of it: the
        // clock's estimate moves it by its ppm).
        assert!(
            (f.feed_error_pct - c.feed_error_pct).abs() < 1e-3,
            "{}: {} vs {}",
            c.test,
            f.feed_error_pct,
            c.feed_error_pct
        );
        assert!(c.feed_error_pct.abs() <= 1.0);
        assert_eq!(f.dropped, 150, "{}", c.test);
        // Exactly the burst, in the first circle only (it sits inside its kept arc).
        let drops: Vec<&String> = f
            .warnings
            .iter()
            .filter(|w| w.contains("dropped"))
            .collect();
        let first = plan.directions[0].as_str().to_uppercase();
        assert!(
            drops.len() == 1 && drops[0].starts_with(&format!("{first} circle: 150 of ")),
            "{}: {:?}",
            c.test,
            f.warnings
        );
    }
    let problem = Problem::new(&machine, &traces).expect("problem");
    let id = identify(&problem, &machine, &SolverOptions::default()).expect("identify");
    let error_mm = id.observable_error_mm(&truth());
    assert!(
        error_mm < 1e-6,
        "observable error {:.3e} µm",
        error_mm * 1e3
    );
    assert_eq!(id.observability.rank, 23);
}

/// A machine whose ramps are not the plan's trapezoid (jerk-limited, with and without a
/// constant-acceleration phase; half or twice the plan's acceleration), a bar whose clock is
/// 100 ppm off, or timestamps that jitter by 0.1 ms: each capture's motion law is estimated
/// from its feed-in and feed-out, and the noise-free captures identify to ≤ 20 nm in the
/// observable subspace (12–2,100 nm with the plan's law assumed).
#[test]
fn the_machines_own_motion_law_is_estimated_from_each_capture() {
    use hexacal::measurement::capture::motion_law::MotionLaw;
    let scenario = Scenario::noise_free("captures", truth());
    let jerk = |a: f64, j: f64| MotionLaw {
        acceleration_mm_s2: a,
        jerk_mm_s3: j,
    };
    let variants: [(&str, CaptureOptions); 7] = [
        (
            "S-curve, no constant acceleration",
            CaptureOptions {
                law: Some(jerk(2000.0, 200_000.0)),
                ..Default::default()
            },
        ),
        (
            "S-curve",
            CaptureOptions {
                law: Some(jerk(2000.0, 1_000_000.0)),
                ..Default::default()
            },
        ),
        (
            "half the acceleration",
            CaptureOptions {
                law: Some(MotionLaw::trapezoid(1000.0)),
                ..Default::default()
            },
        ),
        (
            "twice the acceleration",
            CaptureOptions {
                law: Some(MotionLaw::trapezoid(4000.0)),
                ..Default::default()
            },
        ),
        (
            "clock +100 ppm",
            CaptureOptions {
                clock_ppm: 100.0,
                ..Default::default()
            },
        ),
        (
            "clock −100 ppm",
            CaptureOptions {
                clock_ppm: -100.0,
                ..Default::default()
            },
        ),
        (
            "timestamp jitter 0.1 ms",
            CaptureOptions {
                jitter_s: 1e-4,
                ..Default::default()
            },
        ),
    ];
    for (what, options) in variants {
        let (machine, plan, captures, set, _dir) = captured(&scenario, &options);
        let (traces, findings) = import_captures(&set, &plan, &machine).expect(what);
        let law = options
            .law
            .unwrap_or(MotionLaw::trapezoid(plan.capture.acceleration_mm_s2));
        for (c, f) in captures.iter().zip(&findings) {
            let v = plan.feed_mm_per_min / 60.0 * (1.0 + c.feed_error_pct / 100.0);
            let ramp_ms = law.ramp_s(v) * 1e3;
            // The ramp time, which the time-to-angle map depends on (to a microsecond where
            // the timestamps are exact, to a few samples' jitter where they are not).
            let tolerance = if options.jitter_s > 0.0 { 0.3 } else { 1e-3 };
            assert!(
                (f.motion.ramp_ms - ramp_ms).abs() < tolerance,
                "{what} {}: ramps {} ms against {ramp_ms} ms",
                c.test,
                f.motion.ramp_ms
            );
        }
        let problem = Problem::new(&machine, &traces).expect("problem");
        let id = identify(&problem, &machine, &SolverOptions::default()).expect("identify");
        let error_nm = id.observable_error_mm(&truth()) * 1e6;
        eprintln!("{what}: observable error {error_nm:.2} nm");
        assert!(
            error_nm <= 20.0,
            "{what}: observable error {error_nm:.2} nm"
        );
    }
}

/// A feed hold in the middle of the feed-in (the machine stopped for 20 ms) is no motion law
/// the import can represent: the capture is refused, by name.
#[test]
fn a_feed_move_the_motion_law_cannot_represent_is_refused() {
    let (machine, plan, mut c) = one_capture();
    // Where the reading crosses half the step: hold it there for 20 samples.
    let half = c.samples[0].1 - plan.capture.feed_in_mm * 500.0;
    let k = c
        .samples
        .iter()
        .position(|(_, d)| *d < half)
        .expect("the feed-in");
    let held = c.samples[k].1;
    let shifted: Vec<f64> = c.samples[k..].iter().map(|(_, d)| *d).collect();
    for (j, s) in c.samples[k..].iter_mut().enumerate() {
        s.1 = if j < 20 { held } else { shifted[j - 20] };
    }
    let e = import_error(&machine, &plan, &c);
    assert!(
        e.contains("a.csv") && e.contains("not a symmetric jerk-limited move"),
        "{e}"
    );
}

/// Captures with nothing dropped say nothing is: the count of the samples a circle should hold
/// is the instrument's clock over its kept arc, whatever the phase of the samples against it
/// (rounding the arc's duration instead said "1 of 55887 dropped" in about a quarter of them).
#[test]
fn captures_with_nothing_dropped_warn_of_no_drop() {
    // The built-in scenario's noise: the feed is then estimated a little off, and the arc's
    // duration with it, as on a real capture.
    let scenario = Scenario::builtin();
    let (machine, plan, captures, set, _dir) = captured(&scenario, &CaptureOptions::default());
    let (traces, findings) = import_captures(&set, &plan, &machine).expect("import");
    assert_eq!(findings.len(), captures.len());
    for f in &findings {
        assert_eq!(f.dropped, 0, "{}", f.test);
        assert!(
            !f.warnings.iter().any(|w| w.contains("dropped")),
            "{}: {:?}",
            f.test,
            f.warnings
        );
    }
    // The measured study's σ holds too: with 56,000 samples a circle the noise-only σ is
    // 1/√150 of the sampled study's, but the set-up errors' part is not, and the error's χ²
    // under the stated covariance stays within dof + 5√(2·dof).
    let options = SolverOptions {
        sources: hexacal::calibration::ErrorSources::of(&plan, &machine),
        ..SolverOptions::default()
    };
    let problem = Problem::new(&machine, &traces).expect("problem");
    let (id, validation) = identify_validated(&problem, &machine, &options).expect("identify");
    let u = &id.uncertainty;
    assert!(u.missing.is_empty() && u.warning().is_none(), "{u:?}");
    // The validation downdated from this identification predicts a held-out test as an
    // identification from scratch on the other tests does (two of the fifteen: each from
    // scratch is a whole identification from 1.6 million samples).
    for name in ["a", "k"] {
        let t = validation
            .tests
            .iter()
            .find(|t| t.test == name)
            .expect("held out");
        let (rank, rms, max) = common::held_out_from_scratch(&machine, &traces, &options, name);
        assert!(t.failed.is_none() && t.rank == rank, "{name}: {t:?}");
        assert!(
            (t.rms_um - rms).abs() <= 1e-3 * (1.0 + rms)
                && (t.max_um - max).abs() <= 2e-3 * (1.0 + max),
            "{name}: {} / {} µm against {rms} / {max} µm from scratch",
            t.rms_um,
            t.max_um
        );
    }
    let check = id.error_check(&scenario.truth).expect("error check");
    let dof = check.dof() as f64;
    assert!(
        check.chi2 <= dof + 5.0 * (2.0 * dof).sqrt(),
        "χ² {:.1} for {dof} dof",
        check.chi2
    );
    for (s, n) in u.std_um.iter().zip(&u.noise_only_std_um) {
        assert!(
            *s == 0.0 || *s > 5.0 * n,
            "σ {s} µm against noise-only {n} µm"
        );
    }
}

/// One capture of test `a`, noise-free, to be broken in various ways.
fn one_capture() -> (Machine, TestPlan, SimulatedCapture) {
    let machine = Machine::builtin();
    let plan = TestPlan::builtin();
    let scenario = Scenario::noise_free("captures", truth());
    let test = plan.resolve("a").expect("a");
    let mut captures = simulate_captures(
        &machine,
        &plan,
        &[test],
        &scenario,
        Scheme::Proposed,
        &KinematicParams::zero(),
        &CaptureOptions::default(),
    )
    .expect("simulate");
    let c = captures.pop().expect("one");
    (machine, plan, c)
}

fn import_error(machine: &Machine, plan: &TestPlan, c: &SimulatedCapture) -> String {
    let dir = tempfile::tempdir().expect("tmp");
    write(dir.path(), plan, machine, std::slice::from_ref(c));
    let set = read_capture_set(dir.path()).expect("read");
    match import_captures(&set, plan, machine) {
        Ok(_) => panic!("the capture was imported"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn captures_that_cannot_be_read_right_are_refused() {
    let (machine, plan, good) = one_capture();
    // The bar was not seated: no step where the feed-in should be.
    let mut flat = good.clone();
    for s in &mut flat.samples {
        s.1 = 12.0 + (s.0 % 7) as f64;
    }
    let e = import_error(&machine, &plan, &flat);
    assert!(e.contains("a.csv") && e.contains("no feed-in found"), "{e}");
    // A step of half the programmed feed-in: another program.
    let mut half = good.clone();
    let first = half.samples[0].1;
    for s in &mut half.samples {
        if s.1 > first - 600.0 && s.1 < first + 600.0 && s.1 > 400.0 {
            s.1 -= 500.0;
        }
    }
    let e = import_error(&machine, &plan, &half);
    assert!(e.contains("step"), "{e}");
    // Out of range in the middle of a circle: the reading's line is named.
    let mut lost = good.clone();
    let mid = lost.samples.len() / 3;
    lost.samples[mid].1 = f64::NAN;
    let e = import_error(&machine, &plan, &lost);
    assert!(
        e.contains("out of the bar's range") && e.contains("a.csv:"),
        "{e}"
    );
    // Too many samples dropped in a circle.
    let mut holes = good.clone();
    let n = holes.samples.len();
    holes.samples.drain(n / 4..n / 4 + 5000);
    let e = import_error(&machine, &plan, &holes);
    assert!(e.contains("missing"), "{e}");
    // The capture stopped before the feed-out.
    let mut short = good.clone();
    short.samples.truncate(n * 2 / 3);
    let e = import_error(&machine, &plan, &short);
    assert!(e.contains("feed-out"), "{e}");
    // The untouched capture imports.
    let dir = tempfile::tempdir().expect("tmp");
    write(dir.path(), &plan, &machine, std::slice::from_ref(&good));
    let set = read_capture_set(dir.path()).expect("read");
    assert!(import_captures(&set, &plan, &machine).is_ok());
}

#[test]
fn the_cli_imports_a_capture_folder_and_calibrates_from_it() {
    let dir = tempfile::tempdir().expect("tmp");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_hexacal"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .expect("run")
    };
    let sim = run(&[
        "simulate",
        "--raw-capture",
        "--drop-burst",
        "50",
        "--out",
        "caps",
    ]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let imp = run(&["import", "caps", "--out", "tr", "--json"]);
    assert!(
        imp.status.success(),
        "{}",
        String::from_utf8_lossy(&imp.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&imp.stdout).expect("json");
    assert_eq!(v["traces"], 30);
    assert_eq!(v["captures"].as_array().map(Vec::len), Some(15));
    // Both folders calibrate, to the same parameters.
    let a = run(&["calibrate", "tr", "--json", "--no-validation"]);
    let b = run(&["calibrate", "caps", "--json", "--no-validation"]);
    assert!(a.status.success() && b.status.success());
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_slice(&a.stdout).expect("a"),
        serde_json::from_slice(&b.stdout).expect("b"),
    );
    // The trace folder holds the angles and deviations rounded (1e-9°, 1e-6 µm).
    let ids = |v: &serde_json::Value| -> Vec<f64> {
        v["identified_um"]
            .as_object()
            .expect("identified")
            .values()
            .map(|x| x.as_f64().expect("number"))
            .collect()
    };
    for (x, y) in ids(&a).iter().zip(ids(&b)) {
        assert!((x - y).abs() < 1e-3, "{x} vs {y}");
    }
    assert_eq!(a["rank"], 23);
    // Importing again onto the folder overwrites nothing.
    let again = run(&["import", "caps", "--out", "tr"]);
    assert!(!again.status.success());
}
