//! A trace folder against the machine and plan it is identified with: the manifest names the
//! machine and plan it was measured on, and identifying it with another machine's geometry
//! would give that machine's errors, not this one's.

use std::path::Path;

use crate::input::InputError;
use crate::measurement::plan::TestPlan;
use crate::measurement::traces::{Trace, TraceSet};
use crate::model::Machine;

/// Checks the manifest's machine against the machine the traces are identified with: a folder
/// measured on another machine, identified with this one, would give another machine's errors.
pub fn check_machine(
    set: &TraceSet,
    manifest: &Path,
    machine: &Machine,
    given: bool,
) -> Result<(), InputError> {
    if set.machine == machine.name {
        return Ok(());
    }
    let hint = if given {
        "the --machine file names another machine; give the file of the machine the traces were measured on"
    } else {
        "pass --machine FILE with that machine's geometry"
    };
    Err(InputError::new(
        manifest,
        format!(
            "machine: the traces were measured on \"{}\", but the machine used is \"{}\": {hint}",
            set.machine, machine.name
        ),
    ))
}

/// Checks the traces against a plan: its name and that every test is one of its tests, with the
/// plan's reference radius.
pub fn check_plan(set: &TraceSet, manifest: &Path, plan: &TestPlan) -> Result<(), InputError> {
    if set.plan != plan.name {
        return Err(InputError::new(
            manifest,
            format!(
                "plan: the traces follow plan \"{}\", but the plan used is \"{}\"",
                set.plan, plan.name
            ),
        ));
    }
    if (set.radius_mm - plan.radius_mm).abs() > 1e-9 {
        return Err(InputError::new(
            manifest,
            format!(
                "radius_mm: the traces were measured at {} mm, the plan's radius is {} mm",
                set.radius_mm, plan.radius_mm
            ),
        ));
    }
    let names = plan.test_names();
    for (i, t) in set.traces.iter().enumerate() {
        if !names.contains(&t.test) {
            return Err(unknown_test(manifest, i, t, &names, &plan.name));
        }
    }
    Ok(())
}

fn unknown_test(manifest: &Path, i: usize, t: &Trace, names: &[String], plan: &str) -> InputError {
    InputError::new(
        manifest,
        format!(
            "traces[{i}]: test \"{}\" is not a test of plan \"{plan}\" ({})",
            t.test,
            names.join(", ")
        ),
    )
}

/// Reads a trace folder and checks it against `machine` (from a file when `machine_given`, else
/// the built-in) and a plan: `plan` when given, else the built-in plan when the manifest names
/// it. A folder that names a plan of its own and is read without `plan` has its test names
/// unchecked (the manifest itself carries every test's centre, orientation and tool).
pub fn read_checked(
    path: &Path,
    machine: &Machine,
    machine_given: bool,
    plan: Option<&TestPlan>,
) -> Result<TraceSet, InputError> {
    let set = crate::measurement::traces::read_trace_set(path)?;
    let manifest = crate::measurement::traces::manifest_path(path);
    check_machine(&set, &manifest, machine, machine_given)?;
    let builtin;
    let plan = match plan {
        Some(p) => Some(p),
        None => {
            builtin = TestPlan::builtin();
            (set.plan == builtin.name).then_some(&builtin)
        }
    };
    if let Some(plan) = plan {
        check_plan(&set, &manifest, plan)?;
    }
    Ok(set)
}
