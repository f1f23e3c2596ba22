//! A 6×6 LU factorisation with partial pivoting that solves with the matrix and with its
//! transpose: forward kinematics needs `J⁻¹·r`, the sensitivity `J⁻ᵀ·n`, from one factorisation.
//! [`Inverse6`] keeps the explicit inverse instead, for a factorisation that serves many solves
//! (an identification pass reuses the previous pass's): a product with it has no chain of
//! dependent steps, where each triangular solve of an LU is one long chain.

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
    /// A placeholder to factorise into ([`Self::factor_in_place`]).
    pub const UNSET: Self = Self {
        lu: [[0.0; 6]; 6],
        inv_diag: [0.0; 6],
        perm: [0; 6],
    };

    /// Factorises `j`; `None` when a pivot vanishes (singular) or is not finite.
    #[inline]
    pub fn new(j: &Matrix6<f64>) -> Option<Self> {
        let mut f = Self::UNSET;
        f.factor_in_place(|a| *a = j.data.0).then_some(f)
    }

    /// Factorises, in this one's place, the matrix `fill` writes by column (`a[c][r]`, as
    /// nalgebra stores it): a solve a sample refactorises, and a factorisation moved by value
    /// is a few hundred bytes copied each time. `false` when singular; this one is then no
    /// factorisation of anything and must be dropped.
    #[inline(always)]
    pub fn factor_in_place(&mut self, fill: impl FnOnce(&mut [[f64; 6]; 6])) -> bool {
        // By column is the layout the elimination wants: its inner loops run down whole
        // columns of fixed length and vectorise.
        fill(&mut self.lu);
        let a = &mut self.lu;
        let perm = &mut self.perm;
        let inv_diag = &mut self.inv_diag;
        *perm = [0, 1, 2, 3, 4, 5];
        // The size of J for the singularity test: column sums of |J| in six independent lanes
        // (a max with NaN semantics or one running sum would serialise the loop).
        let mut lanes = [0.0f64; 6];
        for col in a.iter() {
            for r in 0..6 {
                lanes[r] += col[r].abs();
            }
        }
        let tiny = 1e-13 * (lanes[0] + lanes[1] + lanes[2] + lanes[3] + lanes[4] + lanes[5]);
        // One call per column with the column as a constant, so every loop has fixed bounds
        // and unrolls.
        eliminate::<0>(a, perm, inv_diag, tiny)
            && eliminate::<1>(a, perm, inv_diag, tiny)
            && eliminate::<2>(a, perm, inv_diag, tiny)
            && eliminate::<3>(a, perm, inv_diag, tiny)
            && eliminate::<4>(a, perm, inv_diag, tiny)
            && eliminate::<5>(a, perm, inv_diag, tiny)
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

/// `J⁻¹` of a regular 6×6 `J`, by row (`rows[r][c]`), made from its [`Lu6`].
#[derive(Clone, Copy, Debug)]
pub struct Inverse6 {
    rows: [[f64; 6]; 6],
}

impl Inverse6 {
    /// A placeholder to invert into ([`Self::invert_in_place`]).
    pub const UNSET: Self = Self {
        rows: [[0.0; 6]; 6],
    };

    /// The inverse of `j`; `None` when it is singular or the inverse is not finite.
    #[inline]
    pub fn new(j: &Matrix6<f64>) -> Option<Self> {
        let mut f = Self::UNSET;
        f.invert_in_place(|a| *a = j.data.0).then_some(f)
    }

    /// Inverts, in this one's place, the matrix `fill` writes by column (see
    /// [`Lu6::factor_in_place`]). `false` when it is singular (this one is then left as it
    /// was) or the inverse is not finite (this one then holds it, and every product with it
    /// is not finite either).
    #[inline(always)]
    pub fn invert_in_place(&mut self, fill: impl FnOnce(&mut [[f64; 6]; 6])) -> bool {
        let mut lu = Lu6::UNSET;
        if !lu.factor_in_place(fill) {
            return false;
        }
        let a = &lu.lu;
        // J⁻¹ = U⁻¹·L⁻¹·P, row by row: each step updates a whole row of six, so the six
        // right-hand sides run side by side. Row r of P is the unit row perm[r].
        let rows = &mut self.rows;
        *rows = [[0.0; 6]; 6];
        for (r, row) in rows.iter_mut().enumerate() {
            row[lu.perm[r]] = 1.0;
        }
        for r in 1..6 {
            for c in 0..r {
                let l = a[c][r];
                let above = rows[c];
                for k in 0..6 {
                    rows[r][k] -= l * above[k];
                }
            }
        }
        let mut finite = true;
        for r in (0..6).rev() {
            for c in r + 1..6 {
                let u = a[c][r];
                let below = rows[c];
                for k in 0..6 {
                    rows[r][k] -= u * below[k];
                }
            }
            for k in 0..6 {
                rows[r][k] *= lu.inv_diag[r];
                finite &= rows[r][k].is_finite();
            }
        }
        finite
    }

    /// `J⁻¹·b`.
    #[inline]
    pub fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        Vector6::from(self.rows.map(|row| {
            (row[0] * b[0] + row[1] * b[1])
                + (row[2] * b[2] + row[3] * b[3])
                + (row[4] * b[4] + row[5] * b[5])
        }))
    }

    /// `J⁻ᵀ·b`.
    #[inline]
    pub fn solve_transpose(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let mut x = [0.0; 6];
        for (row, &f) in self.rows.iter().zip(b.iter()) {
            for k in 0..6 {
                x[k] += row[k] * f;
            }
        }
        Vector6::from(x)
    }
}

