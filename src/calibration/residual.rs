//! What a compensated machine should read: the part of a measurement that the identified model
//! does not explain. With the controller on the identified model, the machine's remaining error
//! is the truth minus the model, which the fit residual `measured − predicted` shows sample by
//! sample (to first order in that difference).

use crate::calibration::problem::{CalibrationError, Problem, TraceFit};
use crate::calibration::solver::Identification;
use crate::measurement::traces::TraceSet;
use crate::model::{KinematicParams, Machine};

/// `set` with each deviation replaced by its residual under `params`, µm.
pub fn residual_traces(
    machine: &Machine,
    set: &TraceSet,
    params: &KinematicParams,
) -> Result<TraceSet, CalibrationError> {
    let problem = Problem::new(machine, set)?;
    let eval = problem.evaluate(&params.to_vector(), None, true)?;
    Ok(residual_of_fits(
        set,
        &eval.fits.unwrap_or_default(),
        params,
    ))
}

/// [`residual_traces`] under the identification of `set` itself, from the fits its last
/// iteration recorded (no pass of its own); `None` where it recorded none.
pub fn identification_residual(set: &TraceSet, id: &Identification) -> Option<TraceSet> {
    let fits = id.history.last()?.traces.as_ref()?;
    (fits.len() == set.traces.len()).then(|| residual_of_fits(set, fits, &id.params))
}

/// `set` with each deviation replaced by measured − predicted of its fit, the controller on
/// `params`.
fn residual_of_fits(set: &TraceSet, fits: &[TraceFit], params: &KinematicParams) -> TraceSet {
    let mut out = measured_less_predicted(set, fits);
    out.controller = *params;
    out
}

/// `set` with each deviation replaced by measured − predicted of its fit (the trace set's
/// order), all else kept.
pub(crate) fn measured_less_predicted(set: &TraceSet, fits: &[TraceFit]) -> TraceSet {
    let mut out = set.clone();
    for (t, fit) in out.traces.iter_mut().zip(fits) {
        t.deviation_um = fit
            .measured_um
            .iter()
            .zip(&fit.predicted_um)
            .map(|(m, p)| f64::from(*m) - f64::from(*p))
            .collect();
    }
    out
}
