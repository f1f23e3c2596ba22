//! Checks that a trace folder means what its reader will take it to mean: the angle convention
//! (counter-clockwise from +X in both directions, so a CW trace's angles decrease), deviations
//! in µm (not mm, not the bar length), degrees (not radians), every (test, direction) once,
//! files inside the folder (`trace_match` checks the manifest's machine
//! and plan against the ones used). Each refusal names the file, the entry and what was
//! expected: a folder read the wrong way would give an identification that looks plausible and
//! is wrong.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

use crate::input::InputError;
use crate::measurement::plan::Direction;
use crate::measurement::trace_csv::TraceSamples;

/// The largest |deviation| a ball bar reads, µm: its whole measuring range is about ±1 mm, so
/// a larger value is a bar length or a value in another unit.
pub const MAX_DEVIATION_UM: f64 = 2000.0;
/// The smallest arc a trace may cover, degrees.
pub const MIN_ARC_DEG: f64 = 90.0;
/// When every trace of a folder varies (max − min) by less than this round its circle, µm, but
/// some by more than nothing, the folder is taken to be in mm: a bar on a machine reads its own
/// noise and the machine's errors, and a value in mm of anything within the bar's ±1 mm range
/// varies by less than 1. A folder that does not vary at all (a perfect simulated machine) is
/// allowed.
pub const MIN_PLAUSIBLE_SPREAD_UM: f64 = 1.0;
/// A trace that varies this many times less than its folder's median trace is taken to be in
/// another unit (a mm value is a thousandth of the µm one; tests of one machine differ by far
/// less than a hundred times).
pub const MAX_SPREAD_RATIO: f64 = 100.0;
/// The most traces one manifest may list.
pub const MAX_TRACES: usize = 10_000;

/// The path of a manifest entry's CSV: relative, inside the folder (no `..`, no absolute path),
/// and still inside it once links are followed.
pub fn entry_path(
    dir: &Path,
    manifest: &Path,
    field: &str,
    file: &str,
) -> Result<PathBuf, InputError> {
    let rel = Path::new(file);
    let plain = rel
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if file.is_empty() || !plain {
        return Err(InputError::new(
            manifest,
            format!(
                "{field}.file: expected a file name inside the trace folder, found \"{file}\" (no `..`, no absolute path)"
            ),
        ));
    }
    let path = dir.join(rel);
    // A link inside the folder may still point out of it.
    if let (Ok(real), Ok(root)) = (path.canonicalize(), dir.canonicalize())
        && !real.starts_with(&root)
    {
        return Err(InputError::new(
            manifest,
            format!(
                "{field}.file: \"{file}\" leads outside the trace folder (to {})",
                real.display()
            ),
        ));
    }
    Ok(path)
}

/// Refuses a second entry for the same (test, direction) or the same file.
pub fn check_unique(
    manifest: &Path,
    entries: impl Iterator<Item = (String, Direction, String)>,
) -> Result<(), InputError> {
    let mut seen = BTreeSet::new();
    let mut files = BTreeSet::new();
    for (i, (test, direction, file)) in entries.enumerate() {
        if !seen.insert((test.clone(), direction)) {
            return Err(InputError::new(
                manifest,
                format!(
                    "traces[{i}]: test {test} {} is listed twice",
                    direction.as_str()
                ),
            ));
        }
        if !files.insert(file.clone()) {
            return Err(InputError::new(
                manifest,
                format!("traces[{i}]: file \"{file}\" is listed twice"),
            ));
        }
    }
    Ok(())
}

