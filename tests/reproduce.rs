//! The Section IV experiment on the built-in study reproduces the paper's findings.

use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::Machine;
use hexacal::study::{Study, StudyOptions};

fn study() -> Study {
    let plan = TestPlan::builtin();
    let options = StudyOptions::standard(&plan);
    Study::run(
        Machine::builtin(),
        plan,
        Scenario::builtin(),
        &options,
        &|_| {},
    )
    .expect("study")
}

#[test]
fn built_in_study_reproduces_table_iii_and_fig_7() {
    let s = study();
    let get = |sc: Scheme| s.result(sc).expect("scheme present");
    let (default, conv_a, conv_b, proposed) = (
        get(Scheme::Default),
        get(Scheme::ConvA),
        get(Scheme::ConvB),
        get(Scheme::Proposed),
    );

    let id = |r: &hexacal::study::SchemeResult| r.identification.clone().expect("identified");
    let p = id(proposed);
    assert_eq!(p.observability.rank, 23);
    assert_eq!(p.observability.blind_directions.len(), 1);
    assert!(
        p.observability.blind_directions[0]
            .name
            .starts_with("common Z shift of all six base joints")
    );
    assert_eq!(id(conv_a).observability.rank, 18);
    assert_eq!(id(conv_b).observability.rank, 18);
    for r in [conv_a, conv_b, proposed] {
        let i = id(r);
        assert!(
            i.converged && i.iterations() <= 6,
            "{}: {} iterations",
            r.scheme,
            i.iterations()
        );
        // The ordinary fit reaches noise plus unmodelled error: about a micrometre. The
        // weighted step after it leaves the set-up's share in the residual (a few µm), which
        // the budget explains.
        let ordinary = i
            .history
            .iter()
            .rev()
            .find(|h| !h.weighted)
            .expect("ordinary");
        assert!(
            ordinary.rms_um < 3.0,
            "{}: RMS {}",
            r.scheme,
            ordinary.rms_um
        );
        assert!(
            i.history.last().is_some_and(|h| h.weighted)
                && (0.3..2.0).contains(&i.uncertainty.chi2_per_dof),
            "{}: σ {}, χ²/dof {}",
            r.scheme,
            i.uncertainty.residual_sigma_um,
            i.uncertainty.chi2_per_dof
        );
    }

    let e = |r: &hexacal::study::SchemeResult| r.evaluation.clone();
    let (ed, ea, eb, ep) = (e(default), e(conv_a), e(conv_b), e(proposed));
    // Default numbers of the order of Table III's Default column.
    assert!(
        (20.0..200.0).contains(&ed.mean_center_deviation_um()),
        "{}",
        ed.mean_center_deviation_um()
    );
    assert!(
        (30.0..80.0).contains(&ed.mean_radial_um()),
        "{}",
        ed.mean_radial_um()
    );
    assert!(
        (15.0..80.0).contains(&ed.mean_circularity_um()),
        "{}",
        ed.mean_circularity_um()
    );
    // Work offset zeroed at position a in every column.
    for ev in [&ed, &ea, &eb, &ep] {
        assert!(
            ev.positions[0].center_deviation_um < 0.5,
            "{}: {}",
            ev.scheme,
            ev.positions[0].center_deviation_um
        );
    }
    // Proposed centre deviation well under both conventional schemes (paper: 8.6 vs 47.9, 43.1).
    assert!(ep.mean_center_deviation_um() * 3.0 < ea.mean_center_deviation_um());
    assert!(ep.mean_center_deviation_um() * 3.0 < eb.mean_center_deviation_um());
    assert!(ep.mean_center_deviation_um() < 15.0);
    // All three calibrations cut the mean radial error and the circularity.
    for ev in [&ea, &eb, &ep] {
        assert!(
            ev.mean_radial_um().abs() < ed.mean_radial_um().abs() / 3.0,
            "{}",
            ev.scheme
        );
        assert!(
            ev.mean_circularity_um() < ed.mean_circularity_um() / 3.0,
            "{}",
            ev.scheme
        );
    }
    // Fig. 7: flatness and parallelity well under the conventional schemes'.
    for ev in [&ea, &eb] {
        assert!(
            ep.flatness.flatness_um * 3.0 < ev.flatness.flatness_um,
            "{} flatness",
            ev.scheme
        );
        assert!(
            ep.parallelity.parallelity_um * 2.0 < ev.parallelity.parallelity_um,
            "{} parallelity",
            ev.scheme
        );
    }
}

#[test]
fn a_study_is_deterministic() {
    let a = study();
    let b = study();
    for (x, y) in a.results.iter().zip(&b.results) {
        assert_eq!(x.model, y.model);
        assert_eq!(x.evaluation.positions, y.evaluation.positions);
    }
}
