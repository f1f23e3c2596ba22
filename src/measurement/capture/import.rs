//! From raw captures to angle-indexed traces. In each capture the importer finds the feed-in
//! and the feed-out (the bar's reading steps by `1000·f` µm; each is timed where the reading
//! crosses halfway between the plateaus on its two sides, which for the symmetric motion
//! profile is the move's midpoint in time), estimates the actual feed from the time between
//! them (the program's dwells are exact; real feeds are off by up to a per cent), maps each
//! later sample to the commanded angle through the timeline of
//! [`crate::measurement::capture::protocol`], and keeps each circle's samples from `trim_deg`
//! to `360 − trim_deg`, away from the acceleration ramps. What it finds per capture is reported.

use crate::input::InputError;
use crate::measurement::capture::motion_law::{
    LawFit, MoveProfile, fit_law, fit_starts, pooled_law,
};
use crate::measurement::capture::protocol::{CaptureSpec, MotionLaw, Timeline};
use crate::measurement::capture::{Capture, CaptureSet};
use crate::measurement::plan::{Direction, TestPlan};
use crate::measurement::trace_checks::MAX_DEVIATION_UM;
use crate::measurement::traces::{Trace, TraceSet};
use crate::model::Machine;

/// What the importer found in one capture.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaptureFindings {
    /// Test name.
    pub test: String,
    /// When the feed-in's midpoint came, s from the start of the capture.
    pub feed_in_s: f64,
    /// The feed-in step, µm (expected `1000·f`).
    pub step_um: f64,
    /// The actual feed relative to the programmed one, per cent.
    pub feed_error_pct: f64,
    /// The machine's motion law, estimated from the feed-in and the feed-out.
    pub motion: LawFit,
    /// How far the bar's clock runs fast against the controller's, ppm (0 where the readings
    /// are too noisy to tell it from the prior's ±100 ppm).
    pub clock_ppm: f64,
    /// Samples kept, per direction.
    pub samples: Vec<(Direction, usize)>,
    /// Samples the instrument dropped, in the whole capture.
    pub dropped: usize,
    /// Out-of-range readings outside the circles (ignored).
    pub out_of_range: usize,
    /// Things the user should know (data kept).
    pub warnings: Vec<String>,
}

/// Largest share of a circle's samples that may be missing before the capture is refused.
pub const MAX_DROPPED_SHARE: f64 = 0.05;
/// Largest feed error the importer accepts, per cent.
pub const MAX_FEED_ERROR_PCT: f64 = 5.0;
/// Largest RMS the fitted motion law may leave over the feed moves, µm (timestamp jitter of
/// 0.1 ms leaves 1 µm at a 1000 mm/min feed).
pub const MAX_LAW_RMS_UM: f64 = 5.0;
/// The bar's clock against the controller's, one σ, ppm (a crystal's).
pub const CLOCK_PRIOR_PPM: f64 = 100.0;
/// A clock estimate below this is taken as none, ppm: the cruise slopes are biased about as
/// much by the machine's own error along the feed move (1 ppm on the built-in study).
pub const CLOCK_RESOLUTION_PPM: f64 = 3.0;
/// A clock estimate beyond this is not the clock, ppm: the dwells were not the program's.
pub const MAX_CLOCK_PPM: f64 = 2000.0;
/// How far the measured feed-in step may be from the programmed one, as a share of it.
pub const STEP_TOLERANCE: f64 = 0.25;

