//! Frame times of the window: the last few seconds of intervals between frames, for the
//! status line and the figure the app logs when it takes its screenshot.

use std::collections::VecDeque;
// The browser has no `std::time::Instant`; `web_time` is it on the desktop.
use web_time::Instant;

/// How many intervals are kept.
const KEPT: usize = 240;
/// A longer gap is the window waiting for input, not a frame's work.
const IDLE_MS: f32 = 1000.0;

/// Intervals between the starts of consecutive frames.
#[derive(Debug)]
pub struct FrameTimes {
    last: Option<Instant>,
    intervals_ms: VecDeque<f32>,
}

impl Default for FrameTimes {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameTimes {
    /// No frames yet.
    pub fn new() -> Self {
        Self {
            last: None,
            intervals_ms: VecDeque::with_capacity(KEPT),
        }
    }

    /// A frame starts at `now`.
    pub fn tick(&mut self, now: Instant) {
        if let Some(last) = self.last {
            let ms = (now - last).as_secs_f32() * 1e3;
            if ms < IDLE_MS {
                self.push(ms);
            }
        }
        self.last = Some(now);
    }

    /// Records one interval, ms.
    pub fn push(&mut self, ms: f32) {
        if self.intervals_ms.len() == KEPT {
            self.intervals_ms.pop_front();
        }
        self.intervals_ms.push_back(ms);
    }

    /// Intervals kept.
    pub fn len(&self) -> usize {
        self.intervals_ms.len()
    }

    /// Forgets the intervals (after a pause that is not a frame's work, e.g. start-up).
    pub fn clear(&mut self) {
        self.intervals_ms.clear();
    }

    /// The `q` quantile (0 = fastest, 0.5 = median, 1 = slowest) of the kept intervals, ms.
    pub fn quantile(&self, q: f32) -> Option<f32> {
        if self.intervals_ms.is_empty() {
            return None;
        }
        let mut v: Vec<f32> = self.intervals_ms.iter().copied().collect();
        v.sort_by(f32::total_cmp);
        let i = ((v.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize;
        v.get(i).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_known_intervals() {
        let mut f = FrameTimes::new();
        assert_eq!(f.quantile(0.5), None);
        for ms in [30.0, 10.0, 20.0, 50.0, 40.0] {
            f.push(ms);
        }
        assert_eq!(f.quantile(0.5), Some(30.0));
        assert_eq!(f.quantile(0.0), Some(10.0));
        assert_eq!(f.quantile(1.0), Some(50.0));
        assert_eq!(f.quantile(0.75), Some(40.0));
    }

    #[test]
    fn keeps_only_the_latest() {
        let mut f = FrameTimes::new();
        for _ in 0..KEPT {
            f.push(100.0);
        }
        for _ in 0..KEPT {
            f.push(5.0);
        }
        assert_eq!(f.len(), KEPT);
        assert_eq!(f.quantile(1.0), Some(5.0));
    }

    #[test]
    fn ticks_measure_the_gap_between_frames() {
        let mut f = FrameTimes::new();
        let t0 = Instant::now();
        f.tick(t0);
        f.tick(t0 + std::time::Duration::from_millis(25));
        assert_eq!(f.len(), 1);
        let ms = f.quantile(0.5).unwrap_or_default();
        assert!((ms - 25.0).abs() < 0.01, "{ms}");
        // Waiting for input is not a frame.
        f.tick(t0 + std::time::Duration::from_secs(5));
        assert_eq!(f.len(), 1);
    }
}
