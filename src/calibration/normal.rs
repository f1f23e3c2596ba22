//! The normal equations of a pass, accumulated a chunk of rows at a time.

use crate::calibration::problem::NormalMatrix;
use crate::model::params::{PARAM_COUNT, ParamVector};

/// Rows buffered before each rank-k update of `AᵀA`: large enough for the matrix product to
/// run at full speed, small enough to stay in cache.
const ACCUMULATOR_CHUNK: usize = 2048;

/// Accumulates `AᵀA`, `Aᵀr`, `rᵀr`. Rows are buffered and added as one matrix product per
/// chunk, which uses the widest vector instructions the processor has.
pub(crate) struct NormalAccumulator {
    normal: [f64; PARAM_COUNT * PARAM_COUNT],
    rows: Vec<f64>,
    pub(crate) gradient: ParamVector,
    pub(crate) residual_sq: f64,
}

impl Default for NormalAccumulator {
    fn default() -> Self {
        Self {
            normal: [0.0; PARAM_COUNT * PARAM_COUNT],
            rows: Vec::with_capacity(ACCUMULATOR_CHUNK * PARAM_COUNT),
            gradient: ParamVector::zeros(),
            residual_sq: 0.0,
        }
    }
}

impl NormalAccumulator {
    #[inline]
    pub(crate) fn add(&mut self, row: &ParamVector, residual: f64) {
        self.rows.extend_from_slice(row.as_slice());
        self.gradient += row * residual;
        self.residual_sq += residual * residual;
        if self.rows.len() >= ACCUMULATOR_CHUNK * PARAM_COUNT {
            self.flush();
        }
    }

    /// `normal += Bᵀ·B` for the buffered rows `B` (row-major, `PARAM_COUNT` wide).
    fn flush(&mut self) {
        let k = self.rows.len() / PARAM_COUNT;
        if k == 0 {
            return;
        }
        let n = PARAM_COUNT as isize;
        let b = self.rows.as_ptr();
        // SAFETY: `rows` holds `k` rows of `PARAM_COUNT` values, read as the k×24 matrix B
        // (row stride 24, column stride 1) and as its transpose Bᵀ (24×k: row stride 1,
        // column stride 24); `normal` is a separate 24×24 row-major buffer, written only.
        unsafe {
            matrixmultiply::dgemm(
                PARAM_COUNT,
                k,
                PARAM_COUNT,
                1.0,
                b,
                1,
                n,
                b,
                n,
                1,
                1.0,
                self.normal.as_mut_ptr(),
                n,
                1,
            );
        }
        self.rows.clear();
    }

    pub(crate) fn normal(&mut self) -> NormalMatrix {
        self.flush();
        // Symmetrised so that the rounding of the product cannot leave it slightly skew.
        let a = &self.normal;
        NormalMatrix::from_fn(|i, j| 0.5 * (a[i * PARAM_COUNT + j] + a[j * PARAM_COUNT + i]))
    }
}
