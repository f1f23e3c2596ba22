//! Whether a stated uncertainty holds against a known truth: the identification's error in
//! the observable subspace, in the principal combinations of its stated covariance. Each
//! combination divided by its σ is a standard normal if the σ are honest, so a Monte Carlo over
//! truths and set-ups checks the σ by how often `|z| ≤ 1.96` (the 95 % interval holds the
//! truth) and by the error's χ² (`Σ z²`, with as many degrees of freedom as combinations).

use nalgebra::DMatrix;
use serde::Serialize;

use crate::calibration::Identification;
use crate::model::KinematicParams;
use crate::model::params::PARAM_COUNT;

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
        let e = v.transpose() * DMatrix::from_fn(PARAM_COUNT, 1, |i, _| e[i]);
        let eig = reduced.symmetric_eigen();
        let mut z = Vec::with_capacity(r);
        for j in 0..r {
            let var = eig.eigenvalues[j];
            if var.is_nan() || var <= 0.0 {
                return None;
            }
            z.push(eig.eigenvectors.column(j).dot(&e.column(0)) / var.sqrt());
        }
        let chi2 = z.iter().map(|z| z * z).sum();
        Some(ErrorCheck { z, chi2 })
    }
}
