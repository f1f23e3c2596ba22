//! Whether a stated uncertainty holds against a known truth: the identification's error in
//! the observable subspace, in the principal combinations of its stated covariance. Each
//! combination divided by its σ is a standard normal if the σ are honest, so a Monte Carlo over
//! truths and set-ups checks the σ by how often `|z| ≤ 1.96` (the 95 % interval holds the
//! truth) and by the error's χ² (`Σ z²`, with as many degrees of freedom as combinations).

use nalgebra::{DMatrix, DVector, Vector3};
use serde::Serialize;

use crate::calibration::budget::source;
use crate::calibration::sensitivity::tip_sensitivity;
use crate::calibration::{Identification, Uncertainty};
use crate::measurement::plan::ResolvedTest;
use crate::model::params::{PARAM_COUNT, PlatformErrors, dq_index};
use crate::model::{Geometry, KinematicParams, Machine, Pose, STRUTS, StrutModel};

/// The two-sided 95 % point of a standard normal.
pub const Z95: f64 = 1.959_963_984_540_054;

/// An identification's error against a truth, in units of its own σ.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ErrorCheck {
    /// The error's component along each principal combination of the stated covariance in the
    /// observable subspace, divided by that combination's σ.
    pub z: Vec<f64>,
    /// `Σ z²`.
    pub chi2: f64,
}

impl ErrorCheck {
    /// Degrees of freedom: the observable combinations.
    pub fn dof(&self) -> usize {
        self.z.len()
    }

    /// How many combinations' 95 % intervals hold the truth.
    pub fn covered_95(&self) -> usize {
        self.z.iter().filter(|z| z.abs() <= Z95).count()
    }
}

impl ErrorCheck {
    /// The check of an `error` whose stated covariance is `cov`, in the principal combinations
    /// of `cov` with a variance above 1e-8 of the largest (a σ above 1e-4 of the largest): in
    /// the others the statement holds the error to nanometres, and what is left there is the
    /// model's second order, not its σ. `None` when `cov` has no variance.
    fn of(error: &DVector<f64>, cov: &DMatrix<f64>) -> Option<Self> {
        let eig = cov.clone().symmetric_eigen();
        let largest = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
        if largest.is_nan() || largest <= 0.0 {
            return None;
        }
        let z: Vec<f64> = (0..eig.eigenvalues.len())
            .filter(|&j| eig.eigenvalues[j] > 1e-6 * largest)
            .map(|j| eig.eigenvectors.column(j).dot(error) / eig.eigenvalues[j].sqrt())
            .collect();
        let chi2 = z.iter().map(|z| z * z).sum();
        Some(Self { z, chi2 })
    }
}

impl Identification {
    /// The error of this identification against `truth`, in its stated σ (see the module).
    /// `None` when it has no observable subspace or no covariance there.
    pub fn error_check(&self, truth: &KinematicParams) -> Option<ErrorCheck> {
        let basis = &self.observability.basis;
        let cov = self.uncertainty.covariance_mm2()?;
        let r = basis.len();
        if r == 0 {
            return None;
        }
        let v = DMatrix::from_fn(PARAM_COUNT, r, |i, j| basis[j][i]);
        let c = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| cov[(i, j)]);
        let reduced = v.transpose() * c * &v;
        let e = self.params.to_vector() - truth.to_vector();
        let e = v.transpose() * DVector::from_iterator(PARAM_COUNT, e.iter().copied());
        ErrorCheck::of(&e, &reduced)
    }

    /// Where the true machine's tool goes at the centre poses of `tests` with this model in the
    /// controller, against where it was commanded, with the work offset zeroed at the first
    /// test of each tool (touching off removes that constant, the blind common Z among it), in
    /// the stated σ of the prediction: the parameters' covariance and the platform joints'
    /// errors ΔP, which move the tip too (with their covariance with the estimate). `None`
    /// without a covariance, with fewer than two tests of a tool, or where the machine cannot
    /// reach a pose.
    pub fn tip_error_check(
        &self,
        machine: &Machine,
        tests: &[ResolvedTest],
        truth: &KinematicParams,
        platform: &PlatformErrors,
    ) -> Option<ErrorCheck> {
        let tip = self.uncertainty.tip_covariance()?;
        let n = tip.size();
        // Each pose's tip error and its first-order map `[−∂p/∂K, ∂p/∂ΔP]` from y.
        let mut rows: Vec<(f64, Vector3<f64>, DMatrix<f64>)> = Vec::new();
        for t in tests {
            let pose = t.center_pose();
            let controller = StrutModel::new(machine, t.tool_length_mm, &self.params);
            let real = StrutModel::real(machine, t.tool_length_mm, truth, platform);
            let actual = real.realise(&controller.command(&pose), &pose).ok()?.pose;
            let f = TipCovariance::map(&controller.geometry, &pose)?;
            rows.push((t.tool_length_mm, actual.position - pose.position, f));
        }
        // Zeroed at the first test of each tool.
        let mut errors = Vec::new();
        let mut maps = Vec::new();
        for (k, (tool, e, f)) in rows.iter().enumerate() {
            let Some(first) = rows.iter().position(|(t, _, _)| t == tool) else {
                continue;
            };
            if first == k {
                continue;
            }
            let (_, e0, f0) = &rows[first];
            errors.extend((e - e0).iter().copied());
            maps.push(f - f0);
        }
        if maps.is_empty() {
            return None;
        }
        let mut f = DMatrix::zeros(3 * maps.len(), n);
        for (k, m) in maps.iter().enumerate() {
            f.view_mut((3 * k, 0), (3, n)).copy_from(m);
        }
        ErrorCheck::of(&DVector::from_vec(errors), &tip.of(&f))
    }
}

