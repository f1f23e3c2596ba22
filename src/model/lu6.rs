//! A 6×6 LU factorisation with partial pivoting that solves with the matrix and with its
//! transpose: forward kinematics needs `J⁻¹·r`, the sensitivity `J⁻ᵀ·n`, from one factorisation.

use nalgebra::{Matrix6, Vector6};

/// `P·J = L·U`, stored compactly.
#[derive(Clone, Copy, Debug)]
pub struct Lu6 {
    lu: [[f64; 6]; 6],
    perm: [usize; 6],
}

impl Lu6 {
    /// Factorises `j`; `None` when a pivot vanishes (singular).
    #[inline]
    pub fn new(j: &Matrix6<f64>) -> Option<Self> {
        let mut a = [[0.0; 6]; 6];
        for (r, row) in a.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = j[(r, c)];
            }
        }
        let mut perm = [0, 1, 2, 3, 4, 5];
        let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..6 {
            let mut p = k;
            for r in k + 1..6 {
                if a[r][k].abs() > a[p][k].abs() {
                    p = r;
                }
            }
            // Written so that a NaN pivot also counts as singular.
            if a[p][k].abs().partial_cmp(&(1e-13 * scale)) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            a.swap(k, p);
            perm.swap(k, p);
            let inv = 1.0 / a[k][k];
            for r in k + 1..6 {
                let f = a[r][k] * inv;
                a[r][k] = f;
                for c in k + 1..6 {
                    a[r][c] -= f * a[k][c];
                }
            }
        }
        Some(Self { lu: a, perm })
    }

    /// Solves `J·x = b`.
    #[inline]
    pub fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let a = &self.lu;
        let mut y = [0.0; 6];
        for r in 0..6 {
            let mut s = b[self.perm[r]];
            for c in 0..r {
                s -= a[r][c] * y[c];
            }
            y[r] = s;
        }
        for r in (0..6).rev() {
            let mut s = y[r];
            for c in r + 1..6 {
                s -= a[r][c] * y[c];
            }
            y[r] = s / a[r][r];
        }
        Vector6::from(y)
    }

    /// Solves `Jᵀ·x = b`.
    #[inline]
    pub fn solve_transpose(&self, b: &Vector6<f64>) -> Vector6<f64> {
        // Jᵀ = Uᵀ·Lᵀ·P, so solve Uᵀ z = b, Lᵀ y = z, then x = Pᵀ y.
        let a = &self.lu;
        let mut z = [0.0; 6];
        for r in 0..6 {
            let mut s = b[r];
            for c in 0..r {
                s -= a[c][r] * z[c];
            }
            z[r] = s / a[r][r];
        }
        for r in (0..6).rev() {
            let mut s = z[r];
            for c in r + 1..6 {
                s -= a[c][r] * z[c];
            }
            z[r] = s;
        }
        let mut x = [0.0; 6];
        for r in 0..6 {
            x[self.perm[r]] = z[r];
        }
        Vector6::from(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_both_ways() {
        let j = Matrix6::from_fn(|r, c| {
            ((r * 7 + c * 3) % 11) as f64 - 5.0 + if r == c { 0.5 } else { 0.0 }
        });
        let b = Vector6::new(1.0, -2.0, 3.0, 0.5, -0.25, 4.0);
        let lu = Lu6::new(&j).expect("regular");
        assert!((j * lu.solve(&b) - b).amax() < 1e-10);
        assert!((j.transpose() * lu.solve_transpose(&b) - b).amax() < 1e-10);
        assert!(Lu6::new(&Matrix6::zeros()).is_none());
    }
}