/// Imports every capture of `set` with `plan`'s timing on `machine`: the traces (CCW and CW of
/// each capture's test) and what was found in each capture.
pub fn import_captures(
    set: &CaptureSet,
    plan: &TestPlan,
    machine: &Machine,
) -> Result<(TraceSet, Vec<CaptureFindings>), InputError> {
    if set.plan != plan.name {
        return Err(InputError::new(
            &set.manifest,
            format!(
                "plan: the captures follow plan \"{}\", but the plan used is \"{}\"",
                set.plan, plan.name
            ),
        ));
    }
    if set.machine != machine.name {
        return Err(InputError::new(
            &set.manifest,
            format!(
                "machine: the captures were measured on \"{}\", but the machine used is \"{}\": pass --machine FILE with that machine's geometry",
                set.machine, machine.name
            ),
        ));
    }
    // One machine, one motion law: each capture's estimate, then the captures imported on
    // their mean where they agree (a timestamp's jitter then averages over every capture's
    // ramps), each on its own where they do not.
    let own: Vec<LawFit> = set
        .captures
        .iter()
        .map(|c| timing(c, plan, None).map(|t| t.fit))
        .collect::<Result<_, _>>()?;
    let pooled = pooled_law(&own, plan.feed_mm_per_min / 60.0);
    let mut traces = Vec::new();
    let mut findings = Vec::new();
    for (i, c) in set.captures.iter().enumerate() {
        let Some(test) = plan.resolve(&c.test) else {
            return Err(InputError::new(
                &set.manifest,
                format!(
                    "captures[{i}]: test \"{}\" is not a test of plan \"{}\" ({})",
                    c.test,
                    plan.name,
                    plan.test_names().join(", ")
                ),
            ));
        };
        let (dirs, found) = import_one(c, plan, set.sample_rate_hz, pooled)?;
        let fixed_ball_mm = c.fixed_ball_mm.unwrap_or(test.center_mm);
        for (direction, angles_deg, deviation_um) in dirs {
            traces.push(Trace::of_test(
                &test,
                direction,
                fixed_ball_mm,
                angles_deg,
                deviation_um,
            ));
        }
        findings.push(found);
    }
    Ok((
        TraceSet {
            scheme: set.scheme,
            plan: plan.name.clone(),
            machine: machine.name.clone(),
            radius_mm: plan.radius_mm,
            controller: set.controller,
            traces,
        },
        findings,
    ))
}

/// The median of the finite values of `v` (NaN for none).
fn median(v: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// The finite readings of samples with times in `[from, to]`.
fn window(c: &Capture, from: f64, to: f64) -> impl Iterator<Item = f64> + '_ {
    let s = &c.samples;
    let start = s.time_s.partition_point(|t| *t < from);
    let end = s.time_s.partition_point(|t| *t <= to);
    s.deviation_um[start..end.max(start)].iter().copied()
}

/// The time at which the reading crosses `level` between samples `k − 1` and `k` (linear).
fn crossing(c: &Capture, k: usize, level: f64) -> f64 {
    let s = &c.samples;
    let (t0, t1) = (s.time_s[k - 1], s.time_s[k]);
    let (d0, d1) = (s.deviation_um[k - 1], s.deviation_um[k]);
    if d1 == d0 {
        return t1;
    }
    t0 + (d0 - level) / (d0 - d1) * (t1 - t0)
}

type Directions = Vec<(Direction, Vec<f64>, Vec<f64>)>;

/// The feed the feed moves' cruises give (one slope, an intercept per move), mm/s of the
/// capture's clock, with its σ from the scatter about the lines; `None` with too few cruise
/// samples. Each move is found about its midpoint on `tl`'s law.
fn cruise_slope(moves: &[MoveProfile], tl: &Timeline) -> Option<(f64, f64)> {
    let d = tl.feed_s();
    let ramp = tl.law.ramp_s(tl.v_mm_s);
    let margin = ramp + 0.002;
    // Per move: its cruise samples, centred.
    let mut sxy = 0.0;
    let mut sxx = 0.0;
    let mut parts = Vec::new();
    for m in moves {
        let start = m.mid_s - d / 2.0;
        let picked: Vec<(f64, f64)> = m
            .time_s
            .iter()
            .zip(&m.travelled_mm)
            .filter(|(t, _)| **t > start + margin && **t < start + d - margin)
            .map(|(t, s)| (*t, *s))
            .collect();
        if picked.len() < 5 {
            return None;
        }
        let n = picked.len() as f64;
        let (mt, ms) = picked
            .iter()
            .fold((0.0, 0.0), |(a, b), (t, s)| (a + t / n, b + s / n));
        for (t, s) in &picked {
            sxy += (t - mt) * (s - ms);
            sxx += (t - mt) * (t - mt);
        }
        parts.push((picked, mt, ms));
    }
    let slope = sxy / sxx;
    let (mut sq, mut count) = (0.0, 0usize);
    for (picked, mt, ms) in &parts {
        for (t, s) in picked {
            let r = s - ms - slope * (t - mt);
            sq += r * r;
            count += 1;
        }
    }
    let dof = count.saturating_sub(1 + parts.len()).max(1) as f64;
    Some((slope, (sq / dof / sxx).sqrt()))
}

