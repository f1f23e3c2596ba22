//! A measurement folder of either kind, read into traces: a trace folder (`manifest.toml`),
//! checked against the machine and plan, or a folder of raw captures (`captures.toml`),
//! imported with the plan's timing (what was found per capture comes along).

use std::path::Path;

use crate::input::InputError;
use crate::measurement::capture::import::{CaptureFindings, import_captures};
use crate::measurement::capture::{is_capture_folder, read_capture_set};
use crate::measurement::plan::TestPlan;
use crate::measurement::trace_match::read_checked;
use crate::measurement::traces::TraceSet;
use crate::model::Machine;

/// The traces of `path` on `machine` (from a file when `machine_given`), with `plan` (the
/// built-in plan when `None`), and the import's findings for a capture folder.
pub fn read_measurement(
    path: &Path,
    machine: &Machine,
    machine_given: bool,
    plan: Option<&TestPlan>,
) -> Result<(TraceSet, Option<Vec<CaptureFindings>>), InputError> {
    if is_capture_folder(path) {
        let builtin;
        let plan = match plan {
            Some(p) => p,
            None => {
                builtin = TestPlan::builtin();
                &builtin
            }
        };
        let set = read_capture_set(path)?;
        let (traces, findings) = import_captures(&set, plan, machine)?;
        return Ok((traces, Some(findings)));
    }
    Ok((read_checked(path, machine, machine_given, plan)?, None))
}

/// Whether `path` is a measurement folder (or a manifest of one).
pub fn is_measurement(path: &Path) -> bool {
    is_capture_folder(path)
        || if crate::input::is_dir(path) {
            crate::input::is_file(&path.join(crate::measurement::traces::MANIFEST_NAME))
        } else {
            path.file_name()
                .is_some_and(|n| n == crate::measurement::traces::MANIFEST_NAME)
        }
}
