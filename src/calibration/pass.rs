//! One pass over the data in two halves: the prediction at a K (each sample's solved pose,
//! predicted deviation and row, and `AᵀA`), which the measured values do not enter, and the
//! fit of the measurement to it (residuals, `Aᵀr`, `rᵀr`). Another measurement of the same
//! traces (a what-if edit, a Monte Carlo run) reuses the first pass's prediction.

use std::sync::Arc;

use rayon::prelude::*;

use crate::calibration::centre::{compensate_centre, project_centre_shift};
use crate::calibration::groups::TraceGroup;
pub use crate::calibration::linear::LinearTrace;
use crate::calibration::normal::{Gram, NormalMatrix};
use crate::calibration::problem::{
    CalibrationError, FACTOR_CACHE_SAMPLES, Problem, TraceFit, TraceWarm,
};
use crate::model::KinematicParams;
use crate::model::params::ParamVector;

/// Everything one pass over the data gives.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// `AᵀA`.
    pub normal: NormalMatrix,
    /// `Aᵀr` with `r = measured − predicted`.
    pub gradient: ParamVector,
    /// `rᵀr`, mm².
    pub residual_sq: f64,
    /// Largest |r|, mm.
    pub residual_max: f64,
    /// Number of samples.
    pub samples: usize,
    /// Per-trace prediction, when asked for.
    pub fits: Option<Vec<TraceFit>>,
    /// Solved poses and factorisations, for the next pass's warm start.
    pub warm: Vec<TraceWarm>,
    /// Per trace, in the set's order, each sample's residual and row (kept when the problem
    /// is small enough, as the factorisations are): what [`Problem::linear_step`] needs.
    pub linear: Option<Vec<LinearTrace>>,
    /// The pass's sums per trace, in the set's order (what leave-one-test-out downdates).
    pub(super) traces: Vec<TraceSums>,
}

/// One member trace's prediction.
#[derive(Clone, Debug)]
pub(super) struct MemberPrediction {
    /// The trace, in the set's order.
    pub(super) index: usize,
    /// Predicted deviation per sample, mm (for Conv-A compensated as the measurement is).
    pub(super) predicted_mm: Vec<f64>,
    /// Its own `AᵀA`.
    pub(super) normal: NormalMatrix,
    /// Its rows, shared with the group's other members (for Conv-A, projected).
    rows: Arc<Vec<ParamVector>>,
    /// For a trace that shares another's rows: that trace's sample for each of its own.
    map: Option<Arc<[usize]>>,
}

/// One trace's part of a pass.
#[derive(Clone, Debug)]
pub(super) struct TraceSums {
    /// The trace, in the set's order.
    pub(super) index: usize,
    /// `AᵀA`.
    pub(super) normal: NormalMatrix,
    /// `Aᵀr`.
    pub(super) gradient: ParamVector,
    /// `rᵀr`, mm².
    pub(super) residual_sq: f64,
    /// Largest |r|, mm.
    pub(super) residual_max: f64,
    /// Samples.
    pub(super) samples: usize,
}

/// One group's prediction: each member's, and their `AᵀA`.
#[derive(Clone, Debug)]
pub(super) struct GroupPrediction {
    pub(super) normal: NormalMatrix,
    pub(super) members: Vec<MemberPrediction>,
}

/// A pass's prediction at one K, before the measured values enter.
#[derive(Clone, Debug)]
pub struct Prediction {
    /// Where it was made.
    pub k: ParamVector,
    /// `AᵀA` there.
    pub normal: NormalMatrix,
    /// Per group, in the problem's order.
    groups: Arc<Vec<GroupPrediction>>,
    /// Solved poses and factorisations, for the next pass's warm start.
    pub warm: Vec<TraceWarm>,
    /// Whether the fit keeps its residuals and rows for [`Problem::linear_step`] (when the
    /// problem is small enough to keep the factorisations).
    keep_rows: bool,
}

