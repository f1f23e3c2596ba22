//! ISO 230-4:2005 figures of one test's circular paths, per direction and both together:
//! circular deviation G (about the least-squares centre), radial deviation F max and min
//! (against the nominal circle), the bi-directional circular deviation G(b) and the circular
//! hysteresis H, with the least-squares centre and mean radius that ball-bar reports give
//! beside them.

use serde::Serialize;

use crate::evaluation::metrics::{TraceMetrics, circle_metrics};
use crate::measurement::plan::Direction;
use crate::measurement::traces::Trace;

/// One direction's figures, µm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IsoDirection {
    /// Direction of travel.
    pub direction: Direction,
    /// Samples in the path.
    pub samples: usize,
    /// Circular deviation G: the radial zone about the least-squares centre.
    pub g_um: f64,
    /// Radial deviation F: the largest deviation from the nominal circle.
    pub f_max_um: f64,
    /// Radial deviation F: the smallest (most inward) deviation from the nominal circle.
    pub f_min_um: f64,
    /// Least-squares centre relative to the nominal centre (x, y in the test plane).
    pub centre_um: [f64; 2],
    /// Mean radial deviation (the size error).
    pub mean_radial_um: f64,
}

/// A figure read from one direction's figures (a table row).
pub type IsoField<T> = fn(&IsoDirection) -> T;

/// One test's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IsoFigures {
    /// Nominal radius, mm.
    pub radius_mm: f64,
    /// Per direction, in the order given.
    pub directions: Vec<IsoDirection>,
    /// Bi-directional circular deviation G(b): the radial zone of both paths about their
    /// common least-squares centre (`None` without both directions).
    pub g_bidirectional_um: Option<f64>,
    /// Circular hysteresis H: the largest radial difference between the CCW and CW paths at
    /// the same angle (`None` without both directions).
    pub hysteresis_um: Option<f64>,
}

/// The figures of the paths `(direction, commanded angle in rad, deviation from the nominal
/// radius in µm)` of a circle of `radius_mm`. Paths with fewer than three samples are left out.
pub fn iso_230_4(paths: &[(Direction, &[f64], &[f64])], radius_mm: f64) -> IsoFigures {
    let traces: Vec<Trace> = paths
        .iter()
        .filter(|(_, theta, dev)| theta.len() == dev.len() && theta.len() >= 3)
        .map(|(direction, theta, dev)| Trace {
            test: String::new(),
            direction: *direction,
            holder: String::new(),
            tool_length_mm: 0.0,
            center_mm: [0.0; 3],
            orientation_deg: [0.0; 2],
            fixed_ball_mm: [0.0; 3],
            angles_deg: theta.iter().map(|t| t.to_degrees()).collect(),
            deviation_um: dev.to_vec(),
        })
        .collect();
    let directions = traces
        .iter()
        .filter_map(|t| {
            let m: TraceMetrics = circle_metrics(&[t], radius_mm)?;
            Some(IsoDirection {
                direction: t.direction,
                samples: t.deviation_um.len(),
                g_um: m.circularity_um,
                f_max_um: m.f_max_um,
                f_min_um: m.f_min_um,
                centre_um: m.center_offset_um,
                mean_radial_um: m.mean_radial_um,
            })
        })
        .collect();
    let ccw = traces.iter().find(|t| t.direction == Direction::Ccw);
    let cw = traces.iter().find(|t| t.direction == Direction::Cw);
    let (g_bidirectional_um, hysteresis_um) = match (ccw, cw) {
        (Some(a), Some(b)) => (
            circle_metrics(&[a, b], radius_mm).map(|m| m.circularity_um),
            hysteresis_um(a, b),
        ),
        _ => (None, None),
    };
    IsoFigures {
        radius_mm,
        directions,
        g_bidirectional_um,
        hysteresis_um,
    }
}

