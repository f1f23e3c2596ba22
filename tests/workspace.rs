//! The workspace accuracy map against independent truth: zero for a model equal to the truth,
//! the first-order tip sensitivity times the parameter error elsewhere, and the published
//! figures of `reproduce --json`.

mod common;

use hexacal::calibration::sensitivity::tip_sensitivity;
use hexacal::evaluation::workspace::{Truth, workspace_map};
use hexacal::measurement::Scheme;
use hexacal::model::{PlatformErrors, Pose};

#[test]
fn a_model_equal_to_the_truth_has_no_error_anywhere() {
    let study = common::builtin_study();
    let zero_dp = PlatformErrors::default();
    let truth = Truth {
        params: &study.scenario.truth,
        platform: &zero_dp,
    };
    let map = workspace_map(&study.machine, &study.scenario.truth, Some(&truth), None);
    assert!(map.points.len() > 100, "{} points", map.points.len());
    let worst = map.worst_um.expect("a truth");
    assert!(worst < 1e-6, "{worst} µm");
    assert!(map.worst_sigma_um.is_none());
}

#[test]
fn the_error_is_the_tip_sensitivity_times_the_parameter_error() {
    let study = common::builtin_study();
    let zero_dp = PlatformErrors::default();
    let truth = Truth {
        params: &study.scenario.truth,
        platform: &zero_dp,
    };
    for scheme in Scheme::ALL {
        let r = study.result(scheme).expect("scheme");
        let map = workspace_map(
            &study.machine,
            &r.model,
            Some(&truth),
            r.identification.as_ref().map(|id| &id.uncertainty),
        );
        let dk = study.scenario.truth.to_vector() - r.model.to_vector();
        let tool = study.machine.workspace.reference_tool_mm;
        let geometry = r.model.apply_to(&study.machine.geometry(tool));
        for p in map.points.iter().step_by(17) {
            let pose = Pose::from_xyz_abc_deg(p.xyz_mm, [0.0; 3]);
            let j = tip_sensitivity(&geometry, &pose).expect("a regular pose");
            let linear = j * dk * 1e3;
            let e = p.error_um.expect("a truth");
            for k in 0..3 {
                assert!(
                    (e[k] - linear[k]).abs() < 0.01 * linear.norm() + 0.05,
                    "{scheme} at {:?}: {e:?} µm against {linear:?} µm to first order",
                    p.xyz_mm
                );
            }
        }
        if scheme != Scheme::Default {
            let s = map.worst_sigma_um.expect("a covariance");
            assert!(s.is_finite() && s > 0.0, "{scheme}: σ {s}");
        }
    }
}

#[test]
fn reproduce_json_gives_each_schemes_workspace_worst_and_rms() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(["reproduce", "--json"])
        .current_dir(dir.path())
        .output()
        .expect("run");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let mut rms_of = std::collections::BTreeMap::new();
    for s in v["schemes"].as_array().expect("schemes") {
        let w = &s["workspace"];
        let worst = w["worst_um"].as_f64().expect("worst");
        let rms = w["rms_um"].as_f64().expect("rms");
        assert!(rms > 0.0 && rms <= worst, "{}: {rms} {worst}", s["scheme"]);
        // The published worst is the largest of the published points.
        let points = w["points"].as_array().expect("points");
        let largest = points
            .iter()
            .filter_map(|p| p["position_error_um"].as_f64())
            .fold(0.0, f64::max);
        assert_eq!(largest, worst);
        rms_of.insert(s["scheme"].as_str().expect("key").to_string(), rms);
    }
    // Only the proposed scheme sees enough of the base to improve the whole workspace.
    for other in ["default", "conv-a", "conv-b"] {
        assert!(rms_of["proposed"] < rms_of[other], "{rms_of:?}");
    }
}

#[test]
fn the_workspace_layer_puts_a_tile_at_every_point_of_the_map() {
    let study = common::builtin_study();
    let mut view = hexacal::scene::ViewState::default();
    let without = hexacal::scene::build(study, &view).expect("scene");
    view.layers.workspace = true;
    let with = hexacal::scene::build(study, &view).expect("scene");
    let map = hexacal::report::json::workspace_of(study, view.scheme).expect("map");
    assert_eq!(with.meshes.len() - without.meshes.len(), map.points.len());
    assert!(
        with.labels
            .iter()
            .any(|l| l.text.starts_with("workspace tip error")),
        "no legend line for the map"
    );
}
