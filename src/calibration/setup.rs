//! Each group's sums over its set-up's sensitivities, what the uncertainty budget and the
//! generalised least-squares step are made of. A reading `|m − b|` moves by `−n` with the fixed
//! ball and by `Rᵀn` with the moving ball's offset in the tool frame (`n` the bar's unit
//! vector), and by 1 with the bar's length: no solve. The sums are taken on
//! [`SETUP_SAMPLES`] or more samples spread over the circle (the sensitivities are smooth in the
//! angle, so the sums of their products are exact to far below a per cent), weighted to all of
//! the group's samples.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector};
use rayon::prelude::*;

use crate::calibration::centre::project_centre_shift;
use crate::calibration::normal::Gram;
use crate::calibration::pass::{Evaluation, LinearTrace};
use crate::calibration::prepared::PreparedTrace;
use crate::calibration::problem::{Problem, TraceWarm};
use crate::model::KinematicParams;
use crate::model::params::{PARAM_COUNT, ParamVector};

/// Samples of a group on which its set-up sensitivities are summed: at least this many, and at
/// least one in [`SETUP_STRIDE`] (the generalised step takes every block from the picked
/// samples: a raw capture's hundred thousand would otherwise leave it a fortieth of their
/// noise averaging; one in 16 keeps a quarter of it and costs a sixteenth of a pass).
const SETUP_SAMPLES: usize = 64;

/// The longest stride between picked samples.
const SETUP_STRIDE: usize = 16;

/// The set-up's columns of a reading: the fixed ball's 3, the moving ball's 2, the bar's 1.
pub(crate) const SETUP_COLUMNS: usize = 6;

pub(crate) type Cov = SMatrix<f64, PARAM_COUNT, PARAM_COUNT>;

/// One group's sums (the runs of a test that visit the same angles).
#[derive(Clone, Debug)]
pub(crate) struct GroupSums {
    /// Its test.
    pub test: String,
    /// Its holder.
    pub holder: String,
    /// `AᵀA`.
    pub gram: Cov,
    /// `AᵀB`, `B` the set-up's [`SETUP_COLUMNS`].
    pub cross: SMatrix<f64, PARAM_COUNT, SETUP_COLUMNS>,
    /// `BᵀB`.
    pub setup_gram: SMatrix<f64, SETUP_COLUMNS, SETUP_COLUMNS>,
    /// `Aᵀr` over the picked samples (`r` the residual at the evaluated K).
    pub gradient: ParamVector,
    /// `Bᵀr` over the picked samples.
    pub setup_r: SVector<f64, SETUP_COLUMNS>,
    /// How much more white noise the picked samples' sums carry than all samples' would:
    /// `Σ w_m² / Σ w_m` over its members' weights.
    pub noise_factor: f64,
    /// The test's orientation (tool → machine).
    pub rotation: Matrix3<f64>,
}

impl GroupSums {
    /// No sums yet, for the group whose primary trace is `primary`.
    fn empty(primary: &PreparedTrace, noise_factor: f64) -> Self {
        Self {
            test: primary.test.clone(),
            holder: primary.holder.clone(),
            gram: Cov::zeros(),
            cross: SMatrix::zeros(),
            setup_gram: SMatrix::zeros(),
            gradient: ParamVector::zeros(),
            setup_r: SVector::zeros(),
            noise_factor,
            rotation: *primary.centre_pose.rotation.matrix(),
        }
    }
}

impl Problem {
    /// The set-up's columns of each of `t`'s samples, packed in a row's place (for Conv-A with
    /// the centre shift projected out, as its rows are).
    fn setup_columns(&self, t: &PreparedTrace) -> Vec<ParamVector> {
        let ball = if self.scheme.ball_under_spindle() {
            t.centre_pose.position
        } else {
            t.fixed_ball
        };
        let rotation = *t.centre_pose.rotation.matrix();
        let mut setup: Vec<ParamVector> = (0..t.unit.len())
            .map(|s| {
                let p = t.commanded_pose(s, self.radius_mm);
                let d = p.position - ball;
                let nrm = d / d.norm();
                let tool = rotation.transpose() * nrm;
                let mut b = ParamVector::zeros();
                b[0] = -nrm.x;
                b[1] = -nrm.y;
                b[2] = -nrm.z;
                b[3] = tool.x;
                b[4] = tool.y;
                b[5] = 1.0;
                b
            })
            .collect();
        if self.scheme.center_compensated() {
            project_centre_shift(&t.unit, &mut setup);
        }
        setup
    }

    /// Each group's sums at the K of `eval`: over every sample from the rows and residuals
    /// the pass kept (a problem small enough to keep them; no solve), else over picked
    /// samples solved again.
    pub(crate) fn setup_sums(&self, k: &ParamVector, eval: &Evaluation) -> Vec<GroupSums> {
        match &eval.linear {
            Some(linear)
                if linear.len() == self.traces.len()
                    && linear
                        .iter()
                        .zip(self.traces.iter())
                        .all(|(l, t)| l.has_rows() && l.residual_mm.len() == t.theta.len()) =>
            {
                self.kept_sums(eval, linear)
            }
            _ => self.picked_sums(k, &eval.warm),
        }
    }

