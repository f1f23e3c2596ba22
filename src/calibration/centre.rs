//! Conv-A's centre compensation (eq. 6) and the first-order form of it that its sensitivity
//! rows need.

use nalgebra::{Matrix2, SMatrix, Vector2};

use crate::model::params::{PARAM_COUNT, ParamVector};

/// Removes the least-squares `(cos θ, sin θ)` component — a centre shift, to first order — from
/// every sensitivity column of one trace; `unit` holds each sample's `(cos θ, sin θ)`.
pub fn project_centre_shift(unit: &[[f64; 2]], rows: &mut [ParamVector]) {
    let mut ctc = Matrix2::zeros();
    let mut cta = SMatrix::<f64, 2, PARAM_COUNT>::zeros();
    for (u, row) in unit.iter().zip(rows.iter()) {
        let c = Vector2::from(*u);
        ctc += c * c.transpose();
        cta += c * row.transpose();
    }
    let Some(inv) = ctc.try_inverse() else { return };
    let coef_a = inv * cta;
    for (u, row) in unit.iter().zip(rows.iter_mut()) {
        let c = Vector2::from(*u);
        *row -= (c.transpose() * coef_a).transpose();
    }
}

/// Centre compensation of a measured trace (eq. 6): fit the least-squares circle to the trace
/// points and re-compute the deviation from the reference radius about the fitted centre;
/// `unit` holds each sample's `(cos θ, sin θ)`.
pub fn compensate_centre(unit: &[[f64; 2]], deviation_mm: &[f64], radius_mm: f64) -> Vec<f64> {
    let points: Vec<[f64; 2]> = unit
        .iter()
        .zip(deviation_mm)
        .map(|(u, d)| [(radius_mm + d) * u[0], (radius_mm + d) * u[1]])
        .collect();
    let Some(fit) = crate::measurement::circle::fit_circle(&points) else {
        return deviation_mm.to_vec();
    };
    points
        .iter()
        .map(|p| (p[0] - fit.center[0]).hypot(p[1] - fit.center[1]) - radius_mm)
        .collect()
}
