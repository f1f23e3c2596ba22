//! The machine's motion law on a feed move: a symmetric, jerk-limited profile (the trapezoid
//! where the jerk is unlimited) from rest to the feed, a cruise, and the mirror image down to
//! rest. What matters to the time-to-angle map is the ramp time `T`: a move of length `L`
//! lasts `L/v + T` and cruises `v·T/2` behind the ideal `v·t`, whatever the ramp's shape. The
//! importer estimates the law of each capture from its radial feed-in and feed-out, which the
//! bar records position by position ([`fit_law`]).

use serde::Serialize;

/// A symmetric jerk-limited motion law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MotionLaw {
    /// Largest path acceleration, mm/s².
    pub acceleration_mm_s2: f64,
    /// Path jerk, mm/s³ (infinite: a trapezoid, the acceleration switched on at once).
    pub jerk_mm_s3: f64,
}

impl MotionLaw {
    /// The trapezoid of acceleration `a`.
    pub fn trapezoid(acceleration_mm_s2: f64) -> Self {
        Self {
            acceleration_mm_s2,
            jerk_mm_s3: f64::INFINITY,
        }
    }

    /// The time the jerk takes to bring the acceleration up, s (0 for a trapezoid).
    fn jerk_s(&self) -> f64 {
        if self.jerk_mm_s3.is_finite() {
            self.acceleration_mm_s2 / self.jerk_mm_s3
        } else {
            0.0
        }
    }

    /// Duration of the ramp from rest to `v_mm_s`, s.
    pub fn ramp_s(&self, v_mm_s: f64) -> f64 {
        let (a, tj) = (self.acceleration_mm_s2, self.jerk_s());
        if v_mm_s >= a * tj {
            v_mm_s / a + tj
        } else {
            // The acceleration never reaches its limit: jerk up, then down.
            2.0 * (v_mm_s / self.jerk_mm_s3).sqrt()
        }
    }

