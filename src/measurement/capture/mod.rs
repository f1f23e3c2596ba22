//! Raw ball-bar captures, as the instrument records them: one CSV per test run (the whole
//! program: start plateau, feed-in, every direction's circle, feed-out), a deviation sampled at
//! a fixed rate, and a `captures.toml` naming the scheme, machine, plan, sample rate and each
//! capture's test. Format documented in docs/file-formats.md ("Raw captures").
//!
//! CSV: a header `sample,deviation_um` (the sample's index from the start of the capture; a
//! gap in the indices is samples the instrument dropped) or `time_s,deviation_um` (seconds
//! from the start), then one sample a line; `#` starts a comment line. A reading the instrument
//! flags as out of range is written as an empty field or `NaN`.

pub mod import;
pub mod motion_law;
pub mod protocol;
pub mod sim;

use std::io::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::input::{InputError, check_finite, load_toml};
use crate::measurement::scheme::Scheme;
use crate::measurement::trace_checks::entry_path;
use crate::measurement::trace_csv::{csv_error, open_csv, two_fields};
use crate::measurement::traces::ControllerEntry;
use crate::model::KinematicParams;

/// Identifier of the capture manifest format.
pub const CAPTURES_FORMAT: &str = "hexacal-captures/1";
/// File name of the manifest in a capture folder.
pub const CAPTURES_NAME: &str = "captures.toml";
/// The most samples one capture may hold (about an hour at 1 kHz).
pub const MAX_CAPTURE_SAMPLES: usize = 4_000_000;

/// The time axis of a capture CSV.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TimeAxis {
    /// Sample index from the start of the capture.
    Sample,
    /// Seconds from the start of the capture.
    Seconds,
}

/// One capture's samples.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureSamples {
    /// Time of each sample from the start of the capture, s.
    pub time_s: Vec<f64>,
    /// Deviation, µm; NaN where the instrument flagged the reading as out of range.
    pub deviation_um: Vec<f64>,
    /// Samples missing from the index sequence (a `sample` axis only).
    pub dropped: usize,
    /// 1-based CSV line of each sample.
    pub lines: Vec<usize>,
}

/// One capture of the manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Capture {
    /// Test name.
    pub test: String,
    /// The CSV it was read from.
    pub file: PathBuf,
    /// The fixed ball's measured (CMM) position, mm, when given.
    pub fixed_ball_mm: Option<[f64; 3]>,
    /// The samples.
    pub samples: CaptureSamples,
}

/// A capture folder.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureSet {
    /// The manifest's path.
    pub manifest: PathBuf,
    /// The measurement procedure.
    pub scheme: Scheme,
    /// Machine name.
    pub machine: String,
    /// Plan name.
    pub plan: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The parameters the controller used while measuring.
    pub controller: KinematicParams,
    /// The captures, in manifest order.
    pub captures: Vec<Capture>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    scheme: Scheme,
    machine: String,
    plan: String,
    sample_rate_hz: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    controller: Option<ControllerEntry>,
    captures: Vec<Entry>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    file: String,
    test: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fixed_ball_mm: Option<[f64; 3]>,
}

/// Whether `path` is a capture folder (or its manifest).
pub fn is_capture_folder(path: &Path) -> bool {
    if crate::input::is_dir(path) {
        crate::input::is_file(&path.join(CAPTURES_NAME))
    } else {
        path.file_name().is_some_and(|n| n == CAPTURES_NAME)
    }
}