/// Checks one trace's samples: the angles run the way its direction says, cover a plausible
/// arc in degrees, and the deviations are µm a ball bar can read.
pub fn check_samples(
    csv: &Path,
    direction: Direction,
    samples: &TraceSamples,
) -> Result<(), InputError> {
    let TraceSamples {
        angles_deg,
        deviation_um,
        lines,
    } = samples;
    let line = |k: usize| lines.get(k).copied().unwrap_or(0);
    let mut arc = 0.0;
    for (k, w) in angles_deg.windows(2).enumerate() {
        // The step, taken the short way round (a trace may wrap at 360°).
        let d = (w[1] - w[0] + 180.0).rem_euclid(360.0) - 180.0;
        let wrong_way = match direction {
            Direction::Ccw => d <= 0.0,
            Direction::Cw => d >= 0.0,
        };
        if wrong_way {
            let found = if d == 0.0 {
                "repeat"
            } else if d > 0.0 {
                "increase"
            } else {
                "decrease"
            };
            let expected = match direction {
                Direction::Ccw => "increase",
                Direction::Cw => "decrease",
            };
            let dir = direction.as_str().to_uppercase();
            return Err(InputError::at(
                csv,
                line(k + 1),
                Some(1),
                format!(
                    "angle_deg: the angles {found} from {} to {} in a {dir} trace; angles are counter-clockwise from +X in both directions, so a {dir} trace's angles {expected} (if the instrument counts a CW trace's angles clockwise, negate them)",
                    w[0], w[1],
                ),
            ));
        }
        arc += d.abs();
    }
    if arc < MIN_ARC_DEG {
        return Err(InputError::new(
            csv,
            format!(
                "angle_deg: the trace covers {arc:.2}° of arc; expected at least {MIN_ARC_DEG}° in degrees{}",
                if arc <= 6.3 {
                    " (are the angles in radians?)"
                } else {
                    ""
                }
            ),
        ));
    }
    if let Some((k, d)) = deviation_um
        .iter()
        .enumerate()
        .find(|(_, d)| d.abs() > MAX_DEVIATION_UM)
    {
        return Err(InputError::at(
            csv,
            line(k),
            Some(2),
            format!(
                "deviation_um: {d} µm is beyond a ball bar's range (±{MAX_DEVIATION_UM} µm): expected the bar-length change from the nominal radius in µm (is this the bar length, or a value in another unit?)"
            ),
        ));
    }
    Ok(())
}

/// The max − min of a trace's deviations, µm.
fn spread_um(deviation_um: &[f64]) -> f64 {
    let (lo, hi) = deviation_um
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
            (lo.min(*d), hi.max(*d))
        });
    (hi - lo).max(0.0)
}

/// Checks the folder's deviations together for a unit slip: every trace of one folder is one
/// machine under one controller, read by one bar, so their spreads are of one order. A trace
/// that varies a hundred times less than the folder's median is in mm; a folder whose traces
/// all vary by less than [`MIN_PLAUSIBLE_SPREAD_UM`] is all in mm (or holds the bar's length
/// in mm, which sits near the radius).
pub fn check_spreads(traces: &[(&Path, &[f64])], radius_mm: f64) -> Result<(), InputError> {
    let spreads: Vec<f64> = traces.iter().map(|(_, d)| spread_um(d)).collect();
    let mut sorted = spreads.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let largest = sorted.last().copied().unwrap_or(0.0);
    for ((csv, d), spread) in traces.iter().zip(&spreads) {
        let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
        let bar_length = (mean - radius_mm).abs() < 1.0 && *spread < 1.0;
        let folder_in_mm = largest > 0.0 && largest < MIN_PLAUSIBLE_SPREAD_UM;
        let trace_in_mm = *spread > 0.0 && *spread * MAX_SPREAD_RATIO < median;
        if bar_length || folder_in_mm || trace_in_mm {
            let why = if bar_length {
                format!(
                    "the values lie near {mean:.4}, the bar's nominal length of {radius_mm} mm: expected the change from it in µm, not the bar length in mm"
                )
            } else if trace_in_mm {
                format!(
                    "the trace varies by {spread:.3e} µm round the circle, while the folder's traces vary by {median:.3e} µm (median): expected µm (is this trace in mm?)"
                )
            } else {
                format!(
                    "every trace of the folder varies by less than {MIN_PLAUSIBLE_SPREAD_UM} µm round its circle ({spread:.3e} µm here), less than a ball bar on a machine reads: expected µm (are the deviations in mm?)"
                )
            };
            return Err(InputError::new(csv, format!("deviation_um: {why}")));
        }
    }
    Ok(())
}
