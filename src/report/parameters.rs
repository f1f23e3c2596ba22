//! The identified parameters of one scheme at one iteration: value, ±1σ and (for a simulated
//! study) the injected truth, with the correlation matrix at the solution.

use serde::Serialize;

use crate::calibration::{Identification, Uncertainty};
use crate::model::KinematicParams;
use crate::model::params::{PARAM_COUNT, param_name};

/// One parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterRow {
    /// `dL1` … `dQ6.z`.
    pub name: String,
    /// Identified value at the iteration, µm.
    pub value_um: f64,
    /// Standard deviation at the solution from the whole uncertainty budget, µm (0 for a
    /// parameter held fixed).
    pub std_um: f64,
    /// The same from the reading noise alone (every sample independent): the lower bound, µm.
    pub noise_only_std_um: f64,
    /// Each source's share of the variance, in the budget's order (they sum to 1).
    pub shares: Vec<(String, f64)>,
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
    /// Sources of error the inputs did not state: the σ are then lower bounds.
    pub missing: Vec<String>,
    /// The residual's χ²/dof against the budget.
    pub chi2_per_dof: f64,
    /// A plain warning when the residual is much larger than the budget explains.
    pub warning: Option<String>,
}

impl ParameterRow {
    /// "fixed ball (49 %)": the largest source and its share, or "—" for a parameter held fixed.
    pub fn main_source_label(&self) -> String {
        self.main_source()
            .filter(|_| self.std_um > 0.0)
            .map(|(n, s)| format!("{n} ({:.0} %)", s * 100.0))
            .unwrap_or_else(|| "—".into())
    }

    /// The source with the largest share, and that share.
    pub fn main_source(&self) -> Option<(&str, f64)> {
        self.shares
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(n, s)| (n.as_str(), *s))
    }
}

/// One line on what the σ are made of and how well they explain the residual, as every view
/// says it.
pub fn budget_summary(u: &Uncertainty) -> String {
    let sources: Vec<String> = u
        .budget
        .iter()
        .map(|t| format!("{} {:.2} µm", t.source, t.sigma_um))
        .collect();
    format!(
        "±1σ from the uncertainty budget (σ per axis: {}); the residual against it: χ²/dof {:.2} (σ {:.2} µm, the budget explains {:.2} µm){}",
        sources.join(", "),
        u.chi2_per_dof,
        u.residual_sigma_um,
        u.explained_sigma_um,
        if u.is_lower_bound() {
            format!(
                "; a lower bound: not in the budget: {}",
                u.missing.join("; ")
            )
        } else {
            String::new()
        }
    )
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
    let u = &id.uncertainty;
    ParameterTable {
        iteration,
        rows: (0..PARAM_COUNT)
            .map(|j| {
                let std_um = u.std_um.get(j).copied().unwrap_or(0.0);
                let shares = u
                    .budget
                    .iter()
                    .map(|term| {
                        let s = term.std_um.get(j).copied().unwrap_or(0.0);
                        let share = if std_um > 0.0 {
                            (s / std_um).powi(2)
                        } else {
                            0.0
                        };
                        (term.source.clone(), share)
                    })
                    .collect();
                ParameterRow {
                    name: param_name(j),
                    value_um: k[j] * 1e3,
                    std_um,
                    noise_only_std_um: u.noise_only_std_um.get(j).copied().unwrap_or(0.0),
                    shares,
                    true_um: t.map(|t| t[j] * 1e3),
                    observable_true_um: observable.map(|o| o[j] * 1e3),
                }
            })
            .collect(),
        correlation: u.correlation.clone(),
        missing: u.missing.clone(),
        chi2_per_dof: u.chi2_per_dof,
        warning: u.warning(),
    }
}
