//! The identified parameters of one scheme at one iteration: value, ±1σ and (for a simulated
//! study) the injected truth, with the correlation matrix at the solution.

use serde::Serialize;

use crate::calibration::Identification;
use crate::model::KinematicParams;
use crate::model::params::{PARAM_COUNT, param_name};

/// One parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterRow {
    /// `dL1` … `dQ6.z`.
    pub name: String,
    /// Identified value at the iteration, µm.
    pub value_um: f64,
    /// Standard deviation at the solution, µm (0 for a parameter held fixed).
    pub std_um: f64,
    /// The injected value, µm, when known.
    pub true_um: Option<f64>,
    /// Its part in the observable subspace, µm: what the identification can recover. The rest
    /// lies along the blind directions, which the identification holds at the prior.
    pub observable_true_um: Option<f64>,
}

/// The parameter table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterTable {
    /// The iteration shown (clamped to the last).
    pub iteration: usize,
    /// The 24 parameters in K order.
    pub rows: Vec<ParameterRow>,
    /// Correlation coefficients at the solution, 24 × 24.
    pub correlation: Vec<Vec<f64>>,
}

/// The parameters of `id` at `iteration`, beside `truth` when it is known.
pub fn parameter_table(
    id: &Identification,
    iteration: usize,
    truth: Option<&KinematicParams>,
) -> ParameterTable {
    let iteration = iteration.min(id.iterations());
    let k = id
        .history
        .get(iteration)
        .map_or(id.params, |h| h.params)
        .to_vector();
    let t = truth.map(KinematicParams::to_vector);
    let observable = t.map(|t| {
        let mut p = t * 0.0;
        for b in &id.observability.basis {
            p += b * b.dot(&t);
        }
        p
    });
    ParameterTable {
        iteration,
        rows: (0..PARAM_COUNT)
            .map(|j| ParameterRow {
                name: param_name(j),
                value_um: k[j] * 1e3,
                std_um: id.uncertainty.std_um.get(j).copied().unwrap_or(0.0),
                true_um: t.map(|t| t[j] * 1e3),
                observable_true_um: observable.map(|o| o[j] * 1e3),
            })
            .collect(),
        correlation: id.uncertainty.correlation.clone(),
    }
}
