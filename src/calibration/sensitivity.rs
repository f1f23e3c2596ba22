//! Model prediction of each ball-bar sample under a hypothesis K, and its exact sensitivity
//! `∂R/∂K` by implicit differentiation of the forward kinematics.
//!
//! With `g_i(T, K) = |p + R·P_i − Q_i − ΔQ_i| − (L_cmd,i + ΔL_i) = 0`, `dT/dK = −J⁻¹·∂g/∂K`,
//! where `∂g_i/∂ΔL_i = −1` and `∂g_i/∂ΔQ_i = −u_iᵀ`. The bar length `R = |p − b|` needs only
//! `nᵀ·dp/dK`, so one transposed 6×6 solve per sample gives the whole row (the adjoint
//! `w = J⁻ᵀ·[n; 0]`): `∂R/∂ΔL_i = w_i`, `∂R/∂ΔQ_i = w_i·u_i`.

use nalgebra::{Matrix3x6, Matrix6, SMatrix, Vector3, Vector6};

use crate::model::kinematics::SolvedState;
use crate::model::kinematics::jacobian;
use crate::model::lu6::Inverse6;
use crate::model::params::{PARAM_COUNT, ParamVector, dq_index};
use crate::model::{Geometry, Pose, STRUTS};

/// `∂p/∂K` (3×24) of the tool tip at a solved pose, for the model geometry `g`.
pub fn tip_sensitivity(g: &Geometry, pose: &Pose) -> Option<SMatrix<f64, 3, PARAM_COUNT>> {
    let (j, u, _) = jacobian(g, pose);
    let lu = j.lu();
    // dT/dK = −J⁻¹·G, G_i = −e_i (ΔL_i) and −u_iᵀ (ΔQ_i): so dT/dΔL_i = J⁻¹·e_i and
    // dT/dΔQ_i,k = J⁻¹·e_i·u_i,k. Only the position rows (v) are needed.
    let inv: Matrix6<f64> = lu.try_inverse()?;
    let top: Matrix3x6<f64> = inv.fixed_rows::<3>(0).into_owned();
    let mut out = SMatrix::<f64, 3, PARAM_COUNT>::zeros();
    for i in 0..STRUTS {
        let col = top.column(i);
        out.set_column(i, &col);
        for k in 0..3 {
            out.set_column(dq_index(i, k), &(col * u[i][k]));
        }
    }
    Some(out)
}

/// The row `∂R/∂K` of a sample whose bar runs from the fixed ball to the tool tip along the
/// unit vector `n`, from the state a forward solve leaves (one transposed solve, refined when
/// its factorisation came from a nearby pose, or replaced in `lu` when too far off). `None`
/// when the Jacobian is singular.
#[inline]
pub fn radial_row_solved(
    state: &SolvedState,
    lu: &mut Inverse6,
    n: &Vector3<f64>,
) -> Option<ParamVector> {
    let w = state.solve_transpose(lu, &Vector6::new(n.x, n.y, n.z, 0.0, 0.0, 0.0))?;
    Some(row_from_adjoint(&w, &state.units))
}

/// `∂R/∂ΔL_i = w_i`, `∂R/∂ΔQ_i = w_i·u_i`.
#[inline]
fn row_from_adjoint(w: &Vector6<f64>, u: &[Vector3<f64>; STRUTS]) -> ParamVector {
    let mut row = ParamVector::zeros();
    for i in 0..STRUTS {
        row[i] = w[i];
        row[dq_index(i, 0)] = w[i] * u[i].x;
        row[dq_index(i, 1)] = w[i] * u[i].y;
        row[dq_index(i, 2)] = w[i] * u[i].z;
    }
    row
}