/// The largest |CCW − CW| deviation at the CCW path's angles, the CW path interpolated
/// linearly between its samples (angles taken round the circle).
fn hysteresis_um(ccw: &Trace, cw: &Trace) -> Option<f64> {
    let mut other: Vec<(f64, f64)> = cw
        .angles_deg
        .iter()
        .zip(&cw.deviation_um)
        .map(|(a, d)| (a.rem_euclid(360.0), *d))
        .collect();
    other.sort_by(|x, y| x.0.total_cmp(&y.0));
    other.dedup_by(|x, y| x.0 == y.0);
    let n = other.len();
    if n < 2 {
        return None;
    }
    let at = |angle: f64| -> f64 {
        let a = angle.rem_euclid(360.0);
        // The first sample above `a`, wrapping round past 360°.
        let k = other.partition_point(|p| p.0 <= a);
        let (lo, hi) = if k == 0 || k == n {
            let (l, h) = (other[n - 1], other[0]);
            (l, (h.0 + 360.0, h.1))
        } else {
            (other[k - 1], other[k])
        };
        let a = if a < lo.0 { a + 360.0 } else { a };
        let span = hi.0 - lo.0;
        if span <= 0.0 {
            lo.1
        } else {
            lo.1 + (hi.1 - lo.1) * (a - lo.0) / span
        }
    };
    Some(
        ccw.angles_deg
            .iter()
            .zip(&ccw.deviation_um)
            .map(|(a, d)| (d - at(*a)).abs())
            .fold(0.0, f64::max),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(samples: usize, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let theta: Vec<f64> = (0..samples)
            .map(|k| k as f64 * std::f64::consts::TAU / samples as f64)
            .collect();
        let dev = theta.iter().map(|t| f(*t)).collect();
        (theta, dev)
    }

    #[test]
    fn an_oval_path_gives_its_zone_and_a_shifted_one_its_hysteresis() {
        // An oval of ±3 µm (second harmonic) on a 150 mm circle; CW runs the same oval 2 µm
        // further out, reversed in angle.
        let (t1, d1) = path(720, |t| 3.0 * (2.0 * t).cos());
        let (mut t2, mut d2) = path(720, |t| 2.0 + 3.0 * (2.0 * t).cos());
        t2.reverse();
        d2.reverse();
        let iso = iso_230_4(
            &[(Direction::Ccw, &t1, &d1), (Direction::Cw, &t2, &d2)],
            150.0,
        );
        let ccw = &iso.directions[0];
        assert!((ccw.g_um - 6.0).abs() < 0.01, "G {}", ccw.g_um);
        assert!((ccw.f_max_um - 3.0).abs() < 1e-9 && (ccw.f_min_um + 3.0).abs() < 1e-9);
        assert!(ccw.centre_um[0].abs() < 1e-6 && ccw.mean_radial_um.abs() < 1e-9);
        let cw = &iso.directions[1];
        assert!((cw.mean_radial_um - 2.0).abs() < 1e-9);
        // Both together: the zone reaches from −3 to +5 µm about the common centre.
        let gb = iso.g_bidirectional_um.unwrap_or(f64::NAN);
        assert!((gb - 8.0).abs() < 0.01, "G(b) {gb}");
        let h = iso.hysteresis_um.unwrap_or(f64::NAN);
        assert!((h - 2.0).abs() < 1e-6, "H {h}");
    }

    #[test]
    fn hysteresis_interpolates_between_the_other_paths_samples() {
        // CW sampled at other angles than CCW: a linear ramp in angle would interpolate
        // exactly; a first harmonic of 1 µm within a small chord error.
        let (t1, d1) = path(360, |t| t.cos());
        let (t2, d2) = path(97, |t| t.cos());
        let iso = iso_230_4(
            &[(Direction::Ccw, &t1, &d1), (Direction::Cw, &t2, &d2)],
            100.0,
        );
        let h = iso.hysteresis_um.unwrap_or(f64::NAN);
        assert!(h < 1e-3, "H {h}");
    }

    #[test]
    fn one_direction_has_no_bidirectional_figures() {
        let (t, d) = path(100, |t| t.sin());
        let iso = iso_230_4(&[(Direction::Ccw, &t, &d)], 100.0);
        assert_eq!(iso.directions.len(), 1);
        assert!(iso.g_bidirectional_um.is_none() && iso.hysteresis_um.is_none());
    }
}
