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
    let map = workspace_map(
        &study.machine,
        &study.plan,
        &study.scenario.truth,
        Some(&truth),
        None,
    );
    assert!(map.points.len() > 100, "{} points", map.points.len());
    let worst = map.worst_um.expect("a truth");
    assert!(worst < 1e-6, "{worst} µm");
    assert!(map.worst_sigma_um.is_none());
}

/// With the work offset zeroed at each tool's first test, the error at a point is the tip
/// sensitivity times the parameter error there less the same at the reference, to first order,
/// for every tool and orientation of the plan; Proposed's blind common Z shift is in the
/// offset, stated apart, and not in the map.
#[test]
fn the_zeroed_error_is_the_tip_sensitivity_times_the_parameter_error() {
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
            &study.plan,
            &r.model,
            Some(&truth),
            r.identification.as_ref(),
        );
        assert!(
            map.tools_mm.len() >= 2 && map.orientations_deg.len() >= 3,
            "{map:?}"
        );
        let dk = study.scenario.truth.to_vector() - r.model.to_vector();
        let mut checked = 0;
        for o in &map.offsets {
            let geometry = r.model.apply_to(&study.machine.geometry(o.tool_mm));
            let reference = study
                .plan
                .resolve(&o.reference)
                .expect("test")
                .center_pose();
            let j0 = tip_sensitivity(&geometry, &reference).expect("a regular pose");
            for p in map
                .points
                .iter()
                .filter(|p| p.tool_mm == o.tool_mm)
                .step_by(13)
            {
                let pose = Pose::from_xyz_abc_deg(p.xyz_mm, [p.ab_deg[0], p.ab_deg[1], 0.0]);
                let j = tip_sensitivity(&geometry, &pose).expect("a regular pose");
                let linear = (j - j0) * dk * 1e3;
                let e = p.error_um.expect("a truth");
                for k in 0..3 {
                    assert!(
                        (e[k] - linear[k]).abs() < 0.01 * linear.norm() + 0.05,
                        "{scheme} at {:?} {:?}: {e:?} µm against {linear:?} µm",
                        p.xyz_mm,
                        p.ab_deg
                    );
                }
                checked += 1;
            }
        }
        assert!(checked > 50, "{checked}");
        if scheme != Scheme::Default {
            let s = map.worst_sigma_um.expect("a covariance");
            assert!(s.is_finite() && s > 0.0, "{scheme}: σ {s}");
        }
        if scheme == Scheme::Proposed {
            for o in &map.offsets {
                let b = o.blind_um.expect("a blind part");
                assert!(
                    b[2].abs() > 1.0 && b[0].hypot(b[1]) < 0.01 * b[2].abs(),
                    "the blind common Z moves the tip along Z only: {b:?}"
                );
            }
            // Touching off removes a common shift of the base whole: the model moved along
            // the blind direction by 0.1 mm leaves the zeroed map as it was (to its second
            // order, nanometres).
            let mut shifted = r.model;
            for q in &mut shifted.dq_mm {
                q[2] += 0.1;
            }
            let other = workspace_map(&study.machine, &study.plan, &shifted, Some(&truth), None);
            assert_eq!(other.points.len(), map.points.len());
            for (a, b) in map.points.iter().zip(&other.points) {
                let (ea, eb) = (a.error_um.expect("e"), b.error_um.expect("e"));
                for k in 0..3 {
                    assert!(
                        (ea[k] - eb[k]).abs() < 0.05,
                        "{:?}: {ea:?} {eb:?}",
                        a.xyz_mm
                    );
                }
            }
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
    assert_eq!(
        with.meshes.len() - without.meshes.len(),
        map.worst_per_position(false).len()
    );
    assert!(
        with.labels
            .iter()
            .any(|l| l.text.starts_with("workspace tip error")),
        "no legend line for the map"
    );
}
