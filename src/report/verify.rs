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
    /// The centre with the work offset zeroed, µm (X, Y).
    pub center_um: [f64; 2],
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
    /// How far after's zeroed centre is from the predicted one, µm.
    pub gap_um: Option<f64>,
    /// The σ (per axis) of that gap from the set-up alone, µm: each measurement seats the fixed
    /// balls of this test and of the reference again (the holders' repeatability) and mounts the
    /// moving ball again (the plan's measured set-up). The identification's own error is in
    /// both after and the prediction, so it does not enter. `None` where the plan states no
    /// repeatability for the holders.
    pub noise_sigma_um: Option<f64>,
    /// Whether the gap is within the noise: inside the 95 % circle of a 2D normal of that σ.
    pub within_noise: Option<bool>,
}

/// The 95 % radius of a 2D standard normal, `√(−2 ln 0.05)`.
pub const R95_2D: f64 = 2.447_746_830_680_816;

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
    /// Tests whose after-centre is within the noise of the prediction, of those judged.
    pub within_noise: (usize, usize),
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

/// The per-axis σ of one test's centre from its set-up, µm: the fixed ball's seating in its
/// holder (a repeatability is a mean 3D distance) and the moving ball's measured offset.
fn setup_sigma_um(plan: &TestPlan, test: &str) -> Option<f64> {
    let t = plan.resolve(test)?;
    let rep = plan.jig.holders.get(&t.holder)?.repeatability_um?;
    let seat = rep / crate::measurement::ballbar::MEAN_NORM_3D;
    let mounted = plan.uncertainty.measured_setup_um.unwrap_or(0.0);
    Some(seat.hypot(mounted))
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
                    center_um: [dx, dy],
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
            let gap_um = predicted.as_ref().map(|p| {
                (after.center_um[0] - p.center_um[0]).hypot(after.center_um[1] - p.center_um[1])
            });
            // The reference's centre is zero in both by definition.
            let noise_sigma_um = if Some(name.as_str()) == r {
                Some(0.0)
            } else {
                let own = setup_sigma_um(plan, &name);
                let zero = r.map_or(Some(0.0), |r| setup_sigma_um(plan, r));
                own.zip(zero)
                    .map(|(a, b)| std::f64::consts::SQRT_2 * a.hypot(b))
            };
            let within_noise = gap_um
                .zip(noise_sigma_um)
                .map(|(g, s)| g <= R95_2D * s + 1e-9);
            Some(VerifyRow {
                test: name,
                before,
                after,
                predicted,
                gap_um,
                noise_sigma_um,
                within_noise,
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
    let judged: Vec<bool> = rows.iter().filter_map(|row| row.within_noise).collect();
    VerifyReport {
        reference: reference.clone(),
        mean_center_deviation_um,
        mean_circularity_um,
        within_noise: (judged.iter().filter(|w| **w).count(), judged.len()),
        rows,
    }
}