/// Reads a capture folder (or its `captures.toml`).
pub fn read_capture_set(path: &Path) -> Result<CaptureSet, InputError> {
    let manifest = if crate::input::is_dir(path) {
        path.join(CAPTURES_NAME)
    } else {
        path.to_path_buf()
    };
    let dir = manifest.parent().map(Path::to_path_buf).unwrap_or_default();
    let m: Manifest = load_toml(&manifest)?;
    if m.format != CAPTURES_FORMAT {
        return Err(InputError::new(
            &manifest,
            format!(
                "format: expected \"{CAPTURES_FORMAT}\", found \"{}\"",
                m.format
            ),
        ));
    }
    if m.scheme == Scheme::Default {
        return Err(InputError::new(
            &manifest,
            "scheme: expected conv-a, conv-b or proposed (default measures nothing)",
        ));
    }
    check_finite(&manifest, "sample_rate_hz", &[m.sample_rate_hz])?;
    if !(1.0..=1e6).contains(&m.sample_rate_hz) {
        return Err(InputError::new(
            &manifest,
            format!(
                "sample_rate_hz: expected 1 Hz to 1 MHz, found {}",
                m.sample_rate_hz
            ),
        ));
    }
    let controller = match &m.controller {
        Some(c) => c.params(&manifest)?,
        None => KinematicParams::zero(),
    };
    if m.captures.is_empty() {
        return Err(InputError::new(
            &manifest,
            "captures: the manifest lists no capture",
        ));
    }
    let mut seen = std::collections::BTreeSet::new();
    let mut files = Vec::with_capacity(m.captures.len());
    for (i, e) in m.captures.iter().enumerate() {
        let field = format!("captures[{i}] ({})", e.test);
        if !seen.insert(e.test.clone()) {
            return Err(InputError::new(
                &manifest,
                format!("{field}: test {} is listed twice", e.test),
            ));
        }
        if let Some(b) = &e.fixed_ball_mm {
            check_finite(&manifest, &format!("{field}.fixed_ball_mm"), b)?;
        }
        files.push(entry_path(&dir, &manifest, &field, &e.file)?);
    }
    // The files side by side (parsing is most of an import); the first error in manifest order
    // is the one reported.
    let captures = m
        .captures
        .par_iter()
        .zip(files)
        .map(|(e, file)| {
            let samples = read_capture_csv(&file, m.sample_rate_hz)?;
            Ok(Capture {
                test: e.test.clone(),
                file,
                fixed_ball_mm: e.fixed_ball_mm,
                samples,
            })
        })
        .collect::<Result<Vec<_>, InputError>>()?;
    Ok(CaptureSet {
        manifest,
        scheme: m.scheme,
        machine: m.machine,
        plan: m.plan,
        sample_rate_hz: m.sample_rate_hz,
        controller,
        captures,
    })
}

/// Reads one capture CSV at `rate_hz`.
pub fn read_capture_csv(path: &Path, rate_hz: f64) -> Result<CaptureSamples, InputError> {
    let (mut reader, headers) = open_csv(path)?;
    let axis = match headers.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        ["sample", "deviation_um"] => TimeAxis::Sample,
        ["time_s", "deviation_um"] => TimeAxis::Seconds,
        _ => {
            return Err(InputError::at(
                path,
                1,
                None,
                format!(
                    "expected the header `sample,deviation_um` or `time_s,deviation_um`, found `{}`",
                    headers.join(",")
                ),
            ));
        }
    };
    let mut out = CaptureSamples {
        time_s: Vec::new(),
        deviation_um: Vec::new(),
        dropped: 0,
        lines: Vec::new(),
    };
    let mut last_index: Option<u64> = None;
    let mut record = csv::ByteRecord::new();
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(path, &e)),
        }
        let line = record.position().map_or(0, |p| p.line() as usize);
        two_fields(path, line, record.len())?;
        if out.time_s.len() >= MAX_CAPTURE_SAMPLES {
            return Err(InputError::at(
                path,
                line,
                None,
                format!("more than {MAX_CAPTURE_SAMPLES} samples: at most that many are read"),
            ));
        }
        let text = |i: usize| std::str::from_utf8(&record[i]).unwrap_or("\u{fffd}");
        let t = match axis {
            TimeAxis::Sample => {
                let k: u64 = text(0).parse().map_err(|_| {
                    InputError::at(
                        path,
                        line,
                        Some(1),
                        format!(
                            "sample: expected a sample index (0, 1, 2, …), found `{}`",
                            text(0)
                        ),
                    )
                })?;
                if let Some(prev) = last_index {
                    if k <= prev {
                        return Err(InputError::at(
                            path,
                            line,
                            Some(1),
                            format!("sample: expected an index above {prev}, found {k}"),
                        ));
                    }
                    out.dropped += (k - prev - 1) as usize;
                }
                last_index = Some(k);
                k as f64 / rate_hz
            }
            TimeAxis::Seconds => {
                let t: f64 = text(0).parse().map_err(|_| {
                    InputError::at(
                        path,
                        line,
                        Some(1),
                        format!("time_s: expected a time in seconds, found `{}`", text(0)),
                    )
                })?;
                let prev = out.time_s.last().copied();
                if !t.is_finite() || prev.is_some_and(|p| t <= p) {
                    return Err(InputError::at(
                        path,
                        line,
                        Some(1),
                        format!(
                            "time_s: expected a finite time after {}, found `{}`",
                            prev.unwrap_or(f64::NEG_INFINITY),
                            text(0)
                        ),
                    ));
                }
                if let Some(p) = prev {
                    // Gaps of more than half a period are dropped samples.
                    out.dropped += ((t - p) * rate_hz - 1.0).round().max(0.0) as usize;
                }
                t
            }
        };
        let field = text(1);
        let d = if field.is_empty() || field.eq_ignore_ascii_case("nan") {
            f64::NAN
        } else {
            let d: f64 = field.parse().map_err(|_| {
                InputError::at(
                    path,
                    line,
                    Some(2),
                    format!("deviation_um: expected a number (or empty for out of range), found `{field}`"),
                )
            })?;
            if d.is_infinite() { f64::NAN } else { d }
        };
        out.time_s.push(t);
        out.deviation_um.push(d);
        out.lines.push(line);
    }
    if out.time_s.len() < 16 {
        return Err(InputError::new(
            path,
            format!(
                "expected a capture of many samples, found {}",
                out.time_s.len()
            ),
        ));
    }
    Ok(out)
}

