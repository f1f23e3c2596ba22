//! Ranked diagnostics of one test: which kinematic parameters drive its error. Each identified
//! parameter's contribution to the uncalibrated jig test's radial deviation is its sensitivity
//! along the circle times its identified value, `∂R/∂kᵢ(θ)·k̂ᵢ`, split the way ball-bar software
//! splits an error source: size (mean radial), centre shift and form (the zone left about the
//! least-squares centre). Largest first by RMS; the sum of all contributions is set against the
//! jig test itself, so the list says how much of the error it explains.

use serde::Serialize;

use crate::calibration::{CalibrationError, Problem};
use crate::evaluation::jig::{IterationSel, JigError};
use crate::measurement::Scheme;
use crate::measurement::circle::fit_circle;
use crate::measurement::plan::Direction;
use crate::model::params::{PARAM_COUNT, ParamVector, param_name};
use crate::study::Study;

/// One parameter's share of a test's error, µm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contribution {
    /// Parameter name (`ΔL1`, `ΔQ3y`, …).
    pub parameter: String,
    /// Its identified value, µm.
    pub value_um: f64,
    /// RMS of its contribution along the circle.
    pub rms_um: f64,
    /// Its mean radial part (size).
    pub size_um: f64,
    /// The shift of the least-squares centre it causes.
    pub centre_um: f64,
    /// The radial zone it leaves about that centre (form, its part in G).
    pub form_um: f64,
    /// Its share of the sum of every contribution's mean square, %.
    pub share_pct: f64,
}

/// One test's ranked diagnostics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnostics {
    /// Test name.
    pub test: String,
    /// Direction analysed.
    pub direction: Direction,
    /// Scheme whose identification gives the values.
    pub scheme: Scheme,
    /// Every parameter with a value, largest RMS first.
    pub contributions: Vec<Contribution>,
    /// RMS of the uncalibrated jig test's form and size (its centre removed), µm.
    pub jig_rms_um: f64,
    /// RMS of what the contributions together leave of it (form and size), µm; `None` when
    /// the jig test was sampled at other angles (measured data).
    pub unexplained_rms_um: Option<f64>,
}

/// Why the diagnostics could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiagnosticsError {
    /// The scheme identified nothing.
    #[error("{0} identifies nothing: choose Conv-A, Conv-B or Proposed")]
    NoIdentification(Scheme),
    /// The jig test could not be run.
    #[error(transparent)]
    Jig(#[from] JigError),
    /// The sensitivity could not be evaluated.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
}

