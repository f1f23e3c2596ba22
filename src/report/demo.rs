//! The customer demo's story, as data: what each step shows (scheme, test, iteration) and its
//! caption with the study's own figures. The uncalibrated machine, what the conventional
//! schemes leave, then Proposed iteration by iteration down to what it leaves. The app's demo
//! and `snapshot --animate demo` both play it.

use crate::evaluation::IterationSel;
use crate::measurement::Scheme;
use crate::report::fmt_1;
use crate::study::Study;

/// One step of the story.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoStep {
    /// The scheme shown.
    pub scheme: Scheme,
    /// The test shown.
    pub test: String,
    /// The iteration shown.
    pub iteration: IterationSel,
    /// The caption: a title, then a line or two, each short enough for the narrowest view.
    pub caption: Vec<String>,
    /// How long it is held, seconds.
    pub hold_s: f32,
}

/// The longest caption line, characters: it fits the 3D view of a 1280 px window.
pub const CAPTION_CHARS: usize = 50;

/// `text` broken at spaces into lines of at most [`CAPTION_CHARS`].
fn wrap(text: &str) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= CAPTION_CHARS => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

fn caption(title: String, body: &str) -> Vec<String> {
    let mut c = vec![title];
    c.extend(wrap(body));
    c
}

/// The story of `study`. Empty when the study has no jig test to show.
pub fn story(study: &Study) -> Vec<DemoStep> {
    let table = crate::report::table3(study);
    let Some(centres) = table.sections.first() else {
        return Vec::new();
    };
    let mean = |s: Scheme| -> Option<f64> {
        let col = table.schemes.iter().position(|x| *x == s)?;
        centres.mean.cells.get(col)?.value_um
    };
    // The test shown: where the uncalibrated machine is worst of the evaluated positions, so
    // that the error the calibration removes is plain to see.
    let default_col = table.schemes.iter().position(|x| *x == Scheme::Default);
    let test = centres
        .rows
        .iter()
        .filter_map(|r| Some((r.label.clone(), r.cells.get(default_col?)?.value_um?)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(t, _)| t)
        .or_else(|| study.plan.test_names().into_iter().next());
    let Some(test) = test else {
        return Vec::new();
    };
    let at = |s: Scheme, i: IterationSel| -> Option<f64> {
        study
            .test_figure(s, &test, i)
            .ok()
            .flatten()
            .map(|f| f.center_deviation_um)
    };
    let um = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{} µm", fmt_1(v)));
    let mut steps = vec![DemoStep {
        scheme: Scheme::Default,
        test: test.clone(),
        iteration: IterationSel::Last,
        caption: caption(
            "The machine as built, uncalibrated".into(),
            &format!(
                "Its jig tests miss their centres by {} on average; test {test} by {}.",
                um(mean(Scheme::Default)),
                um(at(Scheme::Default, IterationSel::Last))
            ),
        ),
        hold_s: 5.0,
    }];
    for (s, how) in [
        (Scheme::ConvA, "the ball under the spindle, one orientation"),
        (Scheme::ConvB, "the ball under the spindle, tilted tool"),
    ] {
        if study
            .result(s)
            .and_then(|r| r.identification.as_ref())
            .is_none()
        {
            continue;
        }
        steps.push(DemoStep {
            scheme: s,
            test: test.clone(),
            iteration: IterationSel::Last,
            caption: caption(
                format!("{}: a conventional calibration", s.label()),
                &format!(
                    "With {how}, it leaves {} on average; test {test} {}.",
                    um(mean(s)),
                    um(at(s, IterationSel::Last))
                ),
            ),
            hold_s: 4.0,
        });
    }
    let proposed = study
        .result(Scheme::Proposed)
        .and_then(|r| r.identification.as_ref());
    let iterations = proposed.map_or(0, |id| id.iterations());
    if iterations > 0 {
        for i in 0..=iterations {
            let weighted = proposed
                .and_then(|id| id.history.get(i))
                .is_some_and(|h| h.weighted);
            steps.push(DemoStep {
                scheme: Scheme::Proposed,
                test: test.clone(),
                iteration: IterationSel::Index(i),
                caption: caption(
                    format!("Proposed, iteration {i} of {iterations}"),
                    &format!(
                        "Test {test}'s centre deviation: {}{}",
                        um(at(Scheme::Proposed, IterationSel::Index(i))),
                        if i == 0 {
                            " before the first step.".to_string()
                        } else if weighted {
                            ", the step weighted by the uncertainty budget.".to_string()
                        } else {
                            ".".to_string()
                        }
                    ),
                ),
                hold_s: 2.5,
            });
        }
        let (before, after) = (mean(Scheme::Default), mean(Scheme::Proposed));
        let factor = match (before, after) {
            (Some(b), Some(a)) if a > 0.0 => format!(", {:.0} times less", b / a),
            _ => String::new(),
        };
        let conventional: Vec<String> = [Scheme::ConvA, Scheme::ConvB]
            .into_iter()
            .filter_map(|s| mean(s).map(|v| format!("{} {}", s.label(), um(Some(v)))))
            .collect();
        steps.push(DemoStep {
            scheme: Scheme::Proposed,
            test,
            iteration: IterationSel::Last,
            caption: caption(
                format!("Proposed leaves {} on average", um(after)),
                &format!(
                    "From {} uncalibrated{factor}{}.",
                    um(before),
                    if conventional.is_empty() {
                        String::new()
                    } else {
                        format!(
                            "; the conventional schemes leave {}",
                            conventional.join(", ")
                        )
                    }
                ),
            ),
            hold_s: 6.0,
        });
    }
    steps
}

/// The step shown `t` seconds into the story, looping: its index, the step, and the seconds
/// it still holds.
pub fn step_at(steps: &[DemoStep], t: f32) -> Option<(usize, &DemoStep, f32)> {
    let total: f32 = steps.iter().map(|s| s.hold_s).sum();
    if steps.is_empty() || total <= 0.0 {
        return None;
    }
    let mut t = t.rem_euclid(total);
    for (k, s) in steps.iter().enumerate() {
        if t < s.hold_s {
            return Some((k, s, s.hold_s - t));
        }
        t -= s.hold_s;
    }
    steps.last().map(|s| (steps.len() - 1, s, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn captions_wrap_to_the_view_and_the_story_loops() {
        let lines = wrap(
            "Its jig tests miss their centres by 111.2 µm on average; test k by 222.9 µm, which a part would show.",
        );
        assert!(lines.len() >= 2);
        assert!(
            lines.iter().all(|l| l.chars().count() <= CAPTION_CHARS),
            "{lines:?}"
        );
        let step = |hold_s| DemoStep {
            scheme: Scheme::Default,
            test: "a".into(),
            iteration: IterationSel::Last,
            caption: vec![],
            hold_s,
        };
        let steps = [step(1.0), step(2.0)];
        assert_eq!(step_at(&steps, 0.5).map(|s| (s.0, s.2)), Some((0, 0.5)));
        assert_eq!(step_at(&steps, 1.5).map(|s| s.0), Some(1));
        assert_eq!(step_at(&steps, 3.2).map(|s| s.0), Some(0));
        assert!(step_at(&[], 1.0).is_none());
    }
}
