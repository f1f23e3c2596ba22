//! How new studies reach the screen: the worker's answers, the wait for the study a pass asked
//! for, and the files opened or dropped on the window.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use super::{HexacalApp, worker};

impl HexacalApp {
    pub(super) fn take_worker_result(&mut self, ctx: &egui::Context) {
        if let Some(result) = self.worker.poll() {
            self.accept(result, ctx);
        }
    }

    /// Puts a worker's answer on screen.
    fn accept(&mut self, result: worker::Outcome, ctx: &egui::Context) {
        match result {
            Ok((study, inputs, ms)) => {
                self.study = Arc::new(study);
                self.inputs = inputs;
                self.error = None;
                self.status = format!("study recomputed in {ms:.0} ms");
                self.update_pending = Some((self.worker.submitted(), ms));
                let still_after = self.options.still_after.unwrap_or(super::STILL_AFTER);
                self.preview_until = Some(Instant::now() + still_after);
                // Draw it now, and the next frame straight after, which ends the timing.
                ctx.request_repaint();
                if self.inputs.scenario_override.is_none() {
                    self.scenario_edit = None;
                }
                if self.study.plan.resolve(&self.view.test).is_none()
                    && let Some(first) = self.study.plan.tests.first()
                {
                    self.view.test = first.name.clone();
                }
            }
            // The study shown stays as it was.
            Err(e) => self.error = Some(e),
        }
    }

    /// When this pass asked for a study (an edit, a file) and frames wait for studies: waits
    /// for it (up to [`AppOptions::study_wait`]) and, when it came, has egui discard this
    /// pass and lay out the next with it, so the frame that is drawn already shows it. On a
    /// software rasteriser drawing the pass as it is would cost as much as the frame that
    /// shows the study, and come between the study and that frame (the drawing waits for the
    /// study anyway, see [`run`]); the wait costs nothing a frame would not.
    pub(super) fn show_asked_study_now(&mut self, ctx: &egui::Context, generation_before: u64) {
        let Some(limit) = self.options.study_wait else {
            return;
        };
        // Only the first pass of a frame may be discarded (egui runs at most two).
        if self.worker.generation() == generation_before || ctx.current_pass_index() > 0 {
            return;
        }
        if let Some(result) = self.worker.wait(limit) {
            self.accept(result, ctx);
            ctx.request_discard("the study this pass asked for has arrived");
        }
    }

    pub(super) fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for path in dropped {
            // A folder of traces or captures is a measurement; a file says what it is by its
            // own fields.
            let slot = if crate::measurement::folder::is_measurement(&path) {
                3
            } else {
                let text = crate::input::read_text(&path).unwrap_or_default();
                if text.contains("base_joints_mm") {
                    0
                } else if text.contains("[[tests]]") {
                    1
                } else {
                    2
                }
            };
            self.paths[slot] = path.display().to_string();
            self.load_files();
        }
    }

    /// Recomputes with the files named in the fields; errors leave the current study.
    pub(super) fn load_files(&mut self) {
        let to_path = |s: &str| {
            let s = s.trim();
            (!s.is_empty()).then(|| PathBuf::from(s))
        };
        let mut inputs = self.inputs.clone();
        inputs.machine = to_path(&self.paths[0]);
        inputs.plan = to_path(&self.paths[1]);
        inputs.scenario = to_path(&self.paths[2]);
        inputs.traces = to_path(&self.paths[3]);
        inputs.scenario_override = None;
        self.worker.submit(inputs, Some(self.study.clone()));
    }
}
