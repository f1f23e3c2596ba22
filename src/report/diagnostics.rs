//! Ranked diagnostics of one test: which kinematic parameters drive its error. Each identified
//! parameter's contribution to the uncalibrated jig test's radial deviation is its sensitivity
//! along the circle times its identified value, `cᵢ(θ) = ∂R/∂kᵢ(θ)·k̂ᵢ`, split the way ball-bar
//! software splits an error source: size (mean radial), centre shift and form (the zone left
//! about the least-squares centre).
//!
//! The parts add up to what was measured. Alone, one parameter's contribution can be larger
//! than the whole error (a strut's length and its base joint's height pull against each
//! other); its *part* of the measured deviation `d` is its projection on it, `⟨cᵢ, d⟩ / ‖d‖`,
//! so that the parts of every parameter and of what the model leaves unexplained,
//! `u = d − Σ cᵢ`, sum to `‖d‖` (as RMS, µm), and their shares `⟨cᵢ, d⟩ / ‖d‖²` to 100 %. The
//! four parameters of one strut (its length ΔL and its base joint ΔQ), which the machine's
//! geometry couples, are shown together as that strut's joint part, each with its own within.

use serde::Serialize;

use crate::calibration::{CalibrationError, Problem};
use crate::evaluation::jig::{IterationSel, JigError};
use crate::measurement::Scheme;
use crate::measurement::circle::fit_circle;
use crate::measurement::plan::Direction;
use crate::model::STRUTS;
use crate::model::params::{PARAM_COUNT, ParamVector, dq_index, param_name};
use crate::study::Study;

/// One parameter's share of a test's error, µm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contribution {
    /// Parameter name (`ΔL1`, `ΔQ3y`, …).
    pub parameter: String,
    /// Its identified value, µm.
    pub value_um: f64,
    /// RMS of its contribution along the circle, alone.
    pub rms_um: f64,
    /// Its part of the measured deviation's RMS (signed: negative where it works against the
    /// rest); the parts and the unexplained part sum to that RMS.
    pub part_um: f64,
    /// Its mean radial part (size).
    pub size_um: f64,
    /// The shift of the least-squares centre it causes.
    pub centre_um: f64,
    /// The radial zone it leaves about that centre (form, its part in G).
    pub form_um: f64,
    /// Its share of the measured deviation's mean square, % (the shares and the unexplained
    /// share sum to 100).
    pub share_pct: f64,
}

/// One strut's joint part: its length ΔL and its base joint ΔQ together.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrutPart {
    /// 1 to 6.
    pub strut: usize,
    /// The joint contribution's part of the measured deviation's RMS, µm (its members' sum).
    pub part_um: f64,
    /// Its share, % (its members' sum).
    pub share_pct: f64,
    /// The joint contribution's size (mean radial), µm.
    pub size_um: f64,
    /// The shift of the least-squares centre it causes, µm, and towards which angle, °.
    pub centre_um: f64,
    /// Angle of that shift, °.
    pub centre_angle_deg: f64,
    /// The radial zone it leaves about that centre, µm.
    pub form_um: f64,
    /// The axis of its oval (its second harmonic's largest radius), °.
    pub oval_axis_deg: f64,
    /// What it does, in a ball-bar user's words.
    pub words: String,
    /// Its parameters, largest part first.
    pub members: Vec<Contribution>,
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
    /// Each strut's joint part, largest |part| first.
    pub struts: Vec<StrutPart>,
    /// RMS of the deviation the parts add up to, µm: the jig test as the ball bar read it
    /// (simulated studies), or the model's own prediction of it where the measurement was
    /// sampled at other angles (then nothing is unexplained).
    pub measured_rms_um: f64,
    /// Whether [`Self::measured_rms_um`] is the measurement (else the model's prediction).
    pub of_measurement: bool,
    /// The part the model leaves unexplained, µm, and its share, %.
    pub unexplained_part_um: f64,
    /// Its share, %.
    pub unexplained_share_pct: f64,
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
    let contribution = |i: usize| -> Vec<f64> {
        (0..samples)
            .map(|s| linear.row(s)[i] * identified[i] * 1e3)
            .collect()
    };
    let mut sum = vec![0.0; samples];
    for i in (0..PARAM_COUNT).filter(|&i| identified[i] != 0.0) {
        for (acc, v) in sum.iter_mut().zip(contribution(i)) {
            *acc += v;
        }
    }
    // What the parts add up to: the jig test as the ball bar read it, sampled where the rows are.
    let measured = set
        .traces
        .first()
        .map(|t| t.deviation_um.clone())
        .filter(|d| d.len() == samples && study.measured.is_none());
    let of_measurement = measured.is_some();
    let d = measured.unwrap_or_else(|| sum.clone());
    let dd: f64 = d.iter().map(|x| x * x).sum();
    let norm = dd.sqrt();
    let n = (samples.max(1) as f64).sqrt();
    // `⟨c, d⟩ / ‖d‖` as RMS, and `⟨c, d⟩ / ‖d‖²` as %.
    let part = |c: &[f64]| -> (f64, f64) {
        let dot: f64 = c.iter().zip(&d).map(|(a, b)| a * b).sum();
        if dd > 0.0 {
            (dot / norm / n, 100.0 * dot / dd)
        } else {
            (0.0, 0.0)
        }
    };
    let mut contributions: Vec<Contribution> = (0..PARAM_COUNT)
        .filter(|&i| identified[i] != 0.0)
        .map(|i| {
            let c = contribution(i);
            let (size, centre, form) = split(theta, &c, study.plan.radius_mm);
            let (part_um, share_pct) = part(&c);
            Contribution {
                parameter: param_name(i),
                value_um: identified[i] * 1e3,
                rms_um: rms(&c),
                part_um,
                size_um: size,
                centre_um: centre,
                form_um: form,
                share_pct,
            }
        })
        .collect();
    contributions.sort_by(|a, b| b.rms_um.total_cmp(&a.rms_um));
    let struts = strut_parts(
        theta,
        &identified,
        &contribution,
        &part,
        &contributions,
        study,
    );
    let left: Vec<f64> = d.iter().zip(&sum).map(|(a, b)| a - b).collect();
    let (unexplained_part_um, unexplained_share_pct) = part(&left);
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
        struts,
        measured_rms_um: rms(&d),
        of_measurement,
        unexplained_part_um,
        unexplained_share_pct,
        jig_rms_um: rms(&jig),
        unexplained_rms_um: unexplained,
    })
}

