//! The study as JSON: what `reproduce --json` prints and what the HTML report embeds, so the
//! figures a report shows and the ones a script reads are one document.

use serde_json::{Value, json};

use crate::calibration::Identification;
use crate::evaluation::workspace::{Truth, WorkspaceMap, workspace_map};
use crate::evaluation::{PaperTable3, SchemeEvaluation};
use crate::measurement::Scheme;
use crate::model::KinematicParams;
use crate::model::params::{PARAM_COUNT, param_name};
use crate::study::Study;

/// Parameters by name, µm.
pub fn params_um(p: &KinematicParams) -> Value {
    let v = p.to_vector();
    let map: serde_json::Map<String, Value> = (0..PARAM_COUNT)
        .map(|i| (param_name(i), json!(v[i] * 1e3)))
        .collect();
    Value::Object(map)
}

/// One identification: rank, blind directions, singular values, convergence, parameters with
/// σ and correlations, and (given the truth) the truth and the observable error.
pub fn identification_json(
    scheme: Scheme,
    id: &Identification,
    truth: Option<&KinematicParams>,
) -> Value {
    let obs = &id.observability;
    let mut v = json!({
        "scheme": scheme.key(),
        "rank": obs.rank,
        "free_parameters": obs.free,
        "blind_directions": obs.blind_directions.iter().map(|b| b.name.clone()).collect::<Vec<_>>(),
        "blind_direction_vectors": obs.blind_directions.iter().map(|b| json!({
            "name": b.name, "singular_value": b.singular_value,
            "components": b.components.iter().map(|(n, c)| json!([n, c])).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "singular_values": obs.singular_values,
        "rank_threshold": obs.relative_threshold,
        "condition_number": obs.condition_number,
        "min_singular_value": obs.min_singular_value,
        "noise_amplification": obs.noise_amplification,
        "iterations": id.iterations(),
        "converged": id.converged,
        "samples": id.samples,
        "rms_um": id.history.iter().map(|h| h.rms_um).collect::<Vec<_>>(),
        "step_um": id.history.iter().map(|h| h.step_um).collect::<Vec<_>>(),
        "residual_sigma_um": id.uncertainty.residual_sigma_um,
        "identified_um": params_um(&id.params),
        "std_um": Value::Object((0..PARAM_COUNT).map(|i| (param_name(i), json!(id.uncertainty.std_um[i]))).collect()),
        "correlation": id.uncertainty.correlation,
        "uncertainty_budget": budget_json(&id.uncertainty),
    });
    if let (Some(t), Some(map)) = (truth, v.as_object_mut()) {
        map.insert("true_um".into(), params_um(t));
        map.insert(
            "observable_error_um".into(),
            json!(id.observable_error_mm(t) * 1e3),
        );
    }
    v
}

/// The uncertainty budget behind `std_um`: each source's σ and its part of each parameter's σ,
/// the noise-only lower bound, and how well the budget explains the residual.
fn budget_json(u: &crate::calibration::Uncertainty) -> Value {
    let per_param = |v: &[f64]| {
        Value::Object(
            (0..PARAM_COUNT)
                .map(|i| (param_name(i), json!(v.get(i).copied().unwrap_or(0.0))))
                .collect(),
        )
    };
    json!({
        "noise_sigma_um": u.noise_sigma_um,
        "explained_sigma_um": u.explained_sigma_um,
        "chi2_per_dof": u.chi2_per_dof,
        "lower_bound": u.is_lower_bound(),
        "missing": u.missing,
        "warning": u.warning(),
        "noise_only_std_um": per_param(&u.noise_only_std_um),
        "sources": u.budget.iter().map(|t| json!({
            "source": t.source,
            "sigma_um": t.sigma_um,
            "std_um": per_param(&t.std_um),
        })).collect::<Vec<_>>(),
    })
}

/// One scheme's Section IV evaluation.
pub fn evaluation_json(e: &SchemeEvaluation) -> Value {
    json!({
        "work_offset_um": e.work_offset_um,
        "positions": e.positions.iter().map(|p| json!({
            "test": p.test,
            "center_deviation_um": p.center_deviation_um,
            "center_deviation_raw_um": p.center_deviation_raw_um,
            "mean_radial_um": p.mean_radial_um,
            "circularity_um": p.circularity_um,
            "bidirectional_g_um": p.bidirectional_g_um,
            "f_max_um": p.f_max_um,
            "f_min_um": p.f_min_um,
        })).collect::<Vec<_>>(),
        "mean_center_deviation_um": e.mean_center_deviation_um(),
        "max_center_deviation_um": e.positions.iter().map(|p| p.center_deviation_um).fold(0.0, f64::max),
        "mean_radial_um": e.mean_radial_um(),
        "mean_circularity_um": e.mean_circularity_um(),
        "flatness_um": e.flatness.flatness_um,
        "flatness_points_um": e.flatness.heights_um,
        "parallelity_um": e.parallelity.parallelity_um,
        "parallelity_profile_um": e.parallelity.deviations_um,
    })
}

/// The workspace accuracy map of `scheme`'s final model: against the truth for a simulated
/// study, with the ±1σ of its identification.
pub fn workspace_of(study: &Study, scheme: Scheme) -> Option<WorkspaceMap> {
    let r = study.result(scheme)?;
    let truth = study.measured.is_none().then_some(Truth {
        params: &study.scenario.truth,
        platform: &study.scenario.platform_errors,
    });
    Some(workspace_map(
        &study.machine,
        &study.plan,
        &r.model,
        truth.as_ref(),
        r.identification.as_ref(),
    ))
}

/// The whole study: every scheme's identification and evaluation, with the paper's values.
pub fn study_json(study: &Study) -> Value {
    let paper = PaperTable3::published();
    // A measured study's scenario is no truth.
    let truth = study.measured.is_none().then_some(&study.scenario.truth);
    let schemes: Vec<Value> = study
        .results
        .iter()
        .map(|r| {
            let mut v = match &r.identification {
                Some(id) => identification_json(r.scheme, id, truth),
                None => json!({"scheme": r.scheme.key(), "rank": 0, "blind_directions": []}),
            };
            if let (Some(m), Value::Object(e)) = (v.as_object_mut(), evaluation_json(&r.evaluation))
            {
                m.extend(e);
            }
            if let Some(m) = v.as_object_mut() {
                m.insert(
                    "workspace".into(),
                    serde_json::to_value(workspace_of(study, r.scheme)).unwrap_or(Value::Null),
                );
            }
            v
        })
        .collect();
    json!({
        "machine": study.machine.name,
        "plan": study.plan.name,
        "scenario": study.scenario.name,
        "schemes": schemes,
        "paper": paper,
    })
}
