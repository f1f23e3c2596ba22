//! Where a study comes from: the machine, plan and scenario files (the built-ins where none is
//! named), or a scenario edited in the app; and loading them into a computed [`Study`].

use std::path::PathBuf;

use crate::input::InputError;
use crate::measurement::{Scenario, Scheme, TestPlan};
use crate::model::Machine;
use crate::study::progress::{ProgressFn, report};
use crate::study::{Study, StudyError, StudyOptions};

/// The files of a study.
#[derive(Clone, Debug, Default)]
pub struct StudyInputs {
    /// Machine file (built-in when `None`).
    pub machine: Option<PathBuf>,
    /// Plan file.
    pub plan: Option<PathBuf>,
    /// Scenario file.
    pub scenario: Option<PathBuf>,
    /// A scenario edited in the UI, used instead of the file.
    pub scenario_override: Option<Scenario>,
    /// A measurement folder (traces or raw captures): the study is then of measured data.
    pub traces: Option<PathBuf>,
}

/// Why a study could not be loaded or computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    /// A file could not be read.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The study could not be computed.
    #[error(transparent)]
    Study(#[from] StudyError),
}

impl StudyInputs {
    /// The machine these inputs name.
    pub fn machine(&self) -> Result<Machine, InputError> {
        match &self.machine {
            Some(p) => Machine::load(p),
            None => Ok(Machine::builtin()),
        }
    }

    /// The plan these inputs name.
    pub fn plan(&self) -> Result<TestPlan, InputError> {
        match &self.plan {
            Some(p) => TestPlan::load(p),
            None => Ok(TestPlan::builtin()),
        }
    }

    /// The scenario these inputs name (the edited one first).
    pub fn scenario(&self) -> Result<Scenario, InputError> {
        if let Some(s) = &self.scenario_override {
            return Ok(s.clone());
        }
        match &self.scenario {
            Some(p) => Scenario::load(p),
            None => Ok(Scenario::builtin()),
        }
    }
}

/// Loads the inputs and runs the whole study (all four schemes, the evaluation).
pub fn compute_study(inputs: &StudyInputs) -> Result<Study, LoadError> {
    compute_study_after(inputs, None)
}

/// [`compute_study`], taking over what `previous` prepared where it serves (see
/// [`Study::run_after`]): what a what-if edit reruns.
pub fn compute_study_after(
    inputs: &StudyInputs,
    previous: Option<&Study>,
) -> Result<Study, LoadError> {
    compute_schemes_after(inputs, previous, &Scheme::ALL)
}

/// [`compute_study_after`] for `schemes` only where the study is simulated (see
/// [`Study::run_schemes_after`]); a measured study is computed whole.
pub fn compute_schemes_after(
    inputs: &StudyInputs,
    previous: Option<&Study>,
    schemes: &[Scheme],
) -> Result<Study, LoadError> {
    compute_schemes_reporting(inputs, previous, schemes, &|_| {})
}

/// [`compute_schemes_after`], telling `progress` each stage of a measured study (a simulated
/// one takes milliseconds and reports nothing).
pub fn compute_schemes_reporting(
    inputs: &StudyInputs,
    previous: Option<&Study>,
    schemes: &[Scheme],
    progress: ProgressFn<'_>,
) -> Result<Study, LoadError> {
    let machine = inputs.machine()?;
    let plan = inputs.plan()?;
    if let Some(dir) = &inputs.traces {
        report(
            progress,
            format!("reading {}", dir.display()),
            super::measured::STAGES[0],
        );
        let (set, _) = crate::measurement::folder::read_measurement(
            dir,
            &machine,
            inputs.machine.is_some(),
            inputs.plan.is_some().then_some(&plan),
        )?;
        let options = StudyOptions::standard(&plan);
        let source = format!("{} traces in {}", set.scheme.label(), dir.display());
        return Ok(Study::from_measured(
            machine, plan, set, source, &options, progress,
        )?);
    }
    let scenario = inputs.scenario()?;
    let options = StudyOptions::standard(&plan);
    Ok(Study::run_schemes_after(
        machine,
        plan,
        scenario,
        &options,
        &|_| {},
        previous,
        schemes,
    )?)
}
