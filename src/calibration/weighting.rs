//! The identification's estimate and its covariance in the space of the parameters and the
//! set-up's nuisance errors. With `Z = [A | B]` (`B` the columns of every error the budget
//! states: each test's fixed and moving ball, the bar's length, the platform joints' ΔP) and
//! their priors `S`, generalised least squares estimates both together,
//!
//! `[AᵀA  C; Cᵀ  D] [δK; u] = [Aᵀr; Bᵀr]`, `C = AᵀB`, `D = BᵀB + σ²S⁻¹`,
//!
//! and eliminating `u` leaves `(AᵀA − C D⁻¹Cᵀ) δK = Aᵀr − C D⁻¹Bᵀr`: the directions a test's
//! set-up explains as well as the parameters do weigh less. From the ordinary solution (where
//! `Aᵀr = 0` on the observable subspace) one such step is the generalised solution to the
//! model's second order (its error is `|δK|²` over the machine's lever arms, a tenth of a µm
//! for the 100 µm it moves).
//!
//! Either estimate is linear in the data, `δK = L·Zᵀe` with `e` the deviations' error, so its
//! covariance is the sandwich `L·Cov(Zᵀe)·Lᵀ`, one term a source: it holds whether the weights
//! are right or not.

use std::ops::AddAssign;

use nalgebra::{DMatrix, DVector, SMatrix};

use crate::calibration::budget::{ErrorSources, SourceTerm, source};
use crate::calibration::normal::NormalMatrix;
use crate::calibration::observability::reduced_inverse;
use crate::calibration::setup::{Cov, GroupSums};
use crate::measurement::ballbar::MEAN_NORM_3D;
use crate::measurement::scheme::Scheme;
use crate::model::STRUTS;
use crate::model::params::{PARAM_COUNT, ParamVector, dq_index};

const P: usize = PARAM_COUNT;

/// The least reading noise the weights assume, mm: the ball bar's resolution, 0.1 µm.
pub const WEIGHT_NOISE_FLOOR_MM: f64 = 1e-4;

/// How the identification weighs its samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Weighting {
    /// Generalised least squares under the uncertainty budget (one step from the ordinary
    /// solution, see the module).
    #[default]
    Generalised,
    /// Every sample alike.
    Ordinary,
}

/// One source's columns of `B`.
#[derive(Clone, Debug)]
struct SourceColumns {
    name: &'static str,
    sigma_um: f64,
    cols: Vec<usize>,
}

/// The sums of `Z = [A | B]` one identification's estimate and budget need, twice: over every
/// sample (the picked samples' weighted to all, the `A` block the pass's own), what the ordinary
/// estimate and the residual are made of; and over the picked samples once each, what the
/// generalised step is made of. That step takes every block from the same samples: its normal
/// matrix is a small difference of large sums in the directions a set-up nearly explains, and
/// only the same samples' noise cancels there (the ordinary `Aᵀr` over every sample against
/// `Bᵀr` over a few would leave it amplified a thousandfold).
#[derive(Clone, Debug)]
pub(crate) struct Augmented {
    /// `ZᵀZ` over every sample.
    full: DMatrix<f64>,
    /// `ZᵀZ` over the picked samples, each once: also the covariance of [`Self::zr`] under
    /// white noise of unit σ.
    picked: DMatrix<f64>,
    /// `Zᵀr` over the picked samples.
    zr: DVector<f64>,
    /// Each nuisance column's prior variance, mm².
    prior: Vec<f64>,
    sources: Vec<SourceColumns>,
    /// The sources the inputs did not state, with where to state them.
    pub missing: Vec<String>,
    /// The columns of ΔP in `B`, when stated.
    platform: Option<usize>,
}

/// An estimate: `δK = L·Zᵀe` (`Zᵀe` over every sample or over the picked), and the step it
/// takes from the ordinary solution.
#[derive(Clone, Debug)]
pub(crate) struct Estimator {
    l: DMatrix<f64>,
    over_picked: bool,
    pub step: ParamVector,
}

/// Where each group's sums go in `Z`.
struct Layout<'a> {
    tests: Vec<&'a str>,
    /// Per test, the column in `B` of each of its local set-up columns.
    local: Vec<[Option<usize>; 6]>,
    platform: Option<usize>,
    dim: usize,
}

