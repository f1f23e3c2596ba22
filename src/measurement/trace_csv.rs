//! One trace CSV: a header `angle_deg,deviation_um`, one sample a line, `#` comment lines; every
//! problem reported with its line and column.

use std::path::Path;

use crate::input::InputError;

/// The samples of one trace CSV, with the line each came from (for errors).
#[derive(Clone, Debug, PartialEq)]
pub struct TraceSamples {
    /// Commanded angles, degrees.
    pub angles_deg: Vec<f64>,
    /// Deviations, µm.
    pub deviation_um: Vec<f64>,
    /// 1-based line of each sample.
    pub lines: Vec<usize>,
}

/// Reads one trace CSV: a header `angle_deg,deviation_um`, then one sample a line; `#` starts
/// a comment line.
pub fn read_trace_csv(path: &Path) -> Result<TraceSamples, InputError> {
    let (mut reader, headers) = open_csv(path)?;
    if headers != ["angle_deg", "deviation_um"] {
        return Err(InputError::at(
            path,
            1,
            None,
            format!(
                "expected the header `angle_deg,deviation_um`, found `{}`",
                headers.join(",")
            ),
        ));
    }
    let mut angles = Vec::new();
    let mut devs = Vec::new();
    let mut lines = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(path, &e))?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        two_fields(path, line, record.len())?;
        let mut values = [0.0; 2];
        for (col, name) in ["angle_deg", "deviation_um"].iter().enumerate() {
            let field = &record[col];
            let v: f64 = field.parse().map_err(|_| {
                InputError::at(
                    path,
                    line,
                    Some(col + 1),
                    format!("{name}: expected a number, found `{field}`"),
                )
            })?;
            if !v.is_finite() {
                return Err(InputError::at(
                    path,
                    line,
                    Some(col + 1),
                    format!("{name}: expected a finite number, found `{field}`"),
                ));
            }
            values[col] = v;
        }
        angles.push(values[0]);
        devs.push(values[1]);
        lines.push(line);
    }
    if angles.len() < 8 {
        return Err(InputError::new(
            path,
            format!("expected at least 8 samples, found {}", angles.len()),
        ));
    }
    Ok(TraceSamples {
        angles_deg: angles,
        deviation_um: devs,
        lines,
    })
}

/// A data CSV of a measurement (a regular file under the data cap; `#` comment lines, fields
/// trimmed), opened with its header read.
pub(crate) fn open_csv(
    path: &Path,
) -> Result<
    (
        csv::Reader<std::io::BufReader<crate::input::UserFile>>,
        Vec<String>,
    ),
    InputError,
> {
    let file = crate::input::open_regular(path, crate::input::MAX_DATA_BYTES)?;
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(std::io::BufReader::new(file));
    let headers = reader
        .headers()
        .map_err(|e| csv_error(path, &e))?
        .iter()
        .map(str::to_string)
        .collect();
    Ok((reader, headers))
}

/// Refuses a data line of other than two fields.
pub(crate) fn two_fields(path: &Path, line: usize, fields: usize) -> Result<(), InputError> {
    if fields == 2 {
        Ok(())
    } else {
        Err(InputError::at(
            path,
            line,
            None,
            format!("expected 2 fields, found {fields}"),
        ))
    }
}

/// A CSV reader's error with its line.
pub(crate) fn csv_error(path: &Path, e: &csv::Error) -> InputError {
    match e.position() {
        Some(p) => InputError::at(path, p.line() as usize, None, e.to_string()),
        None => InputError::new(path, e.to_string()),
    }
}