/// Each strut's joint part (see the module), largest |part| first.
fn strut_parts(
    theta: &[f64],
    identified: &ParamVector,
    contribution: &dyn Fn(usize) -> Vec<f64>,
    part: &dyn Fn(&[f64]) -> (f64, f64),
    contributions: &[Contribution],
    study: &Study,
) -> Vec<StrutPart> {
    let mut struts: Vec<StrutPart> = (0..STRUTS)
        .filter_map(|strut| {
            let members: Vec<usize> = std::iter::once(strut)
                .chain((0..3).map(|a| dq_index(strut, a)))
                .filter(|&i| identified[i] != 0.0)
                .collect();
            if members.is_empty() {
                return None;
            }
            let mut joint = vec![0.0; theta.len()];
            for &i in &members {
                for (acc, v) in joint.iter_mut().zip(contribution(i)) {
                    *acc += v;
                }
            }
            let (part_um, share_pct) = part(&joint);
            let (size_um, _, form_um) = split(theta, &joint, study.plan.radius_mm);
            let c = centre_of(theta, &joint, study.plan.radius_mm);
            let centre_um = c[0].hypot(c[1]);
            let centre_angle_deg = c[1].atan2(c[0]).to_degrees().rem_euclid(360.0);
            let oval_axis_deg = oval_axis_deg(theta, &joint);
            let mut own: Vec<Contribution> = members
                .iter()
                .filter_map(|&i| {
                    contributions
                        .iter()
                        .find(|c| c.parameter == param_name(i))
                        .cloned()
                })
                .collect();
            own.sort_by(|a, b| b.part_um.abs().total_cmp(&a.part_um.abs()));
            Some(StrutPart {
                strut: strut + 1,
                part_um,
                share_pct,
                size_um,
                centre_um,
                centre_angle_deg,
                form_um,
                oval_axis_deg,
                words: words(size_um, centre_um, centre_angle_deg, form_um, oval_axis_deg),
                members: own,
            })
        })
        .collect();
    struts.sort_by(|a, b| b.part_um.abs().total_cmp(&a.part_um.abs()));
    struts
}

/// What a contribution does, its largest effect first, as a ball-bar user reads a trace.
fn words(size: f64, centre: f64, centre_deg: f64, form: f64, oval_deg: f64) -> String {
    let mut effects = [
        (
            centre,
            format!("centre shift {centre:.1} µm at {centre_deg:.0}°"),
        ),
        (
            form / 2.0,
            format!("form {form:.1} µm (oval at {oval_deg:.0}°)"),
        ),
        // A true minus sign, as printed figures have it.
        (
            size.abs(),
            format!("size {size:+.1} µm").replacen('-', "−", 1),
        ),
    ];
    effects.sort_by(|a, b| b.0.total_cmp(&a.0));
    let [first, second, third] = effects.map(|(_, w)| w);
    format!("mostly {first}; {second}, {third}")
}

/// The axis of `d`'s oval: where its second harmonic's radius is largest, 0–180°.
fn oval_axis_deg(theta: &[f64], d: &[f64]) -> f64 {
    let (mut a, mut b) = (0.0, 0.0);
    for (t, v) in theta.iter().zip(d) {
        a += v * (2.0 * t).cos();
        b += v * (2.0 * t).sin();
    }
    (0.5 * b.atan2(a).to_degrees()).rem_euclid(180.0)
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
