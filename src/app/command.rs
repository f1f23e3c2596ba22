//! What the UI asks the app to do. Panels, tabs and keys push commands while the frame is laid
//! out; [`HexacalApp::apply_commands`] runs them at the end of the pass, so that no widget
//! changes the study or the selection under another one drawn later in the same pass.

// The browser has no `std::time::Instant`; `web_time` is it on the desktop.
use web_time::Instant;

use super::{HexacalApp, OrbitCamera, viewport};
use crate::measurement::{Scenario, Scheme};
use crate::scene::IterationSel;
use crate::study::StudyInputs;

/// One request from the UI.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Move the iteration by this many steps (clamped).
    StepIteration(i64),
    /// Show this iteration.
    SetIteration(IterationSel),
    /// Move the test selection by this many tests (wrapping round).
    StepTest(i64),
    /// Select (and frame) a test.
    SelectTest(String),
    /// Select a scheme.
    SelectScheme(Scheme),
    /// Start or pause playing the iterations.
    TogglePlay,
    /// Start or stop the demo.
    ToggleDemo,
    /// Frame the selected test.
    Frame,
    /// Save the 3D view as a PNG.
    SaveSnapshot,
    /// Recompute with the files named in the Files fields.
    OpenFiles,
    /// Recompute on the built-in machine, plan and scenario.
    BuiltIns,
    /// Choose where to save the study's scenario.
    SaveScenario,
    /// Save the study's scenario to this file.
    SaveScenarioTo(std::path::PathBuf),
    /// Choose where to write the HTML report.
    ExportReport,
    /// Write the HTML report of the study shown to this file.
    ExportReportTo(std::path::PathBuf),
    /// Save the designed plan to this file.
    SavePlanTo(std::path::PathBuf),
    /// Open a file dialog.
    OpenDialog(super::dialogs::DialogPurpose),
    /// Recompute with an edited scenario.
    WhatIf(Box<Scenario>),
    /// Undo every what-if edit: back to the scenario file.
    ResetWhatIf,
    /// Hide the error line.
    DismissError,
}

impl HexacalApp {
    /// Queues a command for the end of the pass.
    pub(super) fn push(&mut self, command: Command) {
        self.commands.push(command);
    }

    /// Runs the commands queued in this pass, in order.
    pub(super) fn apply_commands(&mut self) {
        for command in std::mem::take(&mut self.commands) {
            self.apply(command);
        }
    }

    fn apply(&mut self, command: Command) {
        match command {
            Command::StepIteration(d) => self.step_iteration(d),
            Command::SetIteration(i) => self.view.iteration = i,
            Command::StepTest(d) => self.step_test(d),
            Command::SelectTest(name) => self.select_test(&name),
            Command::SelectScheme(s) => self.select_scheme(s),
            Command::TogglePlay => {
                self.play.playing = !self.play.playing;
                if self.play.playing && self.iteration() == self.iterations() {
                    self.view.iteration = IterationSel::Index(0);
                }
                self.play.last_step = Instant::now();
            }
            Command::ToggleDemo => {
                if self.play.demo {
                    self.stop_demo();
                } else {
                    self.start_demo();
                }
            }
            Command::Frame => {
                self.camera =
                    OrbitCamera::framing(viewport::focus_of(&self.study, &self.view.test));
            }
            Command::SaveSnapshot => self.save_viewport_snapshot(),
            Command::OpenFiles => self.load_files(),
            Command::BuiltIns => {
                self.paths = Default::default();
                self.load_files();
            }
            Command::SaveScenario => self.open_dialog(super::dialogs::DialogPurpose::SaveScenario),
            Command::SaveScenarioTo(path) => super::panel::save_scenario(self, &path),
            Command::ExportReport => self.open_dialog(super::dialogs::DialogPurpose::ExportReport),
            Command::ExportReportTo(path) => self.export_report(path),
            Command::SavePlanTo(path) => self.save_design(&path),
            Command::OpenDialog(purpose) => self.open_dialog(purpose),
            Command::WhatIf(scenario) => {
                let inputs = StudyInputs {
                    scenario_override: Some(*scenario),
                    ..self.inputs.clone()
                };
                self.worker
                    .submit(inputs, Some(self.study.clone()), &self.schemes_shown());
            }
            Command::ResetWhatIf => {
                self.scenario_edit = None;
                let inputs = StudyInputs {
                    scenario_override: None,
                    ..self.inputs.clone()
                };
                self.worker
                    .submit(inputs, Some(self.study.clone()), &self.schemes_shown());
            }
            Command::DismissError => self.error = None,
        }
    }
}