/// The diagnostics of `test` in `direction` from `scheme`'s identified parameters.
pub fn diagnostics(
    study: &Study,
    scheme: Scheme,
    test: &str,
    direction: Direction,
) -> Result<Diagnostics, DiagnosticsError> {
    let identified = study
        .result(scheme)
        .and_then(|r| r.identification.as_ref())
        .ok_or(DiagnosticsError::NoIdentification(scheme))?
        .params
        .to_vector();
    let experiment = study.experiment();
    let resolved = study
        .plan
        .resolve(test)
        .ok_or_else(|| JigError::UnknownTest {
            name: test.to_string(),
            known: study.plan.test_names().join(", "),
        })?;
    // The jig test as the uncalibrated controller runs it: its sensitivity rows at the nominal
    // model are the derivative of each reading by each parameter.
    let set = experiment
        .jig_run(
            &crate::model::KinematicParams::zero(),
            &resolved,
            &[direction],
        )
        .map_err(JigError::from)?;
    let problem = Problem::new(&study.machine, &set)?;
    let pass = problem.evaluate(&ParamVector::zeros(), None, false)?;
    let linear = pass
        .linear
        .and_then(|l| l.into_iter().next())
        .ok_or(CalibrationError::NoMeasurement(Scheme::Proposed))?;
    let theta = problem.traces().first().map_or(&[][..], |t| &t.theta[..]);
    let samples = theta.len();
    let mut sum = vec![0.0; samples];
    let mut contributions: Vec<Contribution> = (0..PARAM_COUNT)
        .filter(|&i| identified[i] != 0.0)
        .map(|i| {
            let c: Vec<f64> = (0..samples)
                .map(|s| linear.row(s)[i] * identified[i] * 1e3)
                .collect();
            for (acc, v) in sum.iter_mut().zip(&c) {
                *acc += v;
            }
            let (size, centre, form) = split(theta, &c, study.plan.radius_mm);
            Contribution {
                parameter: param_name(i),
                value_um: identified[i] * 1e3,
                rms_um: rms(&c),
                size_um: size,
                centre_um: centre,
                form_um: form,
                share_pct: 0.0,
            }
        })
        .collect();
    let total: f64 = contributions.iter().map(|c| c.rms_um * c.rms_um).sum();
    for c in &mut contributions {
        c.share_pct = if total > 0.0 {
            100.0 * c.rms_um * c.rms_um / total
        } else {
            0.0
        };
    }
    contributions.sort_by(|a, b| b.rms_um.total_cmp(&a.rms_um));
    // Against the uncalibrated jig test as the views show it, both without their centres (the
    // views zero the work offset on the reference position; the shape does not depend on it).
    let view = study.trace_view(Scheme::Default, test, direction, IterationSel::Last)?;
    let jig = without_centre(&view.theta, &view.measured_um, study.plan.radius_mm);
    let model = without_centre(theta, &sum, study.plan.radius_mm);
    let unexplained = (jig.len() == model.len()).then(|| {
        let left: Vec<f64> = jig.iter().zip(&model).map(|(j, m)| j - m).collect();
        rms(&left)
    });
    Ok(Diagnostics {
        test: test.to_string(),
        direction,
        scheme,
        contributions,
        jig_rms_um: rms(&jig),
        unexplained_rms_um: unexplained,
    })
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// The least-squares centre of the deviations `d` (µm) along `theta` on a circle of
/// `radius_mm`, µm.
fn centre_of(theta: &[f64], d: &[f64], radius_mm: f64) -> [f64; 2] {
    let pts: Vec<[f64; 2]> = theta
        .iter()
        .zip(d)
        .map(|(t, d)| {
            let r = radius_mm + d * 1e-3;
            [r * t.cos(), r * t.sin()]
        })
        .collect();
    fit_circle(&pts).map_or([0.0, 0.0], |f| [f.center[0] * 1e3, f.center[1] * 1e3])
}

/// `d` less the radial effect of its least-squares centre shift (to first order).
fn without_centre(theta: &[f64], d: &[f64], radius_mm: f64) -> Vec<f64> {
    let c = centre_of(theta, d, radius_mm);
    theta
        .iter()
        .zip(d)
        .map(|(t, d)| d - c[0] * t.cos() - c[1] * t.sin())
        .collect()
}

/// Size (mean), centre shift (length) and form (zone about the centre) of `d`, µm.
fn split(theta: &[f64], d: &[f64], radius_mm: f64) -> (f64, f64, f64) {
    let c = centre_of(theta, d, radius_mm);
    let rest = without_centre(theta, d, radius_mm);
    let size = rest.iter().sum::<f64>() / rest.len().max(1) as f64;
    let (lo, hi) = rest
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let form = if rest.is_empty() { 0.0 } else { hi - lo };
    (size, c[0].hypot(c[1]), form)
}

#[cfg(test)]
mod tests {
    use super::split;

    #[test]
    fn a_pure_shift_is_a_centre_and_an_oval_is_form() {
        let theta: Vec<f64> = (0..360).map(|k| f64::from(k).to_radians()).collect();
        // 3 µm along x, 4 along y: a centre shift of 5 µm, no form, no size.
        let d: Vec<f64> = theta
            .iter()
            .map(|t| 3.0 * t.cos() + 4.0 * t.sin())
            .collect();
        let (size, centre, form) = split(&theta, &d, 100.0);
        assert!(size.abs() < 1e-6 && (centre - 5.0).abs() < 1e-4 && form < 1e-3);
        // An oval of ±2 µm on a 1 µm size error.
        let d: Vec<f64> = theta.iter().map(|t| 1.0 + 2.0 * (2.0 * t).cos()).collect();
        let (size, centre, form) = split(&theta, &d, 100.0);
        assert!((size - 1.0).abs() < 1e-6 && centre < 1e-4 && (form - 4.0).abs() < 1e-3);
    }
}