/// How one capture was timed: the machine's law, the feed, the clock and the feed-in.
struct Timing {
    /// The plan's capture spec with the dwells in the capture's seconds.
    spec: CaptureSpec,
    fit: LawFit,
    /// The feed in the capture's seconds, mm/s.
    v: f64,
    /// The feed-in's midpoint, s.
    t_in: f64,
    step_in: f64,
    feed_error_pct: f64,
    clock_ppm: f64,
}

/// Times one capture: on the captures' common law where there is one (`law`), else on its
/// own fit.
fn timing(c: &Capture, plan: &TestPlan, law: Option<MotionLaw>) -> Result<Timing, InputError> {
    let spec = &plan.capture;
    let s = &c.samples;
    let err = |m: String| InputError::new(&c.file, m);
    let step = spec.feed_in_mm * 1e3;
    let v0 = plan.feed_mm_per_min / 60.0;
    let nominal = Timeline::new(spec, plan.radius_mm, v0, plan.directions.len());
    let (first, last) = (s.time_s[0], s.time_s[s.time_s.len() - 1]);
    let plateau = (spec.dwell_s * 0.2).max(0.05);
    // The feed-in: the first reading half a step below the starting plateau.
    let hi0 = median(window(c, first, first + plateau));
    let valid = |k: usize| s.deviation_um[k].is_finite();
    let Some(k_in) = (1..s.time_s.len())
        .find(|&k| valid(k) && valid(k - 1) && s.deviation_um[k] < hi0 - step / 2.0)
    else {
        return Err(err(format!(
            "no feed-in found: the reading never falls by half the programmed {step} µm step from its start ({hi0:.1} µm); was the bar seated before the capture started, and was the program `hexacal program` wrote for plan {} run?",
            plan.name
        )));
    };
    let rough_in = s.time_s[k_in];
    let settle = nominal.feed_s() / 2.0;
    let lo_in = median(window(
        c,
        rough_in + settle + 0.1 * spec.dwell_s,
        rough_in + settle + 0.9 * spec.dwell_s,
    ));
    let step_in = hi0 - lo_in;
    // NaN (no plateau to read) fails too.
    let step_ok = |measured: f64| (measured - step).abs() <= STEP_TOLERANCE * step;
    if !step_ok(step_in) {
        return Err(err(format!(
            "the feed-in step is {step_in:.1} µm, expected {step} µm (the program's {} mm feed-in): the bar was not seated, or the program was another",
            spec.feed_in_mm
        )));
    }
    let mid_in = (hi0 + lo_in) / 2.0;
    let k_mid = (k_in.saturating_sub(50).max(1)..s.time_s.len())
        .find(|&k| {
            valid(k)
                && valid(k - 1)
                && s.deviation_um[k - 1] >= mid_in
                && s.deviation_um[k] < mid_in
        })
        .unwrap_or(k_in);
    let t_in = crossing(c, k_mid, mid_in);
    // The feed-out: the last reading half a step below the closing plateau.
    let hi1 = median(window(c, last - plateau, last));
    let Some(k_out) = (1..s.time_s.len())
        .rev()
        .find(|&k| valid(k) && valid(k - 1) && s.deviation_um[k - 1] < hi1 - step / 2.0)
    else {
        return Err(err("no feed-out found after the circles: was the capture stopped before the program ended?".into()));
    };
    let rough_out = s.time_s[k_out];
    let lo_out = median(window(
        c,
        rough_out - settle - 0.9 * spec.dwell_s,
        rough_out - settle - 0.1 * spec.dwell_s,
    ));
    let step_out = hi1 - lo_out;
    if !step_ok(step_out) {
        return Err(err(format!(
            "the feed-out step is {step_out:.1} µm, expected {step} µm: the bar moved in its cups, or the capture ended early"
        )));
    }
    let mid_out = (hi1 + lo_out) / 2.0;
    let k_mid_out = (1..(k_out + 50).min(s.time_s.len()))
        .rev()
        .find(|&k| {
            valid(k)
                && valid(k - 1)
                && s.deviation_um[k - 1] < mid_out
                && s.deviation_um[k] >= mid_out
        })
        .unwrap_or(k_out);
    let t_out = crossing(c, k_mid_out, mid_out);
    let circles = plan.directions.len();
    let feed_of_spec = |spec: &CaptureSpec, law: MotionLaw, span: f64| {
        Timeline::feed_from_span(spec, law, plan.radius_mm, circles, span, v0).ok_or_else(|| {
            err(format!(
                "the {span:.3} s from the feed-in to the feed-out fit no feed: the capture is of another program"
            ))
        })
    };
    let feed_of = |law: MotionLaw, span: f64| feed_of_spec(spec, law, span);
    // The machine's own motion law, from the feed moves as the bar read them: the feed from
    // the span on the law, the law from the moves at that feed, twice over.
    let profile = |from_reading: &dyn Fn(f64) -> f64, mid: f64| {
        let half = nominal.feed_s() / 2.0;
        let (from, to) = (mid - half - 0.03, mid + half + 0.03);
        let k0 = s.time_s.partition_point(|t| *t < from);
        let k1 = s.time_s.partition_point(|t| *t <= to);
        let keep: Vec<usize> = (k0..k1).filter(|&k| valid(k)).collect();
        MoveProfile {
            time_s: keep.iter().map(|&k| s.time_s[k]).collect(),
            travelled_mm: keep
                .iter()
                .map(|&k| from_reading(s.deviation_um[k]) * spec.feed_in_mm)
                .collect(),
            length_mm: spec.feed_in_mm,
            start_guess_s: mid - half,
            mid_s: mid,
        }
    };
    let moves = [
        profile(&|d| (hi0 - d) / (hi0 - lo_in), t_in),
        profile(&|d| (d - lo_out) / (hi1 - lo_out), t_out),
    ];
    let planned = MotionLaw::trapezoid(spec.acceleration_mm_s2);
    // The midpoints from one crossing each to begin with, then from the fits (every sample of
    // the move: a timestamp's jitter averages out).
    let (mut t_in, mut t_out) = (t_in, t_out);
    let mut v = feed_of(planned, t_out - t_in)?;
    let mut fit: Option<LawFit> = None;
    for _ in 0..4 {
        let guess = fit.as_ref().map_or(planned, |f: &LawFit| f.law);
        let found = match law {
            Some(l) => fit_starts(&moves, v, l),
            None => fit_law(&moves, v, guess),
        };
        let Some(f) = found else {
            break;
        };
        if let [a, b] = f.mids_s[..] {
            (t_in, t_out) = (a, b);
        }
        v = feed_of(f.law, t_out - t_in)?;
        fit = Some(f);
    }
    let span = t_out - t_in;
    let Some(fit) = fit
        .clone()
        .filter(|f| f.rms_um <= MAX_LAW_RMS_UM && f.ramp_ms.is_finite())
    else {
        return Err(err(format!(
            "the feed-in and feed-out are not a symmetric jerk-limited move{}: the machine paused, or its controller ramps in a way the import cannot represent (see Raw captures in docs/file-formats.md)",
            fit.as_ref().map_or(String::new(), |f| format!(
                " (the best such profile leaves {:.1} µm RMS, more than {MAX_LAW_RMS_UM} µm)",
                f.rms_um
            ))
        )));
    };
    let ramp_arc_deg = (v * fit.ramp_ms * 1e-3 / 2.0 / plan.radius_mm).to_degrees();
    if ramp_arc_deg > spec.trim_deg {
        return Err(err(format!(
            "the machine's ramps ({:.1} ms) take {ramp_arc_deg:.2}° of the circle, more than the plan's trim of {}°: raise [capture] trim_deg or the acceleration",
            fit.ramp_ms, spec.trim_deg
        )));
    }
    // The bar's clock: the dwells are the program's seconds, so the span less the moves at
    // the feed the cruise slopes give is how long the capture's dwells were. The slopes are
    // exact without noise and far too noisy with it to tell 100 ppm: the estimate is weighed
    // against the clock's prior.
    let tl = Timeline::with_law(spec, fit.law, plan.radius_mm, v, circles);
    let mut clock_ppm = 0.0;
    if let Some((v_slope, sigma_v)) = cruise_slope(&moves, &tl) {
        let at_slope = Timeline::with_law(spec, fit.law, plan.radius_mm, v_slope, circles);
        let dwells = (circles + 1) as f64;
        let dwell = (span - at_slope.feed_s() - circles as f64 * at_slope.circle_s()) / dwells;
        let measured = dwell / spec.dwell_s - 1.0;
        let sigma = (spec.feed_in_mm + circles as f64 * tl.arc_mm)
            / (v_slope * v_slope * dwells * spec.dwell_s)
            * sigma_v;
        let prior = CLOCK_PRIOR_PPM * 1e-6;
        let estimate = measured * prior * prior / (prior * prior + sigma * sigma);
        // Below a few ppm the slopes' own bias (the machine's error along the feed move) is
        // as large: the clock is then taken as exact.
        if (CLOCK_RESOLUTION_PPM * 1e-6..=MAX_CLOCK_PPM * 1e-6).contains(&estimate.abs()) {
            clock_ppm = estimate * 1e6;
        }
    }
    let spec = &CaptureSpec {
        dwell_s: spec.dwell_s * (1.0 + clock_ppm * 1e-6),
        ..spec.clone()
    };
    let v = feed_of_spec(spec, fit.law, span)?;
    // In the machine's seconds.
    let feed_error_pct = (v * (1.0 + clock_ppm * 1e-6) / v0 - 1.0) * 100.0;
    if feed_error_pct.abs() > MAX_FEED_ERROR_PCT {
        return Err(err(format!(
            "the {:.3} s from the feed-in to the feed-out mean a feed {feed_error_pct:+.2} % off the programmed F{}: beyond ±{MAX_FEED_ERROR_PCT} %, the capture is of another program or was paused",
            t_out - t_in,
            plan.feed_mm_per_min
        )));
    }
    Ok(Timing {
        spec: spec.clone(),
        fit,
        v,
        t_in,
        step_in,
        feed_error_pct,
        clock_ppm,
    })
}