/// One capture to write: its test, the fixed ball, and `(sample index, deviation µm)` pairs.
pub struct CaptureToWrite<'a> {
    /// Test name.
    pub test: &'a str,
    /// The fixed ball's position, mm.
    pub fixed_ball_mm: Option<[f64; 3]>,
    /// Sample indices (gaps are dropped samples) and deviations (NaN: out of range).
    pub samples: &'a [(u64, f64)],
}

/// Writes a capture folder; refuses a folder that already holds a capture manifest or any file
/// it would write.
pub fn write_capture_set(
    dir: &Path,
    scheme: Scheme,
    machine: &str,
    plan: &str,
    sample_rate_hz: f64,
    controller: &KinematicParams,
    captures: &[CaptureToWrite<'_>],
) -> Result<(), InputError> {
    let manifest_path = dir.join(CAPTURES_NAME);
    let files: Vec<PathBuf> = captures
        .iter()
        .map(|c| dir.join(format!("{}.csv", c.test)))
        .collect();
    if let Some(p) = std::iter::once(&manifest_path)
        .chain(&files)
        .find(|p| p.exists())
    {
        return Err(InputError::new(
            p,
            "already exists; choose another folder (nothing was written)",
        ));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| InputError::new(dir, format!("cannot create folder: {e}")))?;
    for (c, path) in captures.iter().zip(&files) {
        let mut text = String::with_capacity(c.samples.len() * 20);
        text.push_str("sample,deviation_um\n");
        for (k, d) in c.samples {
            if d.is_finite() {
                text.push_str(&format!("{k},{d:.4}\n"));
            } else {
                text.push_str(&format!("{k},\n"));
            }
        }
        std::fs::write(path, text)
            .map_err(|e| InputError::new(path, format!("cannot write: {e}")))?;
    }
    let manifest = Manifest {
        format: CAPTURES_FORMAT.into(),
        scheme,
        machine: machine.into(),
        plan: plan.into(),
        sample_rate_hz,
        controller: ControllerEntry::of(controller),
        captures: captures
            .iter()
            .map(|c| Entry {
                file: format!("{}.csv", c.test),
                test: c.test.into(),
                fixed_ball_mm: c.fixed_ball_mm,
            })
            .collect(),
    };
    let text = toml::to_string(&manifest)
        .map_err(|e| InputError::new(&manifest_path, format!("cannot encode manifest: {e}")))?;
    let mut f = std::fs::File::create(&manifest_path)
        .map_err(|e| InputError::new(&manifest_path, format!("cannot write: {e}")))?;
    f.write_all(text.as_bytes())
        .map_err(|e| InputError::new(&manifest_path, format!("cannot write: {e}")))
}
