//! The normal equations `AᵀA` of a pass, as matrix products over the rows where they lie.

use nalgebra::SMatrix;

use crate::model::params::{PARAM_COUNT, ParamVector};

/// `AᵀA` and friends.
pub type NormalMatrix = SMatrix<f64, PARAM_COUNT, PARAM_COUNT>;

// A slice of rows is read as one row-major matrix, `PARAM_COUNT` values a row.
const _: () = assert!(std::mem::size_of::<ParamVector>() == PARAM_COUNT * 8);

/// Accumulates `AᵀA` a block of rows at a time, each block one matrix product (which uses the
/// widest vector instructions the processor has), straight from the rows' own storage.
pub(crate) struct Gram {
    /// Row-major 24 × 24.
    sum: [f64; PARAM_COUNT * PARAM_COUNT],
}

impl Default for Gram {
    fn default() -> Self {
        Self {
            sum: [0.0; PARAM_COUNT * PARAM_COUNT],
        }
    }
}

impl Gram {
    /// `AᵀA += weight · BᵀB` for the rows `B`.
    pub(crate) fn add(&mut self, rows: &[ParamVector], weight: f64) {
        let k = rows.len();
        if k == 0 {
            return;
        }
        let n = PARAM_COUNT as isize;
        let b = rows.as_ptr().cast::<f64>();
        // SAFETY: a `ParamVector` is 24 contiguous f64 (nalgebra's `repr(C)` matrix over a
        // `repr(transparent)` array; the size is asserted above), so `rows` is the k×24
        // row-major matrix B (row stride 24, column stride 1), read also as Bᵀ (24×k: row
        // stride 1, column stride 24); `sum` is a separate 24×24 row-major buffer.
        unsafe {
            matrixmultiply::dgemm(
                PARAM_COUNT,
                k,
                PARAM_COUNT,
                weight,
                b,
                1,
                n,
                b,
                n,
                1,
                1.0,
                self.sum.as_mut_ptr(),
                n,
                1,
            );
        }
    }

    /// The sum, symmetrised so that the rounding of the products cannot leave it skew.
    pub(crate) fn normal(&self) -> NormalMatrix {
        let a = &self.sum;
        NormalMatrix::from_fn(|i, j| 0.5 * (a[i * PARAM_COUNT + j] + a[j * PARAM_COUNT + i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_blocks_sum_to_the_product_of_all_rows() {
        let rows: Vec<ParamVector> = (0..37)
            .map(|k| ParamVector::from_fn(|i, _| ((k * 31 + i * 7) % 13) as f64 - 6.0))
            .collect();
        let mut gram = Gram::default();
        gram.add(&rows[..20], 1.0);
        gram.add(&rows[20..], 1.0);
        gram.add(&rows[..5], 2.0);
        let mut expected = NormalMatrix::zeros();
        for (k, r) in rows.iter().enumerate() {
            let w = if k < 5 { 3.0 } else { 1.0 };
            expected += r * r.transpose() * w;
        }
        assert!((gram.normal() - expected).amax() < 1e-9 * expected.amax());
    }
}