    /// The peak speed of a move of `length_mm` at the feed `v_mm_s`: the feed, or less for a
    /// move too short to reach it (its ramps then meet).
    fn peak(&self, length_mm: f64, v_mm_s: f64) -> f64 {
        if length_mm >= v_mm_s * self.ramp_s(v_mm_s) {
            return v_mm_s;
        }
        // `p·T(p)` grows with p: bisection.
        let (mut lo, mut hi) = (0.0, v_mm_s);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid * self.ramp_s(mid) < length_mm {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Duration of a move of `length_mm` at `v_mm_s`, s.
    pub fn duration_s(&self, length_mm: f64, v_mm_s: f64) -> f64 {
        let p = self.peak(length_mm, v_mm_s);
        if p <= 0.0 {
            return 0.0;
        }
        length_mm / p + self.ramp_s(p)
    }

    /// Distance covered `t_s` into a ramp from rest to `p_mm_s` (`0 ≤ t ≤ T`), mm.
    fn ramp_position_mm(&self, t_s: f64, p_mm_s: f64) -> f64 {
        let ramp = self.ramp_s(p_mm_s);
        let (a, j) = (self.acceleration_mm_s2, self.jerk_mm_s3);
        // The jerk phase: the shorter of the law's and half the ramp (no constant part).
        let tj = self.jerk_s().min(0.5 * ramp);
        let peak_a = if j.is_finite() { j * tj } else { a };
        let rising = |t: f64| {
            if t <= tj {
                if j.is_finite() {
                    j * t * t * t / 6.0
                } else {
                    0.0
                }
            } else {
                let (s1, v1) = if j.is_finite() {
                    (j * tj * tj * tj / 6.0, j * tj * tj / 2.0)
                } else {
                    (0.0, 0.0)
                };
                let u = t - tj;
                s1 + v1 * u + peak_a * u * u / 2.0
            }
        };
        if t_s <= 0.5 * ramp {
            rising(t_s)
        } else {
            // The speed is antisymmetric about the ramp's middle: s(t) = pT/2 − p·u + s(u).
            let u = ramp - t_s;
            p_mm_s * ramp / 2.0 - p_mm_s * u + rising(u)
        }
    }

    /// Distance travelled `t_s` after the start of a move of `length_mm` at `v_mm_s`, mm
    /// (clamped to the move).
    pub fn position_mm(&self, t_s: f64, length_mm: f64, v_mm_s: f64) -> f64 {
        let total = self.duration_s(length_mm, v_mm_s);
        if t_s <= 0.0 {
            return 0.0;
        }
        if t_s >= total {
            return length_mm;
        }
        let p = self.peak(length_mm, v_mm_s);
        let ramp = self.ramp_s(p);
        if t_s < ramp {
            self.ramp_position_mm(t_s, p)
        } else if t_s <= total - ramp {
            p * ramp / 2.0 + p * (t_s - ramp)
        } else {
            length_mm - self.ramp_position_mm(total - t_s, p)
        }
    }
}

/// The reading's scatter the fit expects, mm (a ball bar's noise and resolution).
const READING_MM: f64 = 5e-4;
/// The timestamps' scatter the fit expects, s.
const JITTER_S: f64 = 5e-5;

/// What [`fit_law`] found in one capture.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LawFit {
    /// The law.
    pub law: MotionLaw,
    /// Its ramp time at the feed, ms.
    pub ramp_ms: f64,
    /// RMS of the reading less the fitted profile over the feed moves, µm.
    pub rms_um: f64,
    /// When each move was halfway, by the fit (all its samples, not one crossing), s.
    pub mids_s: Vec<f64>,
    /// The evidence for a limited jerk (see [`JERK_EVIDENCE`]).
    pub jerk_evidence: f64,
    /// The best trapezoid.
    pub trapezoid: Option<MotionLaw>,
    /// The best jerk-limited law.
    pub limited: Option<MotionLaw>,
}

/// One feed move as the bar read it: each sample's time (s) and the distance the machine had
/// travelled along the move then (mm, from the reading), the move's length, and a time near
/// its start.
pub struct MoveProfile {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Distance along the move, mm.
    pub travelled_mm: Vec<f64>,
    /// Length of the move, mm.
    pub length_mm: f64,
    /// A start time to begin from, s.
    pub start_guess_s: f64,
    /// When it was halfway, s.
    pub mid_s: f64,
}

/// How much better (in χ², `N·Δ(RMS²)/RMS²`) the jerk-limited law must explain the moves than
/// the trapezoid to be taken: with the bar's noise a free jerk would otherwise wander where
/// the samples cannot see it, and move the ramp time with it.
pub const JERK_EVIDENCE: f64 = 10.0;
/// The RMS below which a fit is exact, µm.
const FIT_FLOOR_UM: f64 = 0.01;

/// The law that best explains `moves` at the feed `v_mm_s`: the trapezoid, or the
/// jerk-limited law where the evidence for it passes [`JERK_EVIDENCE`]. Both are kept, with
/// the evidence, so that captures of one machine can be judged together. `None` when no fit
/// converges.
pub fn fit_law(moves: &[MoveProfile], v_mm_s: f64, guess: MotionLaw) -> Option<LawFit> {
    let trapezoid = fit(
        moves,
        v_mm_s,
        MotionLaw::trapezoid(guess.acceleration_mm_s2),
        false,
    );
    // A jerk's effect grows with its time squared: from no jerk the fit cannot start moving,
    // so it starts from a few jerk times about the ramp's and keeps the best.
    let a = guess.acceleration_mm_s2;
    let limited = [0.25, 0.5, 1.0, 2.0]
        .into_iter()
        .filter_map(|k| {
            let tj = k * v_mm_s / a;
            let start = MotionLaw {
                acceleration_mm_s2: a,
                jerk_mm_s3: a / tj,
            };
            fit(moves, v_mm_s, start, true)
        })
        .min_by(|x, y| x.rms_um.total_cmp(&y.rms_um));
    let samples: usize = moves.iter().map(|m| m.time_s.len()).sum();
    let evidence = match (&trapezoid, &limited) {
        (Some(t), Some(l)) => {
            let (t2, l2) = (t.rms_um * t.rms_um, l.rms_um * l.rms_um);
            // Against at least the scatter a perfect fit leaves (rounding: 0.01 µm).
            (samples as f64 * (t2 - l2) / l2.max(FIT_FLOOR_UM * FIT_FLOOR_UM)).max(0.0)
        }
        _ => 0.0,
    };
    let chosen = match (&trapezoid, &limited) {
        (Some(_), Some(l)) if evidence > JERK_EVIDENCE => Some(l.clone()),
        (Some(t), _) => Some(t.clone()),
        (None, l) => l.clone(),
    };
    chosen.map(|mut c| {
        c.jerk_evidence = evidence;
        c.trapezoid = trapezoid.as_ref().map(|t| t.law);
        c.limited = limited.as_ref().map(|l| l.law);
        c
    })
}

/// The law (and each move's start) that best explains `moves` at the feed `v_mm_s`, from
/// `guess`: Gauss–Newton on the acceleration, the jerk time `a/j` (kept at or above 0; held at
/// 0, a trapezoid, without `jerk`) and the starts. `None` when it does not converge.
fn fit(moves: &[MoveProfile], v_mm_s: f64, guess: MotionLaw, jerk: bool) -> Option<LawFit> {
    fit_with(
        moves,
        v_mm_s,
        guess,
        if jerk { Free::Jerk } else { Free::Acceleration },
    )
}

/// The moves' starts (and so their midpoints) on the law `law`, which is kept: what a capture
/// is timed by once the captures' law is known.
pub fn fit_starts(moves: &[MoveProfile], v_mm_s: f64, law: MotionLaw) -> Option<LawFit> {
    fit_with(moves, v_mm_s, law, Free::Starts)
}

/// What a fit frees besides the moves' starts.
#[derive(Clone, Copy, PartialEq)]
enum Free {
    /// Nothing: the law is given.
    Starts,
    /// The acceleration of a trapezoid.
    Acceleration,
    /// The acceleration and the jerk.
    Jerk,
}

fn fit_with(moves: &[MoveProfile], v_mm_s: f64, guess: MotionLaw, free: Free) -> Option<LawFit> {
    let jerk = free == Free::Jerk;
    let fixed = |p: usize| (p == 1 && !jerk) || (p == 0 && free == Free::Starts);
    let n = 2 + moves.len();
    // x = [a, a/j, start…].
    let mut x: Vec<f64> = vec![guess.acceleration_mm_s2, {
        let l = guess;
        if l.jerk_mm_s3.is_finite() {
            l.acceleration_mm_s2 / l.jerk_mm_s3
        } else {
            0.0
        }
    }];
    if free == Free::Acceleration {
        x[1] = 0.0;
    }
    x.extend(moves.iter().map(|m| m.start_guess_s));
    let law_of = |x: &[f64]| MotionLaw {
        acceleration_mm_s2: x[0],
        jerk_mm_s3: if x[1] > 0.0 {
            x[0] / x[1]
        } else {
            f64::INFINITY
        },
    };
    let raw = |x: &[f64]| -> Vec<f64> {
        let law = law_of(x);
        let mut r = Vec::new();
        for (m, start) in moves.iter().zip(&x[2..]) {
            for (t, s) in m.time_s.iter().zip(&m.travelled_mm) {
                r.push(s - law.position_mm(t - start, m.length_mm, v_mm_s));
            }
        }
        r
    };
    // Each sample weighed by what it can tell: a timestamp's jitter moves a sample along the
    // move by the speed times the jitter, so the slow ends of the ramps, where the law shows,
    // count more than the cruise (weights from the guess, and 1 where the machine stands).
    let weights: Vec<f64> = {
        let law = law_of(&x);
        let dt = 1e-5;
        moves
            .iter()
            .zip(&x[2..])
            .flat_map(|(m, start)| {
                m.time_s.iter().map(move |t| {
                    let speed = (law.position_mm(t - start + dt, m.length_mm, v_mm_s)
                        - law.position_mm(t - start - dt, m.length_mm, v_mm_s))
                        / (2.0 * dt);
                    let jitter_mm = speed * JITTER_S;
                    READING_MM / (READING_MM * READING_MM + jitter_mm * jitter_mm).sqrt()
                })
            })
            .collect()
    };
    let residuals =
        |x: &[f64]| -> Vec<f64> { raw(x).iter().zip(&weights).map(|(r, w)| r * w).collect() };
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut r = residuals(&x);
    let mut damping = 1e-3;
    for _ in 0..100 {
        // Numerical Jacobian: each parameter on its own scale.
        let scales = [x[0] * 1e-6, 1e-7];
        let mut jac: Vec<Vec<f64>> = Vec::with_capacity(n);
        for p in 0..n {
            if fixed(p) {
                jac.push(vec![0.0; r.len()]);
                continue;
            }
            let h = if p < 2 { scales[p].max(1e-9) } else { 1e-7 };
            let mut xp = x.clone();
            xp[p] += h;
            let rp = residuals(&xp);
            jac.push(rp.iter().zip(&r).map(|(a, b)| (a - b) / h).collect());
        }
        let mut jtj = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut jtr = nalgebra::DVector::<f64>::zeros(n);
        for p in 0..n {
            for q in 0..n {
                jtj[(p, q)] = jac[p].iter().zip(&jac[q]).map(|(a, b)| a * b).sum();
            }
            jtr[p] = -jac[p].iter().zip(&r).map(|(a, b)| a * b).sum::<f64>();
        }
        let before = cost(&r);
        let mut accepted = false;
        while damping < 1e12 {
            let mut m = jtj.clone();
            for p in 0..n {
                m[(p, p)] += damping * jtj[(p, p)].max(1e-30);
            }
            for p in (0..2).filter(|&p| fixed(p)) {
                m[(p, p)] = 1.0;
            }
            let Some(step) = m.lu().solve(&jtr) else {
                damping *= 10.0;
                continue;
            };
            let mut trial = x.clone();
            for p in 0..n {
                trial[p] += step[p];
            }
            trial[0] = trial[0].max(1.0);
            trial[1] = trial[1].max(0.0);
            let rt = residuals(&trial);
            if cost(&rt) <= before {
                let small = (0..n).all(|p| (trial[p] - x[p]).abs() <= 1e-12 * (1.0 + x[p].abs()));
                x = trial;
                r = rt;
                damping = (damping * 0.3).max(1e-9);
                accepted = true;
                if small {
                    return Some(done(&x, &raw(&x), moves, v_mm_s, law_of));
                }
                break;
            }
            damping *= 10.0;
        }
        if !accepted {
            break;
        }
    }
    // No step lowers the cost any more: the minimum.
    x[0].is_finite()
        .then(|| done(&x, &raw(&x), moves, v_mm_s, law_of))
}

fn done(
    x: &[f64],
    r: &[f64],
    moves: &[MoveProfile],
    v_mm_s: f64,
    law_of: impl Fn(&[f64]) -> MotionLaw,
) -> LawFit {
    let law = law_of(x);
    LawFit {
        law,
        ramp_ms: law.ramp_s(v_mm_s) * 1e3,
        rms_um: (r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64).sqrt() * 1e3,
        mids_s: moves
            .iter()
            .zip(&x[2..])
            .map(|(m, start)| start + law.duration_s(m.length_mm, v_mm_s) / 2.0)
            .collect(),
        jerk_evidence: 0.0,
        trapezoid: None,
        limited: None,
    }
}

/// How far apart the captures' ramp times may be for one law to time them all, ms (the spread
/// that 0.1 ms of timestamp jitter leaves is a quarter of it).
pub const LAW_AGREEMENT_MS: f64 = 0.5;
/// The captures' common law: the trapezoid or the jerk-limited law as the captures' evidence
/// together says (a shape no single capture's noise lets it tell), with the mean acceleration
/// and jerk time, where every capture's ramp time at the feed `v_mm_s` on it is within
/// [`LAW_AGREEMENT_MS`] of the others'; `None` where they differ (not one law).
pub fn pooled_law(fits: &[LawFit], v_mm_s: f64) -> Option<MotionLaw> {
    let evidence: f64 = fits.iter().map(|f| f.jerk_evidence).sum();
    let laws: Vec<MotionLaw> = fits
        .iter()
        .map(|f| {
            let pick = if evidence > JERK_EVIDENCE {
                f.limited
            } else {
                f.trapezoid
            };
            pick.unwrap_or(f.law)
        })
        .collect();
    let ramps: Vec<f64> = laws.iter().map(|l| l.ramp_s(v_mm_s) * 1e3).collect();
    let lo = ramps.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ramps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if laws.is_empty() || hi - lo > LAW_AGREEMENT_MS {
        return None;
    }
    let n = laws.len() as f64;
    let a = laws.iter().map(|l| l.acceleration_mm_s2).sum::<f64>() / n;
    let tj = laws
        .iter()
        .map(|l| {
            if l.jerk_mm_s3.is_finite() {
                l.acceleration_mm_s2 / l.jerk_mm_s3
            } else {
                0.0
            }
        })
        .sum::<f64>()
        / n;
    Some(MotionLaw {
        acceleration_mm_s2: a,
        jerk_mm_s3: if tj > 0.0 { a / tj } else { f64::INFINITY },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every law starts at rest, ends at rest, is continuous and lags the ideal position by
    /// half its ramp time at the feed.
    #[test]
    fn a_move_lasts_its_length_over_the_feed_plus_the_ramp() {
        let (l, v) = (100.0, 20.0);
        for law in [
            MotionLaw::trapezoid(500.0),
            MotionLaw {
                acceleration_mm_s2: 500.0,
                jerk_mm_s3: 20_000.0,
            },
            MotionLaw {
                acceleration_mm_s2: 500.0,
                jerk_mm_s3: 5_000.0,
            },
        ] {
            let ramp = law.ramp_s(v);
            let d = law.duration_s(l, v);
            assert!((d - (l / v + ramp)).abs() < 1e-12, "{law:?}");
            assert_eq!(law.position_mm(0.0, l, v), 0.0);
            assert!((law.position_mm(d, l, v) - l).abs() < 1e-12);
            let t = d / 2.0;
            assert!((law.position_mm(t, l, v) - l / 2.0).abs() < 1e-9, "{law:?}");
            assert!((law.position_mm(2.0, l, v) - v * (2.0 - ramp / 2.0)).abs() < 1e-9);
            let mut last = 0.0;
            for k in 0..=20_000 {
                let t = d * f64::from(k) / 20_000.0;
                let s = law.position_mm(t, l, v);
                assert!(
                    s >= last - 1e-12 && s - last <= v * d / 20_000.0 + 1e-9,
                    "{law:?} {t}"
                );
                last = s;
            }
        }
        // A short move never reaches the feed and still lasts as its ramps.
        let law = MotionLaw::trapezoid(500.0);
        let short = law.duration_s(0.1, v);
        assert!((short - 2.0 * (0.1f64 / 500.0).sqrt()).abs() < 1e-9);
    }

    /// The law of a move is recovered from its profile, whatever the guess.
    #[test]
    fn the_law_is_recovered_from_a_profile() {
        let v = 1000.0 / 60.0;
        for truth in [
            MotionLaw::trapezoid(2000.0),
            MotionLaw::trapezoid(1000.0),
            MotionLaw {
                acceleration_mm_s2: 2000.0,
                jerk_mm_s3: 100_000.0,
            },
            MotionLaw {
                acceleration_mm_s2: 2000.0,
                jerk_mm_s3: 500_000.0,
            },
        ] {
            let start = 0.3;
            let moves: Vec<MoveProfile> = [start, start + 5.0]
                .iter()
                .map(|&s0| {
                    let time_s: Vec<f64> = (0..150).map(|k| s0 - 0.01 + k as f64 * 1e-3).collect();
                    let travelled_mm = time_s
                        .iter()
                        .map(|t| truth.position_mm(t - s0, 1.0, v))
                        .collect();
                    MoveProfile {
                        time_s,
                        travelled_mm,
                        length_mm: 1.0,
                        start_guess_s: s0 + 0.002,
                        mid_s: s0 + truth.duration_s(1.0, v) / 2.0,
                    }
                })
                .collect();
            let fit = fit_law(&moves, v, MotionLaw::trapezoid(2000.0)).expect("fit");
            // To microseconds: an unlimited jerk and one of a microsecond differ by 10⁻⁹ mm.
            assert!(
                (fit.ramp_ms - truth.ramp_s(v) * 1e3).abs() < 1e-3,
                "{truth:?}: {fit:?}"
            );
            assert!(fit.rms_um < 1e-6, "{fit:?}");
        }
    }
}
