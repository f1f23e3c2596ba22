//! Before and after a compensation: per test, the circularity and the centre deviation measured
//! before it and after it, Table III's rows (centre deviation with the work offset zeroed at the
//! first evaluation position, as Section IV does), the improvement, and the after-measurement
//! beside what the identified model predicted for it: the part of the before-measurement the
//! model could not explain (the fit residual), which is what a compensated machine should read.

use serde::Serialize;

use crate::evaluation::metrics::circle_metrics;
use crate::measurement::plan::TestPlan;
use crate::measurement::traces::TraceSet;

/// One test's figures from one measurement, µm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Figures {
    /// Circularity G about the least-squares centre, the larger of the directions.
    pub circularity_um: f64,
    /// Centre deviation with the work offset zeroed at the reference test.
    pub center_deviation_um: f64,
    /// Centre deviation as measured.
    pub center_deviation_raw_um: f64,
    /// Mean radial error, both directions.
    pub mean_radial_um: f64,
}

/// One test before and after.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VerifyRow {
    /// Test name.
    pub test: String,
    /// Before the compensation.
    pub before: Figures,
    /// After it.
    pub after: Figures,
    /// What the identified model predicted for after (none without a prediction).
    pub predicted: Option<Figures>,
}

/// The whole comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VerifyReport {
    /// The test whose centre zeroes the work offset.
    pub reference: Option<String>,
    /// Every test found in both measurements, in plan order.
    pub rows: Vec<VerifyRow>,
    /// Mean over the rows after the reference: (before, after, predicted).
    pub mean_center_deviation_um: (f64, f64, Option<f64>),
    /// Mean circularity: (before, after, predicted).
    pub mean_circularity_um: (f64, f64, Option<f64>),
}

/// Per test of `plan` found in `set`: centre offset (µm, XY), circularity, mean radial.
fn per_test(plan: &TestPlan, set: &TraceSet) -> Vec<(String, [f64; 2], f64, f64)> {
    plan.test_names()
        .into_iter()
        .filter_map(|name| {
            let traces: Vec<_> = set.traces.iter().filter(|t| t.test == name).collect();
            let all = circle_metrics(&traces, set.radius_mm)?;
            let circ = traces
                .iter()
                .filter_map(|t| circle_metrics(&[t], set.radius_mm))
                .map(|m| m.circularity_um)
                .fold(0.0, f64::max);
            Some((name, all.center_offset_um, circ, all.mean_radial_um))
        })
        .collect()
}

/// Figures of `set` with the work offset zeroed on `reference`'s centre.
fn figures(plan: &TestPlan, set: &TraceSet, reference: Option<&str>) -> Vec<(String, Figures)> {
    let tests = per_test(plan, set);
    let zero = reference
        .and_then(|r| tests.iter().find(|t| t.0 == r))
        .map_or([0.0, 0.0], |t| t.1);
    tests
        .into_iter()
        .map(|(name, c, circ, mean)| {
            let (dx, dy) = (c[0] - zero[0], c[1] - zero[1]);
            (
                name,
                Figures {
                    circularity_um: circ,
                    center_deviation_um: dx.hypot(dy),
                    center_deviation_raw_um: c[0].hypot(c[1]),
                    mean_radial_um: mean,
                },
            )
        })
        .collect()
}

/// Compares `before` with `after` (and with `predicted`, the after-measurement the model
/// predicts, when there is one), test by test.
pub fn verify(
    plan: &TestPlan,
    before: &TraceSet,
    after: &TraceSet,
    predicted: Option<&TraceSet>,
) -> VerifyReport {
    let reference = plan
        .evaluation
        .positions
        .first()
        .cloned()
        .or_else(|| plan.tests.first().map(|t| t.name.clone()));
    let r = reference.as_deref();
    let b = figures(plan, before, r);
    let a = figures(plan, after, r);
    let p = predicted.map(|p| figures(plan, p, r));
    let rows: Vec<VerifyRow> = b
        .into_iter()
        .filter_map(|(name, before)| {
            let after = a.iter().find(|x| x.0 == name)?.1.clone();
            let predicted = p
                .as_ref()
                .and_then(|p| p.iter().find(|x| x.0 == name))
                .map(|x| x.1.clone());
            Some(VerifyRow {
                test: name,
                before,
                after,
                predicted,
            })
        })
        .collect();
    let mean = |f: &dyn Fn(&VerifyRow) -> Option<f64>, skip_reference: bool| -> Option<f64> {
        let v: Vec<f64> = rows
            .iter()
            .filter(|row| !(skip_reference && Some(row.test.as_str()) == r))
            .filter_map(f)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let triple = |get: fn(&Figures) -> f64, skip: bool| {
        (
            mean(&|row| Some(get(&row.before)), skip).unwrap_or(f64::NAN),
            mean(&|row| Some(get(&row.after)), skip).unwrap_or(f64::NAN),
            mean(&|row| row.predicted.as_ref().map(get), skip),
        )
    };
    let mean_center_deviation_um = triple(|f| f.center_deviation_um, true);
    let mean_circularity_um = triple(|f| f.circularity_um, false);
    VerifyReport {
        reference: reference.clone(),
        mean_center_deviation_um,
        mean_circularity_um,
        rows,
    }
}
