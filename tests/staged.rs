//! A study of some schemes first (what a what-if edit computes for the views on screen): those
//! schemes are the whole study's, bit for bit, the others are pending and refused by the views
//! until the study is completed, and the completed study is the whole one.

mod common;

use std::sync::Mutex;

use hexacal::evaluation::jig::{IterationSel, JigError};
use hexacal::measurement::plan::Direction;
use hexacal::measurement::{Scenario, Scheme, TestPlan};
use hexacal::model::Machine;
use hexacal::study::{Study, StudyOptions};

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("json")
}

/// The built-in scenario with dL1 moved by `dl_mm` (a what-if edit).
fn edited(dl_mm: f64) -> Scenario {
    let mut s = Scenario::builtin();
    s.truth.dl_mm[0] += dl_mm;
    s
}

/// A study of `schemes` of `scenario` after `previous`, and what it said.
fn some_schemes(
    scenario: &Scenario,
    previous: Option<&Study>,
    schemes: &[Scheme],
) -> (Study, Vec<String>) {
    let plan = TestPlan::builtin();
    let options = StudyOptions::standard(&plan);
    let said = Mutex::new(Vec::new());
    let progress = |m: &str| said.lock().expect("lock").push(m.to_string());
    let study = Study::run_schemes_after(
        Machine::builtin(),
        plan,
        scenario.clone(),
        &options,
        &progress,
        previous,
        schemes,
    )
    .expect("study");
    (study, said.into_inner().expect("lock"))
}

/// The whole study of `scenario`, from scratch.
fn whole(scenario: &Scenario) -> Study {
    let plan = TestPlan::builtin();
    let options = StudyOptions::standard(&plan);
    Study::run(
        Machine::builtin(),
        plan,
        scenario.clone(),
        &options,
        &|_| {},
    )
    .expect("study")
}

/// `study` completed, and what the completion said.
fn completed(study: &Study) -> (Study, Vec<String>) {
    let said = Mutex::new(Vec::new());
    let progress = |m: &str| said.lock().expect("lock").push(m.to_string());
    let done = study
        .complete(&progress, &|| false)
        .expect("completion")
        .expect("not cancelled");
    (done, said.into_inner().expect("lock"))
}

#[test]
fn the_schemes_asked_for_are_the_whole_studys_and_the_completion_is_the_whole_study() {
    let scenario = edited(0.03);
    let fresh = whole(&scenario);
    let (first, _) = some_schemes(&scenario, None, &[Scheme::Proposed, Scheme::Default]);
    assert_eq!(first.pending(), [Scheme::ConvA, Scheme::ConvB]);
    assert!(!first.is_complete());
    let computed: Vec<Scheme> = first.results.iter().map(|r| r.scheme).collect();
    assert_eq!(
        computed,
        [Scheme::Default, Scheme::Proposed],
        "in Scheme::ALL order"
    );
    for r in &first.results {
        let same = fresh.result(r.scheme).expect("in the whole study");
        assert_eq!(json(r), json(same), "{:?}", r.scheme);
    }
    let (done, said) = completed(&first);
    assert!(done.is_complete() && done.pending().is_empty());
    assert_eq!(json(&done), json(&fresh));
    // Only the pending schemes were computed by the completion.
    assert!(said.iter().all(|m| !m.starts_with("Proposed")), "{said:?}");
    assert!(said.iter().any(|m| m.starts_with("Conv-A")), "{said:?}");
}

#[test]
fn a_pending_scheme_is_refused_by_the_views_not_shown_as_the_uncalibrated_machine() {
    let (first, _) = some_schemes(&edited(0.02), None, &[Scheme::Default]);
    let test = &first.plan.tests[0].name;
    for scheme in [Scheme::ConvA, Scheme::ConvB, Scheme::Proposed] {
        assert!(first.result(scheme).is_none());
        let view = first.trace_views(scheme, test, &[Direction::Ccw], IterationSel::Last);
        assert_eq!(view, Err(JigError::Pending(scheme)));
        assert_eq!(
            first.test_figures(scheme, IterationSel::Last),
            Err(JigError::Pending(scheme))
        );
    }
    let default = first
        .trace_views(Scheme::Default, test, &[Direction::Ccw], IterationSel::Last)
        .expect("the uncalibrated machine's jig test");
    assert_eq!(default.len(), 1);
    // The uncalibrated machine's jig views need no result of its own: the same with it pending.
    let (other, _) = some_schemes(&edited(0.02), None, &[Scheme::Proposed]);
    assert!(other.pending().contains(&Scheme::Default));
    let pending_default = other
        .trace_views(Scheme::Default, test, &[Direction::Ccw], IterationSel::Last)
        .expect("the uncalibrated machine's jig test");
    assert_eq!(pending_default, default);
    assert_eq!(
        other.test_figures(Scheme::Default, IterationSel::Last),
        first.test_figures(Scheme::Default, IterationSel::Last)
    );
}

#[test]
fn edits_in_a_row_take_over_what_the_earlier_studies_prepared_for_the_pending_schemes() {
    let start = common::builtin_study();
    // The view shows Default alone: the calibrations are left pending, twice.
    let (one, _) = some_schemes(&edited(0.01), Some(start), &[Scheme::Default]);
    let (two, said) = some_schemes(&edited(0.02), Some(&one), &[Scheme::Default, Scheme::ConvB]);
    // Conv-B took over from the study before the first edit, through the first.
    assert!(
        said.iter()
            .any(|m| m.starts_with("Conv-B")
                && m.ends_with("(from the previous study's first pass)")),
        "{said:?}"
    );
    let (done, said) = completed(&two);
    for scheme in ["Conv-A", "Proposed"] {
        assert!(
            said.iter()
                .any(|m| m.starts_with(scheme)
                    && m.ends_with("(from the previous study's first pass)")),
            "{scheme} takes over: {said:?}"
        );
    }
    assert_eq!(json(&done), json(&whole(&edited(0.02))));
}

#[test]
fn a_cancelled_completion_gives_nothing_and_a_whole_study_completes_as_itself() {
    let (first, _) = some_schemes(&edited(0.04), None, &[Scheme::Default]);
    let cancelled = first.complete(&|_| {}, &|| true).expect("no error");
    assert!(cancelled.is_none());
    assert!(!first.is_complete(), "the study itself is unchanged");
    let start = common::builtin_study();
    assert!(start.is_complete());
    let same = start
        .complete(&|_| {}, &|| true)
        .expect("no error")
        .expect("nothing to compute, nothing to cancel");
    assert_eq!(json(&same), json(start));
}