/// One capture's traces and findings; on the captures' common law where there is one (`law`),
/// else on its own.
fn import_one(
    c: &Capture,
    plan: &TestPlan,
    rate_hz: f64,
    law: Option<MotionLaw>,
) -> Result<(Directions, CaptureFindings), InputError> {
    let Timing {
        spec,
        fit,
        v,
        t_in,
        step_in,
        feed_error_pct,
        clock_ppm,
    } = timing(c, plan, law)?;
    let spec = &spec;
    let s = &c.samples;
    let err = |m: String| InputError::new(&c.file, m);
    let circles = plan.directions.len();
    let tl = Timeline::with_law(spec, fit.law, plan.radius_mm, v, circles);
    let feed_in_start = t_in - tl.feed_s() / 2.0;
    let r = plan.radius_mm;
    let trim = spec.trim_deg;
    let mut dirs = Vec::new();
    let mut counts = Vec::new();
    let mut warnings = Vec::new();
    let period = 1.0 / rate_hz;
    for (k, &direction) in plan.directions.iter().enumerate() {
        let start = feed_in_start + tl.circle_start_s(k);
        let end = start + tl.circle_s();
        let from = s.time_s.partition_point(|t| *t < start);
        let to = s.time_s.partition_point(|t| *t <= end);
        let mut angles = Vec::new();
        let mut devs = Vec::new();
        let mut expected = 0usize;
        let arc_at = |t: f64| (tl.law.position_mm(t - start, tl.arc_mm, v) / r).to_degrees();
        let kept = |t: f64| (trim..=360.0 - trim).contains(&arc_at(t));
        // The first and last samples kept: the instrument's clock between them, and its slots
        // still in the kept arc either side, are the samples the circle should hold.
        let mut first_kept: Option<f64> = None;
        let mut last_kept = 0.0;
        for j in from..to {
            let arc_deg = arc_at(s.time_s[j]);
            if arc_deg < trim || arc_deg > 360.0 - trim {
                continue;
            }
            first_kept.get_or_insert(s.time_s[j]);
            last_kept = s.time_s[j];
            expected += 1;
            let d = s.deviation_um[j];
            if !d.is_finite() || d.abs() > MAX_DEVIATION_UM {
                return Err(InputError::at(
                    &c.file,
                    s.lines[j],
                    Some(2),
                    format!(
                        "the reading is out of the bar's range during the {} circle at {arc_deg:.1}°: was the bar seated?",
                        direction.as_str().to_uppercase()
                    ),
                ));
            }
            let angle = match direction {
                Direction::Ccw => arc_deg,
                Direction::Cw => (360.0 - arc_deg) % 360.0,
            };
            angles.push(angle);
            devs.push(d);
        }
        // Samples the circle should hold at the capture's rate against those it holds.
        // Past the trim the machine is at its cruise feed.
        let kept_s = tl.arc_mm * (360.0 - 2.0 * trim) / 360.0 / v;
        let should = match first_kept {
            Some(a) => {
                let between = ((last_kept - a) / period).round() as usize + 1;
                let slots = |from: f64, sign: f64| {
                    (1..=between)
                        .take_while(|m| kept(from + sign * *m as f64 * period))
                        .count()
                };
                between + slots(a, -1.0) + slots(last_kept, 1.0)
            }
            None => (kept_s / period).round() as usize,
        };
        let missing = should.saturating_sub(expected);
        if missing as f64 > MAX_DROPPED_SHARE * should as f64 {
            return Err(err(format!(
                "{missing} of the {} circle's {should} samples are missing (more than {:.0} %): capture it again",
                direction.as_str().to_uppercase(),
                MAX_DROPPED_SHARE * 100.0
            )));
        }
        if missing > 0 {
            warnings.push(format!(
                "{} circle: {missing} of {should} samples dropped by the instrument (the rest are used)",
                direction.as_str().to_uppercase()
            ));
        }
        if angles.len() < 8 {
            return Err(err(format!(
                "the {} circle holds {} samples: too few",
                direction.as_str().to_uppercase(),
                angles.len()
            )));
        }
        counts.push((direction, angles.len()));
        dirs.push((direction, angles, devs));
    }
    let out_of_range = s
        .deviation_um
        .iter()
        .filter(|d| !d.is_finite() || d.abs() > MAX_DEVIATION_UM)
        .count();
    if out_of_range > 0 {
        warnings.push(format!(
            "{out_of_range} out-of-range readings outside the circles (ignored)"
        ));
    }
    Ok((
        dirs,
        CaptureFindings {
            test: c.test.clone(),
            feed_in_s: t_in,
            step_um: step_in,
            feed_error_pct,
            motion: fit,
            clock_ppm,
            samples: counts,
            dropped: s.dropped,
            out_of_range,
            warnings,
        },
    ))
}