/// What the fit of one group gives: each member's sums, and (when asked) fits and rows.
pub(super) type GroupFit = (
    Vec<TraceSums>,
    Vec<(usize, TraceFit)>,
    Vec<(usize, LinearTrace)>,
);

impl Problem {
    /// Predicts every sample at `k` and accumulates the normal equations. `warm` holds what a
    /// previous pass left (or `None` to start from the commanded poses); its buffers are
    /// overwritten and handed on in the result. Each group is fitted as soon as it is
    /// predicted, while its prediction is in cache.
    pub fn evaluate(
        &self,
        k: &ParamVector,
        warm: Option<Vec<TraceWarm>>,
        want_fits: bool,
    ) -> Result<Evaluation, CalibrationError> {
        let params = KinematicParams::from_vector(k);
        let keep_factors = self.sample_count() <= FACTOR_CACHE_SAMPLES;
        let mut warm = warm.unwrap_or_default();
        warm.resize_with(self.groups.len(), TraceWarm::default);
        let parts: Vec<(NormalMatrix, GroupFit, TraceWarm)> = self
            .groups
            .par_iter()
            .zip(warm)
            .map(|(g, w)| {
                let (p, w) = self.predict_group(g, &params, w, keep_factors, true)?;
                let fit = self.fit_group(&p, keep_factors, want_fits);
                Ok((p.normal, fit, w))
            })
            .collect::<Result<_, CalibrationError>>()?;
        let mut normal = NormalMatrix::zeros();
        let mut fits = Vec::with_capacity(parts.len());
        let mut warm = Vec::with_capacity(parts.len());
        for (n, f, w) in parts {
            normal += n;
            fits.push(f);
            warm.push(w);
        }
        Ok(combine(normal, fits, warm, keep_factors, want_fits))
    }

    /// The first half of [`Self::evaluate`]: every sample predicted at `k`, and `AᵀA`.
    pub fn predict_pass(
        &self,
        k: &ParamVector,
        warm: Option<Vec<TraceWarm>>,
    ) -> Result<Prediction, CalibrationError> {
        let params = KinematicParams::from_vector(k);
        let keep_factors = self.sample_count() <= FACTOR_CACHE_SAMPLES;
        let mut warm = warm.unwrap_or_default();
        warm.resize_with(self.groups.len(), TraceWarm::default);
        let parts: Vec<(GroupPrediction, TraceWarm)> = self
            .groups
            .par_iter()
            .zip(warm)
            .map(|(g, w)| self.predict_group(g, &params, w, keep_factors, true))
            .collect::<Result<_, _>>()?;
        let mut normal = NormalMatrix::zeros();
        let mut groups = Vec::with_capacity(parts.len());
        let mut warm = Vec::with_capacity(parts.len());
        for (g, w) in parts {
            normal += g.normal;
            groups.push(g);
            warm.push(w);
        }
        Ok(Prediction {
            k: *k,
            normal,
            groups: Arc::new(groups),
            warm,
            keep_rows: keep_factors,
        })
    }

    /// The second half of [`Self::evaluate`]: this problem's measurement against
    /// `prediction` (made on this problem's traces, or on those of the problem it was
    /// remeasured from).
    pub fn fit(&self, prediction: &Prediction, want_fits: bool) -> Evaluation {
        let parts: Vec<GroupFit> = prediction
            .groups
            .par_iter()
            .map(|g| self.fit_group(g, prediction.keep_rows, want_fits))
            .collect();
        // The next pass overwrites the warm start in place: its own copy.
        combine(
            prediction.normal,
            parts,
            prediction.warm.clone(),
            prediction.keep_rows,
            want_fits,
        )
    }

