//! Blind directions on the machine, checked by simulation: moving the machine along a scheme's
//! blind direction leaves its ball-bar readings unchanged to first order (a central difference
//! of ±10 µm about the design machine, noise and set-up drawn the same: < 1 nm), while the
//! weakest observable direction moves them. (About a machine that already has errors, the bar
//! is no longer exactly in the circle's plane, and a common Z shift shows at 10⁻³.)

mod common;

use hexacal::calibration::centre::compensate_centre;
use hexacal::measurement::ballbar::{SamplingOptions, simulate};
use hexacal::measurement::{Scenario, Scheme};
use hexacal::model::KinematicParams;
use hexacal::model::params::{PARAM_COUNT, ParamVector, param_name};

/// 10 µm along `v`, mm.
const STEP_MM: f64 = 0.010;

fn readings(study: &hexacal::study::Study, scheme: Scheme, truth: &KinematicParams) -> Vec<f64> {
    // The bar read exactly: its 0.1 µm resolution would hide (or fake) a nanometre.
    let mut scenario = Scenario {
        truth: *truth,
        ..study.scenario.clone()
    };
    scenario.ballbar.resolution_um = 0.0;
    scenario.platform_errors = Default::default();
    let sampling = SamplingOptions {
        samples_per_circle: 90,
        directions: study.plan.directions.clone(),
    };
    let set = simulate(
        &study.machine,
        &study.plan,
        &study.plan.resolved_tests(),
        &scenario,
        scheme,
        &KinematicParams::zero(),
        &sampling,
        7,
    )
    .expect("simulate");
    // What the scheme fits: Conv-A takes each trace's centre shift out first (eq. 6).
    set.traces
        .iter()
        .flat_map(|t| {
            if !scheme.center_compensated() {
                return t.deviation_um.clone();
            }
            let unit: Vec<[f64; 2]> = t
                .angles_deg
                .iter()
                .map(|a| [a.to_radians().cos(), a.to_radians().sin()])
                .collect();
            let mm: Vec<f64> = t.deviation_um.iter().map(|d| d * 1e-3).collect();
            compensate_centre(&unit, &mm, set.radius_mm)
                .into_iter()
                .map(|d| d * 1e3)
                .collect()
        })
        .collect()
}

/// The largest first-order change of a reading for `STEP_MM` along `v` about the design
/// machine: half the difference between +`STEP_MM` and −`STEP_MM` (second order cancels).
fn largest_change(study: &hexacal::study::Study, scheme: Scheme, v: &ParamVector) -> f64 {
    let at = |s: f64| readings(study, scheme, &KinematicParams::from_vector(&(v * s)));
    let (plus, minus) = (at(STEP_MM), at(-STEP_MM));
    plus.iter()
        .zip(&minus)
        .map(|(a, b)| (a - b).abs() / 2.0)
        .fold(0.0, f64::max)
}

fn vector_of(components: &[(String, f64)]) -> ParamVector {
    let mut v = ParamVector::zeros();
    for (name, c) in components {
        let i = (0..PARAM_COUNT)
            .find(|&i| param_name(i) == *name)
            .expect("a parameter name");
        v[i] = *c;
    }
    v
}

#[test]
fn moving_the_truth_along_a_blind_direction_leaves_every_reading_within_a_nanometre() {
    let study = common::builtin_study();
    for scheme in [Scheme::ConvA, Scheme::ConvB, Scheme::Proposed] {
        let id = study
            .result(scheme)
            .and_then(|r| r.identification.as_ref())
            .expect("identification");
        assert!(!id.observability.blind_directions.is_empty(), "{scheme}");
        for b in &id.observability.blind_directions {
            let change_um = largest_change(study, scheme, &vector_of(&b.components));
            assert!(
                change_um < 1e-3,
                "{scheme}, {}: a reading moved {:.3} nm for 10 µm",
                b.name,
                change_um * 1e3
            );
        }
        // The weakest direction the scheme does see moves the readings by far more.
        let weakest = id
            .observability
            .basis
            .last()
            .expect("an observable direction");
        let seen_um = largest_change(study, scheme, weakest);
        assert!(
            seen_um > 0.01,
            "{scheme}: the weakest observable direction moved the readings only {seen_um} µm"
        );
    }
}

#[test]
fn shown_on_the_machine_the_base_moves_along_the_direction_magnified() {
    use hexacal::scene::{BLIND_STEP_UM, BlindView, ViewState, build, shown_directions};
    let study = common::builtin_study();
    let view = ViewState::default();
    let still = build(study, &view).expect("scene");
    let shown = shown_directions(study, Scheme::Proposed);
    // The common Z shift, then the weakest direction seen.
    assert_eq!(shown.len(), 2);
    assert!(
        shown[0].name.contains("common Z shift"),
        "{}",
        shown[0].name
    );
    assert!(shown[1].sigma_um.is_some_and(|s| s > 0.0));
    let moved = build(
        study,
        &ViewState {
            blind: Some(BlindView {
                direction: 0,
                amount: 1.0,
            }),
            ..view.clone()
        },
    )
    .expect("scene");
    let expected_mm =
        (BLIND_STEP_UM * 1e-3 * f64::from(view.magnification) * shown[0].vector[8]) as f32;
    for ((a, _), (b, _)) in still.facts.strut_ends.iter().zip(&moved.facts.strut_ends) {
        let d = *b - *a;
        assert!(
            (d.z - expected_mm).abs() < 1e-3 && d.x.abs() < 1e-3 && d.y.abs() < 1e-3,
            "a base joint moved {d:?}, expected {expected_mm} mm up"
        );
    }
    assert!(
        moved
            .labels
            .iter()
            .any(|l| l.text.starts_with("ball-bar reading, first order")),
        "no reading beside the machine"
    );
}
