//! Helpers shared by the integration tests: machines and truths the shipped assets do not contain.
#![allow(dead_code)]

pub mod app;
pub mod browser;
pub mod golden;
pub mod history;
pub mod layout;
pub mod serve;

/// The built-in study (machine, Table II plan, default scenario), computed once per test binary.
pub fn builtin_study() -> &'static hexacal::study::Study {
    static STUDY: std::sync::OnceLock<hexacal::study::Study> = std::sync::OnceLock::new();
    STUDY
        .get_or_init(|| hexacal::study::compute_study(&Default::default()).expect("built-in study"))
}

use std::path::Path;

use hexacal::measurement::rng::Rng;
use hexacal::model::{KinematicParams, Machine};

/// A 6-6 hexapod with the given proportions, as machine-file text.
pub fn machine_toml(
    base_r: f64,
    base_z: f64,
    base_half_deg: f64,
    plat_r: f64,
    plat_z: f64,
    plat_half_deg: f64,
) -> String {
    let mut base = String::new();
    let mut plat = String::new();
    for k in 0..3 {
        for s in [-1.0, 1.0] {
            let a = (120.0 * k as f64 + s * base_half_deg).to_radians();
            let b = (120.0 * k as f64 + s * plat_half_deg).to_radians();
            base.push_str(&format!(
                "[{}, {}, {}],\n",
                base_r * a.cos(),
                base_r * a.sin(),
                base_z
            ));
            plat.push_str(&format!(
                "[{}, {}, {}],\n",
                plat_r * b.cos(),
                plat_r * b.sin(),
                plat_z
            ));
        }
    }
    format!(
        r#"name = "test-machine"
base_joints_mm = [{base}]
platform_joints_mm = [{plat}]
home_pose = [0.0, 0.0, 200.0, 0.0, 0.0, 0.0]
[stroke]
min_mm = 300.0
max_mm = 1600.0
[joint_limits]
base_max_tilt_deg = 60.0
platform_max_tilt_deg = 70.0
[workspace]
radius_mm = 300.0
z_min_mm = 0.0
z_max_mm = 400.0
max_tilt_deg = 25.0
reference_tool_mm = 100.0
"#
    )
}

/// A machine other than the shipped one.
pub fn other_machine(variant: u64) -> Machine {
    let mut rng = Rng::new(variant, 99);
    let text = machine_toml(
        500.0 + 120.0 * rng.uniform(),
        1250.0 + 150.0 * rng.uniform(),
        8.0 + 10.0 * rng.uniform(),
        170.0 + 60.0 * rng.uniform(),
        180.0 + 60.0 * rng.uniform(),
        40.0 + 12.0 * rng.uniform(),
    );
    match Machine::from_toml_str(Path::new("generated.toml"), &text) {
        Ok(m) => m,
        Err(e) => panic!("generated machine invalid: {e}\n{text}"),
    }
}

/// Random true errors with σ in µm.
pub fn random_truth(seed: u64, dl_sigma_um: f64, dq_sigma_um: f64) -> KinematicParams {
    let mut rng = Rng::new(seed, 5);
    let mut p = KinematicParams::zero();
    for i in 0..6 {
        p.dl_mm[i] = rng.normal() * dl_sigma_um * 1e-3;
        p.dq_mm[i] = rng.normal3(dq_sigma_um * 1e-3);
    }
    p
}

/// The traces `scheme` measures on `machine` over the built-in plan's tests, with the controller
/// on the nominal model, at `samples` per circle in `directions`.
pub fn measure_plan(
    machine: &Machine,
    scenario: &hexacal::measurement::Scenario,
    scheme: hexacal::measurement::Scheme,
    samples: usize,
    directions: Vec<hexacal::measurement::Direction>,
) -> hexacal::measurement::TraceSet {
    let plan = hexacal::measurement::TestPlan::builtin();
    let sampling = hexacal::measurement::SamplingOptions {
        samples_per_circle: samples,
        directions,
    };
    hexacal::measurement::simulate(
        machine,
        &plan,
        &plan.resolved_tests(),
        scenario,
        scheme,
        &KinematicParams::zero(),
        &sampling,
        hexacal::measurement::scenario::streams::MEASURE,
    )
    .expect("simulate")
}

