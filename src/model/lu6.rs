//! A 6×6 LU factorisation with partial pivoting that solves with the matrix and with its
//! transpose: forward kinematics needs `J⁻¹·r`, the sensitivity `J⁻ᵀ·n`, from one factorisation.

use nalgebra::{Matrix6, Vector6};

/// `P·J = L·U`, stored compactly by column (`lu[c][r]`): `L` below the diagonal (unit
/// diagonal implied), `U` on and above it.
#[derive(Clone, Copy, Debug)]
pub struct Lu6 {
    lu: [[f64; 6]; 6],
    inv_diag: [f64; 6],
    perm: [usize; 6],
}

impl Lu6 {
    /// Factorises `j`; `None` when a pivot vanishes (singular) or is not finite.
    #[inline]
    pub fn new(j: &Matrix6<f64>) -> Option<Self> {
        // nalgebra stores by column, which is the layout the elimination below wants: its
        // inner loops run down whole columns of fixed length and vectorise.
        let mut a: [[f64; 6]; 6] = j.data.0;
        let mut perm = [0, 1, 2, 3, 4, 5];
        let mut inv_diag = [0.0; 6];
        // The size of J for the singularity test: column sums of |J| in six independent lanes
        // (a max with NaN semantics or one running sum would serialise the loop).
        let mut lanes = [0.0f64; 6];
        for col in &a {
            for r in 0..6 {
                lanes[r] += col[r].abs();
            }
        }
        let tiny = 1e-13 * (lanes[0] + lanes[1] + lanes[2] + lanes[3] + lanes[4] + lanes[5]);
        // One call per column with the column as a constant, so every loop has fixed bounds
        // and unrolls.
        let ok = eliminate::<0>(&mut a, &mut perm, &mut inv_diag, tiny)
            && eliminate::<1>(&mut a, &mut perm, &mut inv_diag, tiny)
            && eliminate::<2>(&mut a, &mut perm, &mut inv_diag, tiny)
            && eliminate::<3>(&mut a, &mut perm, &mut inv_diag, tiny)
            && eliminate::<4>(&mut a, &mut perm, &mut inv_diag, tiny)
            && eliminate::<5>(&mut a, &mut perm, &mut inv_diag, tiny);
        if !ok {
            return None;
        }
        Some(Self {
            lu: a,
            inv_diag,
            perm,
        })
    }

    /// Reciprocals of U's diagonal.
    pub fn inv_diag(&self) -> [f64; 6] {
        self.inv_diag
    }

    /// Solves `J·x = b`.
    #[inline]
    pub fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let a = &self.lu;
        let mut y = [0.0; 6];
        for r in 0..6 {
            let mut s = b[self.perm[r]];
            for c in 0..r {
                s -= a[c][r] * y[c];
            }
            y[r] = s;
        }
        for r in (0..6).rev() {
            let mut s = y[r];
            for c in r + 1..6 {
                s -= a[c][r] * y[c];
            }
            y[r] = s * self.inv_diag[r];
        }
        Vector6::from(y)
    }

    /// Solves `Jᵀ·x = b`.
    #[inline]
    pub fn solve_transpose(&self, b: &Vector6<f64>) -> Vector6<f64> {
        // Jᵀ = Uᵀ·Lᵀ·P: solve Uᵀ·z = b, then Lᵀ·y = z, then x = Pᵀ·y.
        let a = &self.lu;
        let mut z = [0.0; 6];
        for r in 0..6 {
            let mut s = b[r];
            for c in 0..r {
                s -= a[r][c] * z[c];
            }
            z[r] = s * self.inv_diag[r];
        }
        for r in (0..6).rev() {
            let mut s = z[r];
            for c in r + 1..6 {
                s -= a[r][c] * z[c];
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

/// Step `K` of the elimination: pivot on column `K`, store its multipliers, update the
/// columns to its right. `false` when the pivot is (numerically) zero or not finite.
#[inline(always)]
fn eliminate<const K: usize>(
    a: &mut [[f64; 6]; 6],
    perm: &mut [usize; 6],
    inv_diag: &mut [f64; 6],
    tiny: f64,
) -> bool {
    let mut p = K;
    let mut best = a[K][K].abs();
    for r in K + 1..6 {
        let v = a[K][r].abs();
        if v > best {
            best = v;
            p = r;
        }
    }
    // Written so that a NaN pivot also counts as singular.
    if best.partial_cmp(&tiny) != Some(std::cmp::Ordering::Greater) {
        return false;
    }
    if p != K {
        for col in a.iter_mut() {
            col.swap(K, p);
        }
        perm.swap(K, p);
    }
    let inv = 1.0 / a[K][K];
    inv_diag[K] = inv;
    let mut l = [0.0; 6];
    for r in K + 1..6 {
        l[r] = a[K][r] * inv;
        a[K][r] = l[r];
    }
    for col in a.iter_mut().skip(K + 1) {
        let f = col[K];
        // l is zero on and above row K, so those rows are left as they are.
        for r in 0..6 {
            col[r] -= l[r] * f;
        }
    }
    true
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
        // Zero leading entries force row exchanges.
        let p = Matrix6::from_fn(|r, c| {
            if (r + 1) % 6 == c {
                2.0
            } else {
                0.1 * (r as f64 - c as f64)
            }
        });
        let lu = Lu6::new(&p).expect("regular");
        assert!((p * lu.solve(&b) - b).amax() < 1e-12);
        assert!((p.transpose() * lu.solve_transpose(&b) - b).amax() < 1e-12);
        let mut nan = j;
        nan[(2, 2)] = f64::NAN;
        assert!(
            Lu6::new(&nan).is_none() || Lu6::new(&nan).is_some_and(|l| l.solve(&b)[0].is_nan())
        );
    }
}