impl Layout<'_> {
    /// `ZᵀZ` and `Zᵀr` of `groups`, each group's sums times `scale(group)`.
    fn sums(
        &self,
        groups: &[GroupSums],
        scale: impl Fn(&GroupSums) -> f64,
    ) -> (DMatrix<f64>, DVector<f64>) {
        let dim = self.dim;
        let mut w = DMatrix::zeros(dim, dim);
        let mut zr = DVector::zeros(dim);
        for g in groups {
            let t = self.tests.iter().position(|t| *t == g.test).unwrap_or(0);
            let map = &self.local[t];
            let f = scale(g);
            w.view_mut((0, 0), (P, P)).add_assign(&(dense(&g.gram) * f));
            zr.rows_mut(0, P).add_assign(&(dense(&g.gradient) * f));
            for (j, gj) in map.iter().enumerate() {
                let Some(gj) = gj.map(|c| P + c) else {
                    continue;
                };
                zr[gj] += f * g.setup_r[j];
                for i in 0..P {
                    w[(i, gj)] += f * g.cross[(i, j)];
                    w[(gj, i)] += f * g.cross[(i, j)];
                }
                for (i, gi) in map.iter().enumerate() {
                    if let Some(gi) = gi.map(|c| P + c) {
                        w[(gi, gj)] += f * g.setup_gram[(i, j)];
                    }
                }
            }
            if let Some(c) = self.platform.map(|c| P + c) {
                let rot = platform_map(&g.rotation);
                let ap = dense(&g.gram) * &rot * f;
                let pp = rot.transpose() * &ap;
                let n = 3 * STRUTS;
                w.view_mut((0, c), (P, n)).add_assign(&ap);
                w.view_mut((c, 0), (n, P)).add_assign(&ap.transpose());
                w.view_mut((c, c), (n, n)).add_assign(&pp);
                zr.rows_mut(c, n)
                    .add_assign(&(rot.transpose() * dense(&g.gradient) * f));
                let cross = dense(&g.cross);
                for (j, gj) in map.iter().enumerate() {
                    let Some(gj) = gj.map(|c| P + c) else {
                        continue;
                    };
                    let bp = rot.transpose() * cross.column(j) * f;
                    for k in 0..n {
                        w[(gj, c + k)] += bp[k];
                        w[(c + k, gj)] += bp[k];
                    }
                }
            }
        }
        (w, zr)
    }
}

/// What the budget gives of an estimator.
pub(crate) struct Propagated {
    pub covariance: Cov,
    pub terms: Vec<SourceTerm>,
    /// `E[rᵀr]` after the estimate, mm².
    pub expected_residual_sq: f64,
    /// `Cov(δK, ΔP)`, 24 × 18, mm², when ΔP is stated.
    pub platform_cross: Option<DMatrix<f64>>,
}

/// `∂R/∂ΔP` as a map of `∂R/∂K`: `∂R/∂ΔP_i = −(∂R/∂ΔQ_i)·R` at a test's orientation `R`.
fn platform_map(rotation: &nalgebra::Matrix3<f64>) -> DMatrix<f64> {
    let mut rot = DMatrix::zeros(P, 3 * STRUTS);
    for i in 0..STRUTS {
        for a in 0..3 {
            for b in 0..3 {
                rot[(dq_index(i, a), 3 * i + b)] = -rotation[(a, b)];
            }
        }
    }
    rot
}

fn dense<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