    /// The pass after a step `dk` from `eval`, predicted with `eval`'s rows instead of solved:
    /// `r' = r − A·dk`, `Aᵀr'`, the same `AᵀA`. It differs from a solved pass by the residual's
    /// curvature, of order `|dk|²` over the machine's lever arms (about 1e-12 mm for a 10 nm
    /// step), so the solver uses it only for steps that small. `None` when `eval` kept no rows.
    pub fn linear_step(
        &self,
        eval: &Evaluation,
        dk: &ParamVector,
        want_fits: bool,
    ) -> Option<Evaluation> {
        let linear = eval.linear.as_ref()?;
        let mut traces = Vec::with_capacity(linear.len());
        let mut fits = want_fits.then(Vec::new);
        let mut next = Vec::with_capacity(linear.len());
        for (i, ((t, measured), l)) in self
            .traces
            .iter()
            .zip(&self.measured)
            .zip(linear)
            .enumerate()
        {
            let moved = LinearTrace {
                residual_mm: l
                    .residual_mm
                    .iter()
                    .enumerate()
                    .map(|(s, r)| r - l.row(s).dot(dk))
                    .collect(),
                rows: l.rows.clone(),
                map: l.map.clone(),
            };
            let normal = eval
                .traces
                .get(i)
                .map_or_else(NormalMatrix::zeros, |t| t.normal);
            traces.push(moved.sums(i, normal));
            if let Some(f) = fits.as_mut() {
                let predicted = measured.iter().zip(&moved.residual_mm).map(|(m, r)| m - r);
                f.push(TraceFit::of(t, measured, predicted));
            }
            next.push(moved);
        }
        let mut out = Evaluation {
            normal: eval.normal,
            gradient: ParamVector::zeros(),
            residual_sq: 0.0,
            residual_max: 0.0,
            samples: 0,
            fits,
            warm: Vec::new(),
            linear: None,
            traces: Vec::new(),
        };
        out.add_sums(traces);
        out.linear = Some(next);
        Some(out)
    }

    /// One group's prediction: the primary trace's poses are solved, every member's
    /// deviations and rows come from them, and `AᵀA` is summed over the members. For Conv-A
    /// the primary's prediction is compensated and its rows projected first: a member that
    /// visits the same samples in another order (the CW run of a CCW circle) has the same
    /// least-squares circle and centre-shift projection, so it shares them; any other (a
    /// repeated or a missing angle in measured data) compensates and projects its own. A
    /// member that visits the same samples in another order has the primary's `BᵀB`; one
    /// that repeats a sample sums its own rows. Without `want_rows`, a prediction alone: no
    /// rows, and each `AᵀA` zero.
    pub(super) fn predict_group(
        &self,
        g: &TraceGroup,
        params: &KinematicParams,
        warm: TraceWarm,
        keep_factors: bool,
        want_rows: bool,
    ) -> Result<(GroupPrediction, TraceWarm), CalibrationError> {
        let primary = &self.traces[g.primary];
        let n = primary.theta.len();
        let mut predicted = Vec::with_capacity(n);
        let mut rows = Vec::with_capacity(if want_rows { n } else { 0 });
        let warm = self.predict_trace(
            primary,
            params,
            warm,
            keep_factors,
            want_rows,
            |_, p, row| {
                predicted.push(p);
                if want_rows {
                    rows.push(*row);
                }
            },
        )?;
        let compensated = self.scheme.center_compensated();
        let gram_of = |rows: &[ParamVector]| {
            if rows.is_empty() {
                return NormalMatrix::zeros();
            }
            let mut gram = Gram::default();
            gram.add(rows, 1.0);
            gram.normal()
        };
        let mut members = Vec::with_capacity(1 + g.twins.len());
        let (sharing, own): (Vec<_>, Vec<_>) = g
            .twins
            .iter()
            .partition(|(_, map)| !compensated || is_reordering(map));
        for (index, map) in own {
            let t = &self.traces[*index];
            let pred: Vec<f64> = map.iter().map(|&j| predicted[j]).collect();
            let mut own_rows: Vec<ParamVector> = Vec::new();
            if want_rows {
                own_rows = map.iter().map(|&j| rows[j]).collect();
                project_centre_shift(&t.unit, &mut own_rows);
            }
            members.push(MemberPrediction {
                index: *index,
                predicted_mm: compensate_centre(&t.unit, &pred, self.radius_mm),
                normal: gram_of(&own_rows),
                rows: Arc::new(own_rows),
                map: None,
            });
        }
        if compensated {
            // Conv-A: the prediction compensated exactly as the measurement (eq. 6); the
            // sensitivity is its first-order form, the projection of the centre shift.
            predicted = compensate_centre(&primary.unit, &predicted, self.radius_mm);
            if want_rows {
                project_centre_shift(&primary.unit, &mut rows);
            }
        }
        let rows = Arc::new(rows);
        let primary_normal = gram_of(&rows);
        let shared = std::iter::once((g.primary, None))
            .chain(sharing.into_iter().map(|(i, m)| (*i, Some(m.clone()))));
        for (index, map) in shared {
            let (predicted_mm, normal) = match &map {
                None => (predicted.clone(), primary_normal),
                Some(m) => {
                    let normal = if is_reordering(m) || !want_rows {
                        primary_normal
                    } else {
                        gram_of(&m.iter().map(|&j| rows[j]).collect::<Vec<_>>())
                    };
                    (m.iter().map(|&j| predicted[j]).collect(), normal)
                }
            };
            members.push(MemberPrediction {
                index,
                predicted_mm,
                normal,
                rows: rows.clone(),
                map,
            });
        }
        let prediction = GroupPrediction {
            normal: members.iter().map(|m| m.normal).sum(),
            members,
        };
        Ok((prediction, warm))
    }