/// What forward kinematics asks of a factorised Jacobian: [`Lu6`] for one solve that keeps
/// nothing, [`Inverse6`] for one whose factorisation serves later solves too.
pub trait Factorisation: Copy {
    /// A placeholder to factorise into.
    const UNSET: Self;
    /// Factorises in place the matrix `fill` writes by column; `false` when singular (see
    /// [`Lu6::factor_in_place`], [`Inverse6::invert_in_place`]).
    fn factor_in_place(&mut self, fill: impl FnOnce(&mut [[f64; 6]; 6])) -> bool;
    /// `J⁻¹·b`.
    fn solve(&self, b: &Vector6<f64>) -> Vector6<f64>;
    /// `J⁻ᵀ·b`.
    fn solve_transpose(&self, b: &Vector6<f64>) -> Vector6<f64>;
}

impl Factorisation for Lu6 {
    const UNSET: Self = Lu6::UNSET;
    #[inline(always)]
    fn factor_in_place(&mut self, fill: impl FnOnce(&mut [[f64; 6]; 6])) -> bool {
        Lu6::factor_in_place(self, fill)
    }
    #[inline(always)]
    fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        Lu6::solve(self, b)
    }
    #[inline(always)]
    fn solve_transpose(&self, b: &Vector6<f64>) -> Vector6<f64> {
        Lu6::solve_transpose(self, b)
    }
}

impl Factorisation for Inverse6 {
    const UNSET: Self = Inverse6::UNSET;
    #[inline(always)]
    fn factor_in_place(&mut self, fill: impl FnOnce(&mut [[f64; 6]; 6])) -> bool {
        self.invert_in_place(fill)
    }
    #[inline(always)]
    fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        Inverse6::solve(self, b)
    }
    #[inline(always)]
    fn solve_transpose(&self, b: &Vector6<f64>) -> Vector6<f64> {
        Inverse6::solve_transpose(self, b)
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
        let inv = Inverse6::new(&j).expect("regular");
        assert!((j * inv.solve(&b) - b).amax() < 1e-10);
        assert!((j.transpose() * inv.solve_transpose(&b) - b).amax() < 1e-10);
        assert!(Inverse6::new(&Matrix6::zeros()).is_none());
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
        let inv = Inverse6::new(&p).expect("regular");
        assert!((p * inv.solve(&b) - b).amax() < 1e-12);
        assert!((p.transpose() * inv.solve_transpose(&b) - b).amax() < 1e-12);
        assert!((p.transpose() * lu.solve_transpose(&b) - b).amax() < 1e-12);
        // In place: a singular matrix leaves an inverse there as it was.
        let mut kept = inv;
        assert!(!kept.invert_in_place(|a| *a = [[0.0; 6]; 6]));
        assert_eq!(kept.solve(&b), inv.solve(&b));
        let mut lu_again = Lu6::UNSET;
        assert!(lu_again.factor_in_place(|a| *a = p.data.0));
        assert_eq!(lu_again.solve(&b), lu.solve(&b));
        let mut nan = j;
        nan[(2, 2)] = f64::NAN;
        assert!(
            Lu6::new(&nan).is_none() || Lu6::new(&nan).is_some_and(|l| l.solve(&b)[0].is_nan())
        );
    }
}
