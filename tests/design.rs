//! The plan designer: a designed plan of 10 tests sees as much as Table II's 15 (rank 23 for
//! Proposed, no parameter's predicted σ worse), its predicted σ agrees with the identification's,
//! and the plan it writes is read by reproduce with the same evaluation.

mod common;

use common::hexacal;

use hexacal::measurement::{Scheme, TestPlan};
use hexacal::model::Machine;
use hexacal::study::design::{Criterion, DesignError, design};

#[test]
fn ten_designed_tests_see_every_observable_parameter_better_than_table_ii() {
    let (machine, plan) = (Machine::builtin(), TestPlan::builtin());
    for criterion in [Criterion::D, Criterion::E, Criterion::Cond] {
        let d = design(&machine, &plan, 10, Scheme::Proposed, criterion).expect("design");
        assert_eq!(d.plan.tests.len(), 10);
        assert_eq!((d.rank, d.reference_rank), (23, 23), "{criterion:?}");
        assert!(d.criterion_final >= d.criterion_reference, "{criterion:?}");
        if criterion == Criterion::D {
            for (i, (s, r)) in d.sigma_um.iter().zip(&d.reference_sigma_um).enumerate() {
                assert!(s <= r, "parameter {i}: σ {s} against Table II's {r}");
            }
            // The greedy index grows with every test added.
            for w in d.criterion_by_tests.windows(2) {
                assert!(w[1] >= w[0]);
            }
        }
    }
}

#[test]
fn the_predicted_sigma_of_table_ii_is_the_identifications() {
    // The identification's noise-only σ is its estimated reading noise times the same
    // √diag((AᵀA)⁺) at 360 samples a circle; the designer's at 48, scaled: they agree within a
    // few per cent. (The set-up errors' part of the budget is not the designer's.)
    let study = common::builtin_study();
    let id = study
        .result(Scheme::Proposed)
        .and_then(|r| r.identification.as_ref())
        .expect("identification");
    let d = design(
        &study.machine,
        &study.plan,
        10,
        Scheme::Proposed,
        Criterion::D,
    )
    .expect("design");
    for (i, (p, s)) in d
        .reference_sigma_um
        .iter()
        .zip(&id.uncertainty.noise_only_std_um)
        .enumerate()
    {
        let predicted = p * id.uncertainty.noise_sigma_um;
        assert!(
            (predicted - s).abs() < 0.05 * s,
            "parameter {i}: predicted {predicted} µm, identified {s} µm"
        );
    }
}

#[test]
fn the_written_plan_is_read_by_reproduce_with_the_same_evaluation() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, out, err) = hexacal(&["plan", "design", "--tests", "8", "--out", "p.toml"], d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("0 of 24 parameters have a larger σ") || out.contains("of 24"),
        "{out}"
    );
    let plan = TestPlan::load(&d.join("p.toml")).expect("a plan");
    assert_eq!(plan.tests.len(), 8);
    let builtin = TestPlan::builtin();
    assert_eq!(plan.evaluation.positions, builtin.evaluation.positions);
    assert_eq!(plan.jig, builtin.jig);
    for p in &plan.evaluation.positions {
        assert_eq!(plan.resolve(p), builtin.resolve(p), "{p}");
    }
    let (code, out, err) = hexacal(&["reproduce", "--plan", "p.toml", "--json"], d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let proposed = v["schemes"]
        .as_array()
        .and_then(|s| s.iter().find(|x| x["scheme"] == "proposed"))
        .expect("proposed");
    assert_eq!(proposed["rank"], 23);
    assert_eq!(proposed["positions"].as_array().map(Vec::len), Some(8));
    // Never over a file, and no design for a scheme that measures nothing.
    let (code, _, err) = hexacal(&["plan", "design", "--out", "p.toml"], d);
    assert!(code != 0 && err.contains("not overwritten"), "{err}");
    let (code, _, err) = hexacal(
        &["plan", "design", "--scheme", "default", "--out", "q.toml"],
        d,
    );
    assert!(code != 0 && err.contains("identifies nothing"), "{err}");
    assert!(matches!(
        design(
            &Machine::builtin(),
            &TestPlan::builtin(),
            0,
            Scheme::Proposed,
            Criterion::D
        ),
        Err(DesignError::Count(0))
    ));
}

#[test]
fn the_design_comes_as_a_plot_in_the_report_and_in_the_app() {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, _, err) = hexacal(&["plot", "plan", "--out", "p.png"], d);
    assert!(code != 0 && err.contains("--design"), "{err}");
    let (code, _, err) = hexacal(
        &[
            "plot", "plan", "--cpu", "--design", "6", "--size", "480x400", "--out", "p.png",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(d.join("p.png").is_file());
    let (code, _, err) = hexacal(&["report", "--cpu", "--design", "6", "--out", "r.html"], d);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(d.join("r.html")).expect("report");
    assert!(html.contains("<h2>A designed plan</h2>") && html.contains("<td>p6</td>"));
    // The app: design, then save the plan through the dialog; it reads back.
    let study = common::builtin_study().clone();
    let mut h: Harness<'static, hexacal::app::HexacalApp> =
        common::app::window(study, Default::default());
    h.get_by_label("Plan designer").click();
    h.run_steps(2);
    h.get_by_label("Design").click();
    h.run_steps(3);
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    h.get_by_label_contains("10 tests for Proposed from 243 candidates");
    h.state_mut()
        .set_path_field(1, &d.join("x.toml").display().to_string());
    h.run_steps(1);
    h.get_by_label("Save plan…").click();
    h.run_steps(3);
    h.get_by_label("Save here").click();
    h.run_steps(3);
    let plan = TestPlan::load(&d.join("hexacal-plan-designed.toml")).expect("the saved plan");
    assert_eq!(plan.tests.len(), 10);
    assert_eq!(
        plan.evaluation.positions,
        TestPlan::builtin().evaluation.positions
    );
}

#[test]
fn the_3d_view_draws_each_chosen_test_on_its_ball_among_the_candidates() {
    let study = common::builtin_study();
    let d = design(
        &study.machine,
        &study.plan,
        10,
        Scheme::Proposed,
        Criterion::D,
    )
    .expect("design");
    let overlay = hexacal::scene::overlay_of(&d.plan, &d.candidates);
    // 9 bores × 2 holder heights.
    assert_eq!(overlay.candidates.len(), 18);
    assert_eq!(overlay.chosen.len(), 10);
    for (m, t) in overlay.chosen.iter().zip(&d.plan.tests) {
        let r = d.plan.resolve_spec(t).expect("resolves");
        assert!((m.ball.z as f64 - r.center_mm[2]).abs() < 1e-3);
        // A tilted tool axis leans by the tilt; an upright one points up.
        let tilt = m.axis.z.clamp(-1.0, 1.0).acos().to_degrees();
        assert!(
            tilt <= 15.0 && (t.a_deg != 0.0 || t.b_deg != 0.0) == (tilt > 1.0),
            "{t:?}"
        );
    }
    let mut view = hexacal::scene::ViewState::default();
    let without = hexacal::scene::build(study, &view).expect("scene");
    view.plan = Some(std::sync::Arc::new(overlay.clone()));
    let with = hexacal::scene::build(study, &view).expect("scene");
    assert_eq!(
        with.meshes.len() - without.meshes.len(),
        overlay.candidates.len() + 3 * overlay.chosen.len()
    );
}