    /// One group's members fitted: residuals, their sums, and (when asked) the fits and the
    /// rows for a linear step.
    pub(super) fn fit_group(
        &self,
        g: &GroupPrediction,
        keep_rows: bool,
        want_fits: bool,
    ) -> GroupFit {
        let mut sums = Vec::with_capacity(g.members.len());
        let mut fits = Vec::new();
        let mut linear = Vec::new();
        for m in &g.members {
            let t = &self.traces[m.index];
            let measured = &self.measured[m.index];
            let member = LinearTrace {
                residual_mm: measured
                    .iter()
                    .zip(&m.predicted_mm)
                    .map(|(a, p)| a - p)
                    .collect(),
                rows: m.rows.clone(),
                map: m.map.clone(),
            };
            sums.push(member.sums(m.index, m.normal));
            if want_fits {
                fits.push((
                    m.index,
                    TraceFit::of(t, measured, m.predicted_mm.iter().copied()),
                ));
            }
            if keep_rows {
                linear.push((m.index, member));
            }
        }
        (sums, fits, linear)
    }
}

impl Evaluation {
    /// Adds the traces' sums (`AᵀA` aside, which the pass sums as it predicts) and keeps
    /// them, in the set's order.
    fn add_sums(&mut self, mut traces: Vec<TraceSums>) {
        traces.sort_by_key(|t| t.index);
        for t in &traces {
            self.gradient += t.gradient;
            self.residual_sq += t.residual_sq;
            self.residual_max = self.residual_max.max(t.residual_max);
            self.samples += t.samples;
        }
        self.traces = traces;
    }
}

/// Whether `map` (a member's primary sample for each of its own, as many as the primary's)
/// visits every sample of the primary once.
fn is_reordering(map: &[usize]) -> bool {
    let mut seen = vec![false; map.len()];
    map.iter()
        .all(|&j| j < seen.len() && !std::mem::replace(&mut seen[j], true))
}

