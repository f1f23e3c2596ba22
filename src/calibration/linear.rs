//! One trace's residuals and sensitivity rows as a pass leaves them, for the passes predicted
//! on the linear model and the set-up's sums.

use std::sync::Arc;

use crate::calibration::normal::NormalMatrix;
use crate::calibration::pass::TraceSums;
use crate::model::params::ParamVector;

/// One trace's residuals (mm) and sensitivity rows at the evaluated K.
#[derive(Clone, Debug, Default)]
pub struct LinearTrace {
    /// `measured − predicted` per sample, mm.
    pub residual_mm: Vec<f64>,
    /// The rows, shared by the traces of a group (the same poses give the same rows).
    pub(super) rows: Arc<Vec<ParamVector>>,
    /// For a trace that shares another's rows: that trace's sample for each of its own.
    pub(super) map: Option<Arc<[usize]>>,
}

impl LinearTrace {
    /// Whether it kept its rows (else only its residuals).
    pub fn has_rows(&self) -> bool {
        !self.rows.is_empty()
    }

    /// Whether its rows are `other`'s (a twin's, read through its map).
    pub(super) fn shares_rows_with(&self, other: &LinearTrace) -> bool {
        Arc::ptr_eq(&self.rows, &other.rows)
    }

    /// For a trace that shares another's rows: that trace's sample for each of its own.
    pub(super) fn map(&self) -> Option<&[usize]> {
        self.map.as_deref()
    }

    /// `∂R/∂K` of sample `s` (for Conv-A with the centre shift projected out).
    pub fn row(&self, s: usize) -> &ParamVector {
        match &self.map {
            Some(map) => &self.rows[map[s]],
            None => &self.rows[s],
        }
    }

    /// This trace's sums: its `AᵀA` is `normal`, and `Aᵀr` (zero without rows), `rᵀr` and the
    /// largest |r| are summed over its samples.
    pub(super) fn sums(&self, index: usize, normal: NormalMatrix) -> TraceSums {
        let mut sums = TraceSums {
            index,
            normal,
            gradient: ParamVector::zeros(),
            residual_sq: 0.0,
            residual_max: 0.0,
            samples: self.residual_mm.len(),
        };
        let rows = !self.rows.is_empty();
        for (s, r) in self.residual_mm.iter().enumerate() {
            if rows {
                sums.gradient += self.row(s) * *r;
            }
            sums.residual_sq += r * r;
            sums.residual_max = sums.residual_max.max(r.abs());
        }
        sums
    }
}
