//! The file dialogs behind every Open and Save of the Files section: egui's own (the crate
//! `egui_file`), drawn in the window like the rest of the UI, so that they work the same on
//! every platform, under Xvfb and in the test harness. One dialog is open at a time; its choice
//! becomes a command.

use std::path::{Path, PathBuf};

use egui_file::FileDialog;

use super::{Command, HexacalApp};

/// What the open dialog is choosing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DialogPurpose {
    /// One of the Files fields: 0 machine, 1 plan, 2 scenario, 3 traces (a folder).
    Open(usize),
    /// Where to save the scenario.
    SaveScenario,
    /// Where to write the HTML report.
    ExportReport,
    /// Where to save the designed plan.
    SavePlan,
    /// The certificate's fields and tolerances for the report (TOML).
    Certificate,
}

/// The open dialog and what it is for.
pub struct OpenDialog {
    dialog: FileDialog,
    purpose: DialogPurpose,
}

/// The folder a dialog starts in: the field's file's folder, else the working folder.
fn start_folder(current: &str) -> PathBuf {
    let p = Path::new(current.trim());
    let dir = if p.is_dir() { Some(p) } else { p.parent() };
    dir.filter(|d| !d.as_os_str().is_empty() && d.is_dir())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

impl HexacalApp {
    /// Opens the dialog for `purpose`.
    pub(super) fn open_dialog(&mut self, purpose: DialogPurpose) {
        let mut dialog = match purpose {
            DialogPurpose::Open(3) => FileDialog::select_folder()
                .title("Open a measurement folder (traces or raw captures)")
                .initial_path(start_folder(&self.paths[3])),
            DialogPurpose::Open(slot) => FileDialog::open_file()
                .title(["Open a machine file", "Open a test plan", "Open a scenario"][slot.min(2)])
                .initial_path(start_folder(&self.paths[slot.min(3)])),
            DialogPurpose::SaveScenario => FileDialog::save_file()
                .title("Save the scenario")
                .default_filename(format!(
                    "hexacal-scenario-{}.toml",
                    self.study.scenario.seed
                ))
                .initial_path(PathBuf::from(".")),
            DialogPurpose::SavePlan => FileDialog::save_file()
                .title("Save the designed plan (TOML)")
                .default_filename("hexacal-plan-designed.toml".to_string())
                .initial_path(start_folder(&self.paths[1])),
            DialogPurpose::Certificate => FileDialog::open_file()
                .title("Open the report's certificate fields and tolerances (TOML)")
                .initial_path(start_folder(&self.paths[3])),
            DialogPurpose::ExportReport => FileDialog::save_file()
                .title("Export the calibration report (HTML)")
                .default_filename(format!("hexacal-report-{}.html", self.study.machine.name))
                // Beside the measurement, where there is one.
                .initial_path(start_folder(&self.paths[3])),
        }
        // Not "Open": the Files section has a button of that name.
        .open_button_text("Choose".into())
        .save_button_text("Save here".into())
        .id(egui::Id::unique("hexacal-file-dialog"));
        dialog.open();
        self.dialog = Some(OpenDialog { dialog, purpose });
    }

    /// Shows the open dialog, if any; its choice becomes a command.
    pub(super) fn show_dialog(&mut self, ctx: &egui::Context) {
        let Some(open) = &mut self.dialog else {
            return;
        };
        open.dialog.show(ctx);
        if open.dialog.selected() {
            let path = open.dialog.path().map(Path::to_path_buf);
            let purpose = open.purpose;
            self.dialog = None;
            if let Some(path) = path {
                match purpose {
                    DialogPurpose::Open(slot) => {
                        self.paths[slot.min(3)] = path.display().to_string();
                        self.push(Command::OpenFiles);
                    }
                    DialogPurpose::SaveScenario => self.push(Command::SaveScenarioTo(path)),
                    DialogPurpose::ExportReport => self.push(Command::ExportReportTo(path)),
                    DialogPurpose::SavePlan => self.push(Command::SavePlanTo(path)),
                    DialogPurpose::Certificate => self.load_report_meta(&path),
                }
            }
        } else if !open.dialog.visible() {
            self.dialog = None;
        }
    }
}
