//! The Monte Carlo of the schemes: deterministic for a seed, truths drawn from the scenario's
//! σ, the paper's conclusion in the distributions, and the command's files and refusals.

mod common;

use common::hexacal;

use hexacal::measurement::{Scenario, TestPlan};
use hexacal::model::Machine;
use hexacal::study::montecarlo::{MonteCarloError, monte_carlo, run_scenario};

fn run(runs: usize, seed: u64) -> hexacal::study::montecarlo::MonteCarlo {
    monte_carlo(
        &Machine::builtin(),
        &TestPlan::builtin(),
        &Scenario::builtin(),
        runs,
        seed,
        &|_| {},
    )
    .expect("monte carlo")
}

#[test]
fn the_same_seed_gives_the_same_runs_and_another_seed_others() {
    let a = run(4, 11);
    let b = run(4, 11);
    assert_eq!(a, b);
    let c = run(4, 12);
    // Runs 1–3 of seed 11 are runs 0–2 of seed 12: the same, run by run.
    assert_eq!(a.runs[1..], c.runs[..3]);
    assert_ne!(a.runs[0], c.runs[3]);
}

#[test]
fn each_truth_is_drawn_from_the_scenarios_sigma() {
    let base = Scenario::builtin();
    let s = base.random_sigma_um;
    assert_eq!((s.dl, s.dq, s.dp), (50.0, 100.0, 3.0));
    let (mut sum2, mut n) = (0.0, 0.0);
    for seed in 0..200 {
        let t = run_scenario(&base, seed);
        assert_eq!(t.seed, seed);
        for q in t.truth.dq_mm {
            for v in q {
                sum2 += (v * 1e3).powi(2);
                n += 1.0;
            }
        }
    }
    let sigma = (sum2 / n).sqrt();
    assert!((sigma - 100.0).abs() < 5.0, "ΔQ drawn with σ {sigma} µm");
}

#[test]
fn over_random_truths_proposed_beats_the_conventional_schemes_on_centre_deviation() {
    let mc = run(8, 3);
    let d = |name: &str| {
        mc.distributions
            .iter()
            .find(|d| d.figure == name)
            .unwrap_or_else(|| panic!("no {name}"))
            .clone()
    };
    for f in &mc.distributions {
        assert!(f.p5 <= f.median && f.median <= f.p95, "{f:?}");
    }
    let ratio = d("proposed/conv-a.mean_center_deviation");
    assert!(ratio.p95 < 1.0, "{ratio:?}");
    assert!(
        d("proposed.mean_center_deviation_um").median
            < d("default.mean_center_deviation_um").median
    );
}

#[test]
fn a_scenario_without_random_sigma_or_a_zero_run_count_is_refused() {
    let mut s = Scenario::builtin();
    s.random_sigma_um = Default::default();
    let e = monte_carlo(&Machine::builtin(), &TestPlan::builtin(), &s, 3, 1, &|_| {});
    assert!(matches!(e, Err(MonteCarloError::NoRandomSection(_))));
    assert!(
        e.err()
            .is_some_and(|e| e.to_string().contains("[truth.random]"))
    );
    let e = monte_carlo(
        &Machine::builtin(),
        &TestPlan::builtin(),
        &Scenario::builtin(),
        0,
        1,
        &|_| {},
    );
    assert!(matches!(e, Err(MonteCarloError::Runs(0))));
}

