//! ISO 230-4 figures and ranked diagnostics of the built-in study's tests, against the jig
//! tests and the truth they come from.

mod common;

use hexacal::evaluation::IterationSel;
use hexacal::measurement::Scheme;
use hexacal::measurement::plan::Direction;
use hexacal::model::KinematicParams;
use hexacal::model::params::{PARAM_COUNT, param_name};

#[test]
fn the_contributions_explain_the_uncalibrated_jig_test_and_are_ranked() {
    let study = common::builtin_study();
    for test in ["a", "d", "m"] {
        let d = hexacal::report::diagnostics(study, Scheme::Proposed, test, Direction::Ccw)
            .expect("diagnostics");
        assert!(!d.contributions.is_empty());
        for w in d.contributions.windows(2) {
            assert!(w[0].rms_um >= w[1].rms_um, "not ranked: {w:?}");
        }
        // The parts add up to what was measured: every parameter's and the unexplained part
        // sum to the jig test's RMS, their shares to 100 %, and each strut's joint part is its
        // members' sum.
        assert!(d.of_measurement, "{test}");
        let parts: f64 =
            d.contributions.iter().map(|c| c.part_um).sum::<f64>() + d.unexplained_part_um;
        assert!(
            (parts - d.measured_rms_um).abs() <= 1e-9 * d.measured_rms_um,
            "test {test}: parts {parts} µm against {} µm measured",
            d.measured_rms_um
        );
        let share: f64 =
            d.contributions.iter().map(|c| c.share_pct).sum::<f64>() + d.unexplained_share_pct;
        assert!((share - 100.0).abs() < 1e-6, "shares add to {share}");
        let struts: f64 = d.struts.iter().map(|s| s.part_um).sum::<f64>();
        let params: f64 = d.contributions.iter().map(|c| c.part_um).sum::<f64>();
        assert!((struts - params).abs() < 1e-9 * d.measured_rms_um.max(1.0));
        for s in &d.struts {
            let own: f64 = s.members.iter().map(|c| c.share_pct).sum();
            assert!((own - s.share_pct).abs() < 1e-6, "{s:?}");
            assert!(
                s.words.starts_with("mostly ") && s.words.contains(" µm"),
                "{}",
                s.words
            );
        }
        for w in d.struts.windows(2) {
            assert!(
                w[0].part_um.abs() >= w[1].part_um.abs(),
                "not ranked: {w:?}"
            );
        }
        println!(
            "test {test}: {:.1} µm RMS, unexplained {:.2} µm ({:.1} %)",
            d.measured_rms_um, d.unexplained_part_um, d.unexplained_share_pct
        );
        // The identified model explains most of the measured deviation.
        assert!(
            d.unexplained_share_pct.abs() < 20.0,
            "test {test}: {:.1} % unexplained",
            d.unexplained_share_pct
        );
        // The identified model reproduces the truth's effect on this test up to the noise and
        // what no scheme sees: most of the error's form and size is explained.
        let left = d.unexplained_rms_um.expect("same sampling");
        assert!(
            left < 0.2 * d.jig_rms_um,
            "test {test}: {left} µm of {} µm unexplained",
            d.jig_rms_um
        );
    }
}

#[test]
fn the_largest_contribution_matches_a_finite_difference_of_the_simulation() {
    // The jig test simulated with a truth of that one parameter at its identified value, less
    // the same test with no error (same draws of noise and set-up), is the contribution.
    let study = common::builtin_study();
    let d = hexacal::report::diagnostics(study, Scheme::Proposed, "d", Direction::Ccw)
        .expect("diagnostics");
    let top = &d.contributions[0];
    assert!(top.rms_um > 0.1, "{top:?}");
    let index = (0..PARAM_COUNT)
        .find(|&i| param_name(i) == top.parameter)
        .expect("a parameter name");
    let run = |value_mm: f64| {
        let mut scenario = study.scenario.clone();
        let mut v = KinematicParams::zero().to_vector();
        v[index] = value_mm;
        scenario.truth = KinematicParams::from_vector(&v);
        let experiment = hexacal::evaluation::Experiment {
            machine: &study.machine,
            plan: &study.plan,
            scenario: &scenario,
        };
        let t = study.plan.resolve("d").expect("test d");
        experiment
            .jig_run(&KinematicParams::zero(), &t, &[Direction::Ccw])
            .expect("jig run")
            .traces[0]
            .deviation_um
            .clone()
    };
    let with = run(top.value_um * 1e-3);
    let without = run(0.0);
    let diff: Vec<f64> = with.iter().zip(&without).map(|(a, b)| a - b).collect();
    let rms = (diff.iter().map(|x| x * x).sum::<f64>() / diff.len() as f64).sqrt();
    assert!(
        (rms - top.rms_um).abs() < 0.01 * top.rms_um + 1e-3,
        "{}: simulated {rms} µm, contribution {} µm",
        top.parameter,
        top.rms_um
    );
}

#[test]
fn iso_figures_of_a_jig_test_agree_with_table_iii_circularity() {
    let study = common::builtin_study();
    let views = study
        .trace_views(
            Scheme::Proposed,
            "d",
            &[Direction::Ccw, Direction::Cw],
            IterationSel::Last,
        )
        .expect("views");
    let paths: Vec<(Direction, &[f64], &[f64])> = [Direction::Ccw, Direction::Cw]
        .into_iter()
        .zip(&views)
        .map(|(d, v)| (d, &v.theta[..], &v.measured_um[..]))
        .collect();
    let iso = hexacal::report::iso_230_4(&paths, study.plan.radius_mm);
    assert_eq!(iso.directions.len(), 2);
    let figure = study
        .test_figure(
            Scheme::Proposed,
            "d",
            hexacal::evaluation::IterationSel::Last,
        )
        .expect("figures")
        .expect("test d");
    let (_, d) = figure
        .directions
        .iter()
        .find(|(dir, _)| dir == "ccw")
        .expect("the CCW run");
    assert!((iso.directions[0].g_um - d.circularity_um).abs() < 1e-9);
    // About the common centre, the zone of both paths is at most their zone about the nominal
    // centre widened by twice the larger centre shift.
    let gb = iso.g_bidirectional_um.expect("G(b)");
    let f_hi = iso
        .directions
        .iter()
        .map(|x| x.f_max_um)
        .fold(f64::MIN, f64::max);
    let f_lo = iso
        .directions
        .iter()
        .map(|x| x.f_min_um)
        .fold(f64::MAX, f64::min);
    let shift = iso
        .directions
        .iter()
        .map(|x| x.centre_um[0].hypot(x.centre_um[1]))
        .fold(0.0, f64::max);
    assert!(
        gb > 0.0 && gb <= f_hi - f_lo + 2.0 * shift + 1e-6,
        "G(b) {gb}"
    );
    let h = iso.hysteresis_um.expect("H");
    assert!(
        h >= 0.0
            && h <= iso
                .directions
                .iter()
                .map(|x| x.f_max_um - x.f_min_um)
                .sum::<f64>()
                + 1e-9
    );
}