impl Uncertainty {
    /// The covariance of what the tip's prediction by the identified model depends on (see
    /// [`TipCovariance`]); `None` without a covariance.
    pub fn tip_covariance(&self) -> Option<TipCovariance> {
        const P: usize = 3 * STRUTS;
        let cov = self.covariance_mm2()?;
        let cross = &self.platform_cross_mm2;
        let sigma_p_mm = self
            .budget
            .iter()
            .find(|t| t.source == source::PLATFORM_JOINTS)
            .map_or(0.0, |t| t.sigma_um * 1e-3);
        let n = PARAM_COUNT + P;
        let mut sy = DMatrix::zeros(n, n);
        for i in 0..PARAM_COUNT {
            for j in 0..PARAM_COUNT {
                sy[(i, j)] = cov[(i, j)];
            }
            for j in 0..P {
                let x = cross.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0);
                sy[(i, PARAM_COUNT + j)] = x;
                sy[(PARAM_COUNT + j, i)] = x;
            }
        }
        for j in 0..P {
            sy[(PARAM_COUNT + j, PARAM_COUNT + j)] = sigma_p_mm * sigma_p_mm;
        }
        Some(TipCovariance { sy })
    }
}

/// The joint covariance of `y = [K̂ − K; ΔP]` (mm²): the parameters' error and the platform
/// joints' errors ΔP, which move the tip too, with their covariance with the estimate. The
/// tip's error where the controller runs the model is `F·y` to first order, `F` from
/// [`TipCovariance::map`].
#[derive(Clone, Debug)]
pub struct TipCovariance {
    sy: DMatrix<f64>,
}

impl TipCovariance {
    /// The length of `y`.
    pub fn size(&self) -> usize {
        self.sy.nrows()
    }

    /// `F` at `pose` for a controller of `geometry`: `[−∂p/∂K, ∂p/∂ΔP]`, 3 rows (`None` at a
    /// singular pose).
    pub fn map(geometry: &Geometry, pose: &Pose) -> Option<DMatrix<f64>> {
        let j = tip_sensitivity(geometry, pose)?;
        let r = pose.rotation.matrix();
        let mut f = DMatrix::zeros(3, PARAM_COUNT + 3 * STRUTS);
        for a in 0..3 {
            for k in 0..PARAM_COUNT {
                f[(a, k)] = -j[(a, k)];
            }
            for i in 0..STRUTS {
                for c in 0..3 {
                    // ∂p/∂ΔP_i = −(∂p/∂ΔQ_i)·R.
                    let v: f64 = (0..3).map(|b| j[(a, dq_index(i, b))] * r[(b, c)]).sum();
                    f[(a, PARAM_COUNT + 3 * i + c)] = -v;
                }
            }
        }
        Some(f)
    }

    /// The covariance of `F·y`, mm².
    pub fn of(&self, f: &DMatrix<f64>) -> DMatrix<f64> {
        f * &self.sy * f.transpose()
    }
}