    /// [`Self::setup_sums`] over every sample, from the rows and residuals `linear` of the
    /// pass `eval`.
    fn kept_sums(&self, eval: &Evaluation, linear: &[LinearTrace]) -> Vec<GroupSums> {
        self.groups
            .par_iter()
            .map(|g| {
                let primary = &self.traces[g.primary];
                let mut sums = GroupSums::empty(primary, 1.0);
                let members = std::iter::once(g.primary).chain(g.twins.iter().map(|(i, _)| *i));
                for i in members.clone() {
                    if let Some(t) = eval.traces.iter().find(|t| t.index == i) {
                        sums.gram += t.normal;
                        sums.gradient += t.gradient;
                    }
                }
                // A twin reading the primary's rows reads its set-up's columns there too (the
                // same pose): the primary's samples, each weighted by how many members visit
                // it. A member with rows of its own sums its own.
                let first = &linear[g.primary];
                let primary_setup = self.setup_columns(primary);
                let mut visits = vec![1.0; primary_setup.len()];
                for i in members.skip(1) {
                    let l = &linear[i];
                    match l.map().filter(|_| l.shares_rows_with(first)) {
                        Some(map) => {
                            for (&p, r) in map.iter().zip(&l.residual_mm) {
                                if let (Some(v), Some(b)) =
                                    (visits.get_mut(p), primary_setup.get(p))
                                {
                                    *v += 1.0;
                                    for j in 0..SETUP_COLUMNS {
                                        sums.setup_r[j] += b[j] * r;
                                    }
                                }
                            }
                        }
                        None => {
                            add_products(&mut sums, l, &self.setup_columns(&self.traces[i]), None)
                        }
                    }
                }
                add_products(&mut sums, first, &primary_setup, Some(&visits));
                sums
            })
            .collect()
    }

    /// [`Self::setup_sums`] over picked samples, solved again at `k`; `warm` is what the pass
    /// at `k` left (its poses and factorisations start the solves), or empty.
    pub(crate) fn picked_sums(&self, k: &ParamVector, warm: &[TraceWarm]) -> Vec<GroupSums> {
        let params = KinematicParams::from_vector(k);
        self.groups
            .par_iter()
            .enumerate()
            .filter_map(|(gi, g)| {
                let primary = &self.traces[g.primary];
                let n = primary.theta.len();
                if n == 0 {
                    return None;
                }
                let stride = n.div_ceil(SETUP_SAMPLES).clamp(1, SETUP_STRIDE);
                let picked: Vec<usize> = (0..n).step_by(stride).collect();
                let sub = subsample(primary, &picked);
                // The last pass's poses, and its factorisations where it kept them: each picked
                // sample then solves in place of where it was solved last.
                let last = warm.get(gi);
                let warm = TraceWarm {
                    poses: last
                        .filter(|w| w.poses.len() == n)
                        .map(|w| pick(&w.poses, &picked))
                        .unwrap_or_default(),
                    factors: last
                        .filter(|w| w.factors.len() == n)
                        .map(|w| pick(&w.factors, &picked))
                        .unwrap_or_default(),
                };
                let keep_factors = !warm.factors.is_empty();
                let mut rows = Vec::with_capacity(picked.len());
                let mut predicted = Vec::with_capacity(picked.len());
                self.predict_trace(&sub, &params, warm, keep_factors, true, |_, p, row| {
                    predicted.push(p);
                    rows.push(*row)
                })
                .ok()?;
                let setup = self.setup_columns(&sub);
                // Each member's residual at the picked samples (a twin reads its own sample of
                // the same command), and its weight: its samples over the picked.
                let members = std::iter::once((g.primary, None))
                    .chain(g.twins.iter().map(|(i, map)| (*i, Some(map))));
                let mut residuals: Vec<(f64, Vec<f64>)> = Vec::new();
                for (i, map) in members {
                    let measured = &self.measured[i];
                    let own: Vec<Option<usize>> = match map {
                        None => picked.iter().map(|&s| Some(s)).collect(),
                        Some(map) => {
                            let mut inv = vec![None; n];
                            for (j, &p) in map.iter().enumerate() {
                                if let Some(slot) = inv.get_mut(p) {
                                    slot.get_or_insert(j);
                                }
                            }
                            picked.iter().map(|&s| inv[s]).collect()
                        }
                    };
                    let mut r: Vec<f64> = own
                        .iter()
                        .zip(&predicted)
                        .map(|(j, p)| j.and_then(|j| measured.get(j)).map_or(0.0, |m| m - p))
                        .collect();
                    if self.scheme.center_compensated() {
                        remove_centre_shift(&sub.unit, &mut r);
                    }
                    let w = self.traces[i].theta.len() as f64 / picked.len() as f64;
                    residuals.push((w, r));
                }
                if self.scheme.center_compensated() {
                    project_centre_shift(&sub.unit, &mut rows);
                }
                let total: f64 = residuals.iter().map(|(w, _)| w).sum();
                let squares: f64 = residuals.iter().map(|(w, _)| w * w).sum();
                let mut sums =
                    GroupSums::empty(primary, if total > 0.0 { squares / total } else { 1.0 });
                // `AᵀA` as the passes take it (one matrix product); the set-up's few columns by
                // hand (nalgebra's products of 24-row temporaries, a sample at a time, cost ten
                // times more).
                let mut gram = Gram::default();
                gram.add(&rows, total);
                sums.gram = gram.normal();
                for (s, (a, b)) in rows.iter().zip(&setup).enumerate() {
                    let r: f64 = residuals.iter().map(|(w, r)| w * r[s]).sum();
                    sums.gradient += a * r;
                    for j in 0..SETUP_COLUMNS {
                        let bj = b[j] * total;
                        sums.setup_r[j] += b[j] * r;
                        for i in 0..PARAM_COUNT {
                            sums.cross[(i, j)] += a[i] * bj;
                        }
                        for i in 0..SETUP_COLUMNS {
                            sums.setup_gram[(i, j)] += b[i] * bj;
                        }
                    }
                }
                Some(sums)
            })
            .collect()
    }
}

