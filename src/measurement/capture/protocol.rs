//! The timeline of one capture, as the part program runs it and the ball bar records it: the
//! start pose at `R + f` (f, the feed-in length) with a dwell, a radial feed-in of `f` onto the
//! circle, a dwell, each direction's full circle from angle 0 with a dwell after it, and the
//! feed-out back to `R + f` with a dwell. Every feed move follows the same symmetric profile:
//! it accelerates at `a` to the actual feed `v`, cruises, and decelerates at `a`, so a move of
//! length L lasts `L/v + v/a` (or `2·√(L/a)` if it never reaches `v`), and during the cruise the
//! tool lags the ideal position by `v²/2a`. The program, the capture simulator and the importer
//! all use this one description.

use serde::{Deserialize, Serialize};

pub use crate::measurement::capture::motion_law::MotionLaw;

/// How the capture is run, from the plan's `[capture]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CaptureSpec {
    /// Length of the radial feed-in (and feed-out), mm: the bar reads `+1000·f` µm at the start.
    pub feed_in_mm: f64,
    /// Dwell at the start, between the moves and at the end, s.
    pub dwell_s: f64,
    /// The machine's path acceleration on feed moves, mm/s².
    pub acceleration_mm_s2: f64,
    /// Arc dropped at each end of each circle, degrees: there the machine accelerates and
    /// settles, and the time-to-angle map holds only at the cruise feed.
    pub trim_deg: f64,
}

impl Default for CaptureSpec {
    fn default() -> Self {
        Self {
            feed_in_mm: 1.0,
            dwell_s: 1.0,
            acceleration_mm_s2: 2000.0,
            trim_deg: 2.0,
        }
    }
}

/// Duration of a feed move of `length_mm` at `v_mm_s` on the trapezoid of acceleration
/// `a_mm_s2`, s (see [`MotionLaw::duration_s`]).
pub fn move_duration_s(length_mm: f64, v_mm_s: f64, a_mm_s2: f64) -> f64 {
    MotionLaw::trapezoid(a_mm_s2).duration_s(length_mm, v_mm_s)
}

/// Distance travelled `t_s` after the start of that move, mm (clamped to the move).
pub fn move_position_mm(t_s: f64, length_mm: f64, v_mm_s: f64, a_mm_s2: f64) -> f64 {
    MotionLaw::trapezoid(a_mm_s2).position_mm(t_s, length_mm, v_mm_s)
}

/// The phases of one capture, times from the start of the feed-in, s.
#[derive(Clone, Debug, PartialEq)]
pub struct Timeline {
    /// The actual feed, mm/s.
    pub v_mm_s: f64,
    /// The motion law of every feed move.
    pub law: MotionLaw,
    /// Feed-in length, mm.
    pub feed_in_mm: f64,
    /// Circle length, mm.
    pub arc_mm: f64,
    /// Dwell, s.
    pub dwell_s: f64,
    /// Number of circles (directions).
    pub circles: usize,
}

impl Timeline {
    /// The timeline of `circles` circles of radius `radius_mm` at the actual feed `v_mm_s`,
    /// on the plan's law (the trapezoid of its acceleration).
    pub fn new(spec: &CaptureSpec, radius_mm: f64, v_mm_s: f64, circles: usize) -> Self {
        Self::with_law(
            spec,
            MotionLaw::trapezoid(spec.acceleration_mm_s2),
            radius_mm,
            v_mm_s,
            circles,
        )
    }

    /// [`Self::new`] on the motion law `law`.
    pub fn with_law(
        spec: &CaptureSpec,
        law: MotionLaw,
        radius_mm: f64,
        v_mm_s: f64,
        circles: usize,
    ) -> Self {
        Self {
            v_mm_s,
            law,
            feed_in_mm: spec.feed_in_mm,
            arc_mm: std::f64::consts::TAU * radius_mm,
            dwell_s: spec.dwell_s,
            circles,
        }
    }

    /// Duration of the feed-in (and of the feed-out), s.
    pub fn feed_s(&self) -> f64 {
        self.law.duration_s(self.feed_in_mm, self.v_mm_s)
    }