/// The built-in study's measurement by `scheme` (its machine, plan and scenario, 360 samples a
/// circle in the plan's directions).
pub fn builtin_traces(scheme: hexacal::measurement::Scheme) -> hexacal::measurement::TraceSet {
    measure_plan(
        &Machine::builtin(),
        &hexacal::measurement::Scenario::builtin(),
        scheme,
        360,
        hexacal::measurement::TestPlan::builtin().directions.clone(),
    )
}

/// Runs the `hexacal` binary in `dir`; asserts it succeeded and returns its standard output.
pub fn hexacal_ok(args: &[&str], dir: &Path) -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hexacal"))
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

/// Runs the `hexacal` binary in `dir`: its exit code, standard output and standard error.
pub fn hexacal(args: &[&str], dir: &Path) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hexacal");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Expects `hexacal args` to fail, without a panic, with every fragment in its message.
pub fn fails_with(args: &[&str], dir: &Path, fragments: &[&str]) {
    let (code, _, err) = hexacal(args, dir);
    assert_ne!(code, 0, "{args:?} should fail");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for f in fragments {
        assert!(err.contains(f), "{args:?}: expected `{f}` in: {err}");
    }
}

/// An identification to export: simulated traces of the built-in study (90 samples a circle)
/// in `dir/tr`, identified and saved to `dir/id.toml`.
pub fn identification_to_export(dir: &Path) {
    hexacal_ok(&["simulate", "--out", "tr", "--samples", "90"], dir);
    hexacal_ok(
        &["calibrate", "tr", "--no-validation", "--save", "id.toml"],
        dir,
    );
}

/// Poses of the reference tool's tip across the workspace, most of them tilted: X, Y, Z mm and
/// A, B, C degrees.
pub const REFERENCE_TOOL_POSES: [[f64; 6]; 7] = [
    [0.0, 0.0, 200.0, 0.0, 0.0, 0.0],
    [150.0, -100.0, 100.0, 10.0, -10.0, 0.0],
    [-200.0, 150.0, 300.0, -15.0, 5.0, 10.0],
    [100.0, 200.0, 50.0, 5.0, 15.0, -5.0],
    [-150.0, -150.0, 250.0, -10.0, -10.0, 0.0],
    [250.0, 0.0, 150.0, 0.0, 20.0, 0.0],
    [0.0, -280.0, 380.0, 25.0, 0.0, 0.0],
];

/// `pose` of the reference tool's tip, for a tool `extra_mm` longer: the tip as far lower
/// along the tool axis, so that the platform goes where it goes for the reference tool.
pub fn for_longer_tool(pose: [f64; 6], extra_mm: f64) -> hexacal::model::Pose {
    let mut p = hexacal::model::Pose::from_array(pose);
    p.position -= p.rotation * nalgebra::Vector3::z() * extra_mm;
    p
}

/// Test `name` predicted by an identification from scratch on every other test: rank, RMS
/// and largest |measured − predicted|, µm.
pub fn held_out_from_scratch(
    machine: &Machine,
    set: &hexacal::measurement::TraceSet,
    options: &hexacal::calibration::SolverOptions,
    name: &str,
) -> (usize, f64, f64) {
    let split = |held: bool| hexacal::measurement::TraceSet {
        traces: set
            .traces
            .iter()
            .filter(|t| (t.test == name) == held)
            .cloned()
            .collect(),
        ..set.clone_empty()
    };
    let rest = split(false);
    let problem = hexacal::calibration::Problem::new(machine, &rest).expect("problem");
    let id = hexacal::calibration::identify(&problem, machine, options).expect("identify");
    let residual =
        hexacal::calibration::residual::residual_traces(machine, &split(true), &id.params)
            .expect("residual");
    let devs: Vec<f64> = residual
        .traces
        .iter()
        .flat_map(|t| t.deviation_um.iter().copied())
        .collect();
    let rms = (devs.iter().map(|d| d * d).sum::<f64>() / devs.len() as f64).sqrt();
    let max = devs.iter().map(|d| d.abs()).fold(0.0, f64::max);
    (id.observability.rank, rms, max)
}