#[test]
fn the_command_writes_json_and_csv_and_never_over_a_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, out, err) = hexacal(
        &["montecarlo", "--runs", "3", "--json", "--csv", "mc.csv"],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["runs"].as_array().map(Vec::len), Some(3));
    assert!(v["distributions"].as_array().is_some_and(|d| d.len() > 30));
    let csv = std::fs::read_to_string(d.join("mc.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 3 * 4);
    assert!(csv.starts_with("run,seed,scheme,mean_center_deviation_um"));
    let (code, _, err) = hexacal(&["montecarlo", "--runs", "3", "--csv", "mc.csv"], d);
    assert_ne!(code, 0);
    assert!(err.contains("not overwritten"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("mc.csv")).expect("csv"), csv);
    let (code, _, err) = hexacal(&["montecarlo", "--runs", "0"], d);
    assert_ne!(code, 0);
    assert!(err.contains("--runs"), "{err}");
}

#[test]
fn the_box_plots_come_as_a_plot_and_in_the_report() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (code, _, err) = hexacal(&["plot", "montecarlo", "--out", "mc.png"], d);
    assert_ne!(code, 0);
    assert!(err.contains("--runs"), "{err}");
    let (code, _, err) = hexacal(
        &[
            "plot",
            "montecarlo",
            "--cpu",
            "--runs",
            "4",
            "--size",
            "480x360",
            "--out",
            "mc.png",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let img = image::open(d.join("mc.png")).expect("png").to_rgba8();
    // The width asked for; the box plots' rows drawn whole, the image taller where they need.
    let (w, h) = img.dimensions();
    assert!(w == 480 && h >= 360, "{w}×{h}");
    let (code, _, err) = hexacal(
        &["report", "--cpu", "--montecarlo", "4", "--out", "r.html"],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(d.join("r.html")).expect("report");
    assert!(html.contains("<h2>Monte Carlo of the schemes</h2>"));
    assert!(html.contains("proposed/conv-a.mean_center_deviation"));
}

#[test]
fn the_app_runs_a_monte_carlo_off_the_ui_thread_and_shows_its_box_plots() {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    let study = hexacal::study::compute_study(&Default::default()).expect("study");
    let mut h: Harness<'static, hexacal::app::HexacalApp> =
        common::app::window(study, Default::default());
    h.get_by_label("Monte Carlo").click();
    h.run_steps(2);
    h.get_by_label_contains("No Monte Carlo yet");
    h.get_by_label("20").click();
    h.run_steps(1);
    h.get_by_label("Run").click();
    for _ in 0..1000 {
        h.run_steps(1);
        if h.state().montecarlo().is_some() {
            break;
        }
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_eq!(h.state().montecarlo().map(|m| m.runs.len()), Some(20));
    h.run_steps(2);
    h.get_by_label_contains("20 runs from seed 1");
}

/// The stated σ hold: over 200 random truths, set-ups and noise draws, the 95 % interval of
/// each principal observable combination of the stated covariance holds the truth in 90–98 %
/// of the combinations, and the error's χ² per degree of freedom averages near 1, for every
/// calibrated scheme; and for Proposed the tool tip's error at the plan's test centres. (The
/// conventional schemes' tip σ do not cover their blind directions, which no work offset
/// removes. `σ²(AᵀA)⁺` from the residual alone held the parameters in a few per cent: the
/// per-test set-up errors do not average out.)
#[test]
fn the_stated_sigma_covers_the_truth_in_95_per_cent_of_200_runs() {
    let mc = run(200, 1);
    assert_eq!(mc.coverage.len(), 3, "{:?}", mc.coverage);
    for c in &mc.coverage {
        assert_eq!(c.runs, 200, "{c:?}");
        assert!(
            (0.90..=0.98).contains(&c.covered_95),
            "{:?}: {:.1} % covered",
            c.scheme,
            c.covered_95 * 100.0
        );
        assert!(
            (0.8..=1.25).contains(&c.mean_chi2_per_dof),
            "{:?}: mean χ²/dof {:.2}",
            c.scheme,
            c.mean_chi2_per_dof
        );
    }
    let proposed = mc
        .coverage
        .iter()
        .find(|c| c.scheme == hexacal::measurement::Scheme::Proposed)
        .expect("Proposed");
    assert_eq!(proposed.dof, 23);
    // What it means for the machine: where the true machine's tool goes at the plan's test
    // centres (tilted, both tools), work offset zeroed per tool, against the σ of that
    // prediction (the parameters' and the platform joints' ΔP, which move the tip too).
    let tip = mc
        .tip_coverage
        .iter()
        .find(|c| c.scheme == hexacal::measurement::Scheme::Proposed)
        .expect("Proposed's tip");
    assert_eq!(tip.runs, 200, "{tip:?}");
    assert!(
        (0.90..=0.98).contains(&tip.covered_95) && (0.8..=1.25).contains(&tip.mean_chi2_per_dof),
        "{tip:?}"
    );
}