/// Adds `l`'s products with its set-up's columns `setup` to `sums`: `AᵀB`, `BᵀB` each sample
/// weighted by `visits` (1 without), and `Bᵀr` of `l`'s own residuals. As matrix products: ten
/// times a sample-by-sample loop's speed.
fn add_products(
    sums: &mut GroupSums,
    l: &LinearTrace,
    setup: &[ParamVector],
    visits: Option<&[f64]>,
) {
    let n = setup.len().min(l.residual_mm.len());
    let weight = |s: usize| visits.and_then(|v| v.get(s)).copied().unwrap_or(1.0);
    let a = DMatrix::from_fn(n, PARAM_COUNT, |s, j| l.row(s)[j]);
    let b = DMatrix::from_fn(n, SETUP_COLUMNS, |s, j| setup[s][j]);
    let bw = DMatrix::from_fn(n, SETUP_COLUMNS, |s, j| setup[s][j] * weight(s));
    let r = DVector::from_column_slice(&l.residual_mm[..n]);
    let cross = a.tr_mul(&bw);
    let setup_gram = b.tr_mul(&bw);
    let setup_r = b.tr_mul(&r);
    sums.cross += SMatrix::<f64, PARAM_COUNT, SETUP_COLUMNS>::from_fn(|i, j| cross[(i, j)]);
    sums.setup_gram +=
        SMatrix::<f64, SETUP_COLUMNS, SETUP_COLUMNS>::from_fn(|i, j| setup_gram[(i, j)]);
    sums.setup_r += SVector::<f64, SETUP_COLUMNS>::from_fn(|i, _| setup_r[i]);
}

/// Removes the least-squares `(cos θ, sin θ)` component of `r`, as Conv-A's compensation
/// removes a centre shift (to first order).
fn remove_centre_shift(unit: &[[f64; 2]], r: &mut [f64]) {
    let mut rows: Vec<ParamVector> = r
        .iter()
        .map(|v| {
            let mut row = ParamVector::zeros();
            row[0] = *v;
            row
        })
        .collect();
    project_centre_shift(unit, &mut rows);
    for (v, row) in r.iter_mut().zip(&rows) {
        *v = row[0];
    }
}

/// The entries of `v` at `picked`.
fn pick<T: Clone>(v: &[T], picked: &[usize]) -> Vec<T> {
    picked.iter().map(|&s| v[s].clone()).collect()
}

/// `t` at the samples `picked` only.
fn subsample(t: &PreparedTrace, picked: &[usize]) -> PreparedTrace {
    PreparedTrace {
        test: t.test.clone(),
        direction: t.direction,
        holder: t.holder.clone(),
        nominal: t.nominal,
        fixed_ball: t.fixed_ball,
        strut_offsets_mm: t.strut_offsets_mm,
        theta: pick(&t.theta, picked),
        unit: pick(&t.unit, picked),
        commanded: pick(&t.commanded, picked),
        centre_commanded: t.centre_commanded,
        centre_pose: t.centre_pose,
    }
}

/// σ of the readings' white noise, mm, from their fourth differences (a smooth deviation of
/// tens of µm adds nothing to them; white noise of σ gives them a variance of 70σ²), pooled
/// over the traces. `None` when no trace has five samples.
pub(crate) fn noise_sigma_mm(problem: &Problem) -> Option<f64> {
    let mut sum = 0.0;
    let mut count = 0usize;
    for m in &problem.measured {
        for w in m.windows(5) {
            let d4 = w[0] - 4.0 * w[1] + 6.0 * w[2] - 4.0 * w[3] + w[4];
            sum += d4 * d4;
            count += 1;
        }
    }
    (count > 0).then(|| (sum / (70.0 * count as f64)).sqrt())
}
