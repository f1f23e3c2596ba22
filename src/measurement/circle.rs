//! Least-squares circle (eq. 6 of the paper; the "LSC" centre of ISO 230-4): minimises
//! `Σ (|x_i − c| − r)²` by Gauss–Newton from the algebraic (Kåsa) fit.

use nalgebra::{Matrix3, Vector3};

/// A fitted circle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre, same units as the points.
    pub center: [f64; 2],
    /// Radius.
    pub radius: f64,
}

/// Fits a circle to at least three non-collinear points; `None` otherwise.
pub fn fit_circle(points: &[[f64; 2]]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    // Work about the centroid so the algebraic fit stays well conditioned.
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    // Kåsa: x² + y² = 2ax + 2by + c, linear in (a, b, c).
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for p in points {
        let (x, y) = (p[0] - mx, p[1] - my);
        let row = Vector3::new(2.0 * x, 2.0 * y, 1.0);
        ata += row * row.transpose();
        atb += row * (x * x + y * y);
    }
    let sol = ata.lu().solve(&atb)?;
    let (mut a, mut b) = (sol[0], sol[1]);
    let mut r = (sol[2] + a * a + b * b).max(0.0).sqrt();
    // Geometric refinement.
    for _ in 0..50 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for p in points {
            let (dx, dy) = (p[0] - mx - a, p[1] - my - b);
            // Plain square root: millimetre coordinates are far from over- or underflow.
            let d = (dx * dx + dy * dy).sqrt();
            if d == 0.0 {
                continue;
            }
            let res = d - r;
            let j = Vector3::new(-dx / d, -dy / d, -1.0);
            jtj += j * j.transpose();
            jtr += j * res;
        }
        let step = jtj.lu().solve(&(-jtr))?;
        a += step[0];
        b += step[1];
        r += step[2];
        if step.amax() <= 1e-15 * r.max(1.0) {
            break;
        }
    }
    if !(a.is_finite() && b.is_finite() && r.is_finite()) {
        return None;
    }
    Some(Circle {
        center: [a + mx, b + my],
        radius: r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_shifted_circle() {
        let pts: Vec<[f64; 2]> = (0..90)
            .map(|k| {
                let t = k as f64 * 4.0f64.to_radians();
                let r = 150.0 + 0.003 * (3.0 * t).cos();
                [0.012 + r * t.cos(), -0.034 + r * t.sin()]
            })
            .collect();
        let c = fit_circle(&pts).expect("fit");
        assert!((c.center[0] - 0.012).abs() < 1e-9, "{c:?}");
        assert!((c.center[1] + 0.034).abs() < 1e-9, "{c:?}");
        assert!((c.radius - 150.0).abs() < 1e-9);
        assert!(fit_circle(&[[0.0, 0.0], [1.0, 1.0]]).is_none());
    }
}