/// A pass's evaluation from its `AᵀA`, its groups' fits (in the problem's order) and its warm
/// starts.
fn combine(
    normal: NormalMatrix,
    parts: Vec<GroupFit>,
    warm: Vec<TraceWarm>,
    keep_rows: bool,
    want_fits: bool,
) -> Evaluation {
    let mut out = Evaluation {
        normal,
        gradient: ParamVector::zeros(),
        residual_sq: 0.0,
        residual_max: 0.0,
        samples: 0,
        fits: None,
        warm,
        linear: None,
        traces: Vec::new(),
    };
    let mut fits: Vec<(usize, TraceFit)> = Vec::new();
    let mut linear: Vec<(usize, LinearTrace)> = Vec::new();
    let mut traces = Vec::new();
    for (sums, f, l) in parts {
        traces.extend(sums);
        fits.extend(f);
        linear.extend(l);
    }
    out.add_sums(traces);
    if keep_rows {
        linear.sort_by_key(|(i, _)| *i);
        out.linear = Some(linear.into_iter().map(|(_, l)| l).collect());
    }
    if want_fits {
        // In the order of the trace set.
        fits.sort_by_key(|(i, _)| *i);
        out.fits = Some(fits.into_iter().map(|(_, f)| f).collect());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement::scenario::streams;
    use crate::measurement::{
        Direction, SamplingOptions, Scenario, Scheme, TestPlan, TraceSet, simulate,
    };
    use crate::model::Machine;

    /// Conv-A traces of the built-in study, 90 samples a circle.
    fn conv_a_set() -> (Machine, TraceSet) {
        let machine = Machine::builtin();
        let plan = TestPlan::builtin();
        let mut sampling = SamplingOptions::standard(&plan);
        sampling.samples_per_circle = 90;
        let set = simulate(
            &machine,
            &plan,
            &plan.resolved_tests(),
            &Scenario::builtin(),
            Scheme::ConvA,
            &KinematicParams::zero(),
            &sampling,
            streams::MEASURE,
        )
        .expect("simulate");
        (machine, set)
    }

    /// Each member's prediction and rows in a pass at a K away from the prior equal what its
    /// own samples give (its own least-squares circle and centre-shift projection), to
    /// rounding (1e-11 mm, far below a picometre). Returns the problem.
    fn check_members(machine: &Machine, set: &TraceSet) -> Problem {
        let problem = Problem::new(machine, set).expect("problem");
        assert!(problem.groups.iter().any(|g| !g.twins.is_empty()));
        let k = ParamVector::from_fn(|i, _| 0.02 * ((i % 5) as f64 - 2.0));
        let eval = problem.evaluate(&k, None, false).expect("evaluate");
        let linear = eval.linear.expect("rows kept");
        let own = problem.predict(&k).expect("predict");
        for (i, (t, (pred, rows))) in problem.traces.iter().zip(own).enumerate() {
            let compensated = compensate_centre(&t.unit, &pred, problem.radius_mm);
            let mut projected = rows;
            project_centre_shift(&t.unit, &mut projected);
            let l = &linear[i];
            for s in 0..pred.len() {
                let residual = problem.measured[i][s] - compensated[s];
                assert!(
                    (l.residual_mm[s] - residual).abs() < 1e-11,
                    "trace {i} sample {s}: {} vs {residual}",
                    l.residual_mm[s]
                );
                let scale = projected[s].amax().max(1e-3);
                assert!(
                    (l.row(s) - projected[s]).amax() < 1e-9 * scale,
                    "trace {i} sample {s}"
                );
            }
        }
        problem
    }

    /// Conv-A's CW runs share their CCW run's compensated prediction and projected rows.
    #[test]
    fn conv_a_members_share_what_their_own_samples_give() {
        let (machine, set) = conv_a_set();
        let problem = check_members(&machine, &set);
        let twins = problem.groups.iter().flat_map(|g| &g.twins);
        assert!(twins.clone().count() > 0 && twins.clone().all(|(_, m)| is_reordering(m)));
    }

    /// A CW run that repeats one angle and misses another (as measured data may) visits other
    /// samples than its CCW run: it compensates and projects its own.
    #[test]
    fn a_conv_a_member_with_other_samples_compensates_its_own() {
        let (machine, mut set) = conv_a_set();
        let cw = set
            .traces
            .iter()
            .position(|t| t.direction == Direction::Cw)
            .expect("a CW run");
        let repeated = set.traces[cw].angles_deg[0];
        set.traces[cw].angles_deg[1] = repeated;
        let problem = check_members(&machine, &set);
        let (_, map) = problem
            .groups
            .iter()
            .flat_map(|g| &g.twins)
            .find(|(i, _)| *i == cw)
            .expect("the CW run is still a member");
        assert!(!is_reordering(map));
    }
}