    /// Duration of one circle, s.
    pub fn circle_s(&self) -> f64 {
        self.law.duration_s(self.arc_mm, self.v_mm_s)
    }

    /// When circle `k` starts, s after the start of the feed-in.
    pub fn circle_start_s(&self, k: usize) -> f64 {
        self.feed_s() + self.dwell_s + k as f64 * (self.circle_s() + self.dwell_s)
    }

    /// When the feed-out starts, s after the start of the feed-in.
    pub fn feed_out_start_s(&self) -> f64 {
        self.circle_start_s(self.circles)
    }

    /// Time from the feed-in's midpoint to the feed-out's: what the importer measures.
    pub fn span_s(&self) -> f64 {
        self.feed_out_start_s()
    }

    /// The actual feed (mm/s) whose timeline has `span_s` between the feed-in's and the
    /// feed-out's midpoints, solved from the nominal feed `v0_mm_s`: the estimate of a feed
    /// that is off by a per cent or so. `None` when no feed fits.
    pub fn feed_from_span(
        spec: &CaptureSpec,
        law: MotionLaw,
        radius_mm: f64,
        circles: usize,
        span_s: f64,
        v0_mm_s: f64,
    ) -> Option<f64> {
        let f = |v: f64| Timeline::with_law(spec, law, radius_mm, v, circles).span_s() - span_s;
        // The span falls as the feed rises near any sensible feed: Newton on a numerical
        // slope, from the nominal feed.
        let mut v = v0_mm_s;
        for _ in 0..60 {
            let h = v * 1e-6;
            let slope = (f(v + h) - f(v - h)) / (2.0 * h);
            if !slope.is_finite() || slope >= 0.0 {
                return None;
            }
            let step = f(v) / slope;
            v -= step;
            if !(v.is_finite() && v > 0.0) {
                return None;
            }
            if step.abs() < v * 1e-15 {
                break;
            }
        }
        (f(v).abs() < 1e-9).then_some(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_move_starts_at_rest_ends_at_rest_and_lags_by_half_the_ramp() {
        let (l, v, a) = (100.0, 20.0, 500.0);
        let d = move_duration_s(l, v, a);
        assert!((d - (l / v + v / a)).abs() < 1e-12);
        assert_eq!(move_position_mm(0.0, l, v, a), 0.0);
        assert!((move_position_mm(d, l, v, a) - l).abs() < 1e-12);
        // In the cruise the tool is v²/2a behind the ideal v·t.
        let t = 2.0;
        assert!((move_position_mm(t, l, v, a) - (v * t - v * v / (2.0 * a))).abs() < 1e-9);
        // Symmetric: halfway in time is halfway in distance.
        assert!((move_position_mm(d / 2.0, l, v, a) - l / 2.0).abs() < 1e-9);
        // Continuous through the ramps.
        for k in 0..=1000 {
            let t = d * f64::from(k) / 1000.0;
            let (a0, a1) = (
                move_position_mm(t, l, v, a),
                move_position_mm(t + 1e-7, l, v, a),
            );
            assert!(a1 >= a0 && a1 - a0 <= v * 1e-7 + 1e-12);
        }
        // A short move never reaches the feed.
        let short = move_duration_s(0.1, v, a);
        assert!((short - 2.0 * (0.1f64 / a).sqrt()).abs() < 1e-12);
        assert!((move_position_mm(short / 2.0, 0.1, v, a) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn the_feed_is_recovered_from_the_span() {
        let spec = CaptureSpec::default();
        let v0 = 1000.0 / 60.0;
        for off in [-0.01, -0.003, 0.0, 0.007, 0.01] {
            let v = v0 * (1.0 + off);
            let span = Timeline::new(&spec, 150.0, v, 2).span_s();
            let law = MotionLaw::trapezoid(spec.acceleration_mm_s2);
            let est = Timeline::feed_from_span(&spec, law, 150.0, 2, span, v0).expect("feed");
            assert!((est - v).abs() < v * 1e-12, "{off}: {est} vs {v}");
        }
    }
}