impl Augmented {
    /// The sums of `groups` (taken at a pass's K, whose `AᵀA` over every sample is `normal`)
    /// for `scheme` with the errors `sources` states.
    pub(crate) fn new(
        groups: &[GroupSums],
        scheme: Scheme,
        sources: &ErrorSources,
        normal: &NormalMatrix,
    ) -> Self {
        let (ball_um, moving_um) = match scheme {
            Scheme::ConvA => (
                sources.conv_a_ball_shift_um,
                sources.conv_a_moving_ball_offset_um,
            ),
            Scheme::ConvB => (sources.measured_setup_um, sources.measured_setup_um),
            _ => (None, sources.measured_setup_um),
        };
        let fixed_mm = |g: &GroupSums| -> Option<f64> {
            if scheme.uses_jig() {
                sources
                    .holder_repeatability_um
                    .get(&g.holder)
                    .map(|r| r * 1e-3 / MEAN_NORM_3D)
            } else {
                ball_um.map(|s| s * 1e-3)
            }
        };
        let mut tests: Vec<(&str, Option<f64>)> = Vec::new();
        for g in groups {
            if !tests.iter().any(|(t, _)| *t == g.test) {
                tests.push((&g.test, fixed_mm(g)));
            }
        }
        // The fixed ball: 3 axes in a bore, 2 (XY) under the spindle.
        let ball_axes = if scheme.ball_under_spindle() { 2 } else { 3 };
        let fixed_known = !tests.is_empty() && tests.iter().all(|(_, s)| s.is_some());
        let mut missing = Vec::new();
        let mut prior = Vec::new();
        let mut fixed = SourceColumns {
            name: source::FIXED_BALL,
            sigma_um: 0.0,
            cols: Vec::new(),
        };
        let mut moving = SourceColumns {
            name: source::MOVING_BALL,
            sigma_um: moving_um.unwrap_or(0.0),
            cols: Vec::new(),
        };
        // Per test, the global column of each of its local set-up columns.
        let mut local: Vec<[Option<usize>; 6]> = Vec::new();
        for (_, s) in &tests {
            let mut map = [None; 6];
            if let (true, Some(s)) = (fixed_known, s) {
                fixed.sigma_um = fixed.sigma_um.max(s * 1e3);
                for slot in map.iter_mut().take(ball_axes) {
                    *slot = Some(prior.len());
                    fixed.cols.push(prior.len());
                    prior.push(s * s);
                }
            }
            if let Some(m) = moving_um {
                for slot in &mut map[3..5] {
                    *slot = Some(prior.len());
                    moving.cols.push(prior.len());
                    prior.push((m * 1e-3).powi(2));
                }
            }
            local.push(map);
        }
        let mut cols = Vec::new();
        if fixed_known {
            cols.push(fixed);
        } else {
            missing.push(if scheme.uses_jig() {
                "fixed ball (jig.holders.<name>.repeatability_um in the plan)".to_string()
            } else {
                "fixed ball (uncertainty.measured_setup_um or conv_a_ball_shift_um in the plan)"
                    .to_string()
            });
        }
        if moving_um.is_some() {
            cols.push(moving);
        } else {
            missing.push(
                "moving ball (uncertainty.measured_setup_um or conv_a_moving_ball_offset_um in the plan)"
                    .into(),
            );
        }
        // One bar-length error for every reading: one column for all tests.
        let bar = sources.bar_length_um.map(|s| {
            let c = prior.len();
            prior.push((s * 1e-3).powi(2));
            cols.push(SourceColumns {
                name: source::BAR_LENGTH,
                sigma_um: s,
                cols: vec![c],
            });
            c
        });
        if bar.is_none() {
            missing.push("bar length (uncertainty.bar_length_um in the plan)".into());
        }
        for map in &mut local {
            map[5] = bar;
        }
        let platform = sources.platform_joints_um.map(|s| {
            let c = prior.len();
            prior.extend(std::iter::repeat_n((s * 1e-3).powi(2), 3 * STRUTS));
            cols.push(SourceColumns {
                name: source::PLATFORM_JOINTS,
                sigma_um: s,
                cols: (c..c + 3 * STRUTS).collect(),
            });
            c
        });
        if platform.is_none() {
            missing.push(
                "platform joints ΔP (uncertainty.platform_joints_um in the machine file)".into(),
            );
        }
        let layout = Layout {
            tests: tests.iter().map(|(t, _)| *t).collect(),
            local,
            platform,
            dim: P + prior.len(),
        };
        let (mut full, every_r) = layout.sums(groups, |_| 1.0);
        // The parameters' own over every sample: the pass's.
        full.view_mut((0, 0), (P, P)).copy_from(&dense(normal));
        // Sums taken over every sample are their own picked ones.
        let (picked, zr) = if groups.iter().all(|g| g.noise_factor == 1.0) {
            (full.clone(), every_r)
        } else {
            layout.sums(groups, |g| 1.0 / g.noise_factor.max(f64::MIN_POSITIVE))
        };
        Self {
            full,
            picked,
            zr,
            prior,
            sources: cols,
            missing,
            platform,
        }
    }

    fn nuisance(&self) -> usize {
        self.prior.len()
    }

    /// Ordinary least squares over every sample, `M` the inverse of `AᵀA` on the observable
    /// subspace.
    pub(crate) fn ordinary(&self, m: &Cov) -> Estimator {
        let mut l = DMatrix::zeros(P, P + self.nuisance());
        l.view_mut((0, 0), (P, P)).copy_from(&dense(m));
        Estimator {
            l,
            over_picked: false,
            step: ParamVector::zeros(),
        }
    }

    /// The generalised estimate over the picked samples, weights from noise of σ `sigma_mm`
    /// and the stated priors, on the observable subspace `basis` (see the module), as a step
    /// from where the sums were taken. `None` when nothing is stated or its normal matrix is
    /// not invertible there.
    pub(crate) fn generalised(&self, basis: &[ParamVector], sigma_mm: f64) -> Option<Estimator> {
        let nb = self.nuisance();
        if nb == 0 || sigma_mm <= 0.0 {
            return None;
        }
        let mut d = self.picked.view((P, P), (nb, nb)).clone_owned();
        for (j, s2) in self.prior.iter().enumerate() {
            d[(j, j)] += sigma_mm * sigma_mm / s2;
        }
        let c = self.picked.view((0, P), (P, nb)).clone_owned();
        let x = d.cholesky()?.solve(&c.transpose());
        let ng = self.picked.view((0, 0), (P, P)) - &c * &x;
        let ng = NormalMatrix::from_fn(|i, j| 0.5 * (ng[(i, j)] + ng[(j, i)]));
        let e = dense(&reduced_inverse(basis, &ng)?);
        let f = &e * x.transpose();
        let mut l = DMatrix::zeros(P, P + nb);
        l.view_mut((0, 0), (P, P)).copy_from(&e);
        l.view_mut((0, P), (P, nb)).copy_from(&(-f));
        let step = &l * &self.zr;
        Some(Estimator {
            l,
            over_picked: true,
            step: ParamVector::from_column_slice(step.as_slice()),
        })
    }

    /// The estimator `weighting` asks for, with `m` the inverse of `AᵀA` on the observable
    /// subspace `basis` (`None`: not invertible there, and no estimate has a covariance) and
    /// the readings' noise σ `noise_mm`. The generalised weights take the noise as at least
    /// [`WEIGHT_NOISE_FLOOR_MM`]: on noise-free data the priors would otherwise weigh nothing
    /// and every direction a set-up explains would be dropped, however little it does.
    pub(crate) fn estimator(
        &self,
        m: Option<&Cov>,
        basis: &[ParamVector],
        noise_mm: f64,
        weighting: Weighting,
    ) -> Estimator {
        let Some(m) = m else {
            return self.ordinary(&Cov::zeros());
        };
        match weighting {
            Weighting::Generalised => self
                .generalised(basis, noise_mm.max(WEIGHT_NOISE_FLOOR_MM))
                .unwrap_or_else(|| self.ordinary(m)),
            Weighting::Ordinary => self.ordinary(m),
        }
    }

    /// The sums after a step `dk` on the linear model: `r' = r − A·dk`.
    pub(crate) fn moved(&mut self, dk: &ParamVector) {
        let dk = DVector::from_column_slice(dk.as_slice());
        self.zr -= self.picked.columns(0, P) * &dk;
    }

    /// The covariance of `est` with noise of σ `noise_mm` and the stated priors, one term a
    /// source (noise first), and the residual it leaves over `samples` samples.
    pub(crate) fn propagate(&self, est: &Estimator, noise_mm: f64, samples: usize) -> Propagated {
        let l = &est.l;
        let z = if est.over_picked {
            &self.picked
        } else {
            &self.full
        };
        let normal = self.full.view((0, 0), (P, P)).clone_owned();
        let s2 = noise_mm * noise_mm;
        let lz = l * z;
        let noise_cov = &lz * l.transpose() * s2;
        let mut expected = s2 * (samples as f64 - 2.0 * lz.view((0, 0), (P, P)).trace())
            + (&normal * &noise_cov).trace();
        let to_cov = |m: &DMatrix<f64>| Cov::from_fn(|i, j| m[(i, j)]);
        let sigma_of = |c: &DMatrix<f64>| -> Vec<f64> {
            (0..P).map(|i| c[(i, i)].max(0.0).sqrt() * 1e3).collect()
        };
        let mut covariance = to_cov(&noise_cov);
        let mut terms = vec![SourceTerm {
            source: source::NOISE.into(),
            sigma_um: noise_mm * 1e3,
            std_um: sigma_of(&noise_cov),
        }];
        for s in &self.sources {
            let mut c = DMatrix::zeros(P, P);
            for &j in &s.cols {
                let col = P + j;
                let v = &lz.column(col);
                c += v * v.transpose() * self.prior[j];
                let wa = self.full.view((col, 0), (1, P)) * v;
                let vnv = v.transpose() * &normal * v;
                expected += self.prior[j] * (self.full[(col, col)] - 2.0 * wa[0] + vnv[0]);
            }
            covariance += to_cov(&c);
            terms.push(SourceTerm {
                source: s.name.into(),
                sigma_um: s.sigma_um,
                std_um: sigma_of(&c),
            });
        }
        let platform_cross = self
            .platform
            .map(|c| lz.columns(P + c, 3 * STRUTS) * self.prior[c]);
        Propagated {
            covariance,
            terms,
            expected_residual_sq: expected.max(0.0),
            platform_cross,
        }
    }
}
