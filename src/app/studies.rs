//! How new studies reach the screen: the worker's answers, the wait for the study a pass asked
//! for, and the files opened (those dropped: `dropped.rs`).

use std::path::PathBuf;
use std::sync::Arc;
// The browser has no `std::time::Instant`; `web_time` is it on the desktop.
use web_time::Instant;

use super::{HexacalApp, worker};
use crate::measurement::Scheme;

impl HexacalApp {
    pub(super) fn take_worker_result(&mut self, ctx: &egui::Context) {
        if let Some(answer) = self.worker.poll() {
            self.accept(answer, ctx);
        }
    }

    /// Puts a worker's answer on screen.
    fn accept(&mut self, answer: worker::Answer, ctx: &egui::Context) {
        match answer {
            worker::Answer::Study(outcome) => self.accept_study(*outcome, ctx),
            worker::Answer::Completed { of, study } => {
                // Only the completion of the study shown (a newer one may have come since).
                if !Arc::ptr_eq(&of, &self.study) {
                    return;
                }
                match study {
                    Ok((study, ms)) => {
                        let before = self.study_key();
                        self.study = Arc::new(*study);
                        // What the views derived from the schemes shown stays as it is.
                        let after = self.study_key();
                        self.cache.carry_over(before, after, of.pending());
                        let total = self.worker.submitted().elapsed().as_secs_f64() * 1e3;
                        let line = format!(
                            "the other schemes computed in {ms:.0} ms, {total:.0} ms after the edit"
                        );
                        tracing::info!(target: "hexacal", "{line}");
                        self.status = format!("{}; every scheme after {total:.0} ms", self.status);
                        ctx.request_repaint();
                    }
                    Err(e) => {
                        self.completion_failed = Some(self.study_key());
                        self.error = Some(e);
                    }
                }
            }
        }
    }

    /// Starts computing the schemes the study shown left pending once the frame that shows
    /// it has been drawn and nothing else is asked for (see [`worker::Worker::complete`]). A
    /// completion that failed is not tried again for the same study.
    pub(super) fn complete_pending(&mut self) {
        if self.update_pending.is_none() && !self.completion_gave_up() {
            self.worker.complete(&self.study);
        }
    }

    /// Whether the completion of the study shown failed (it is not tried again).
    pub(super) fn completion_gave_up(&self) -> bool {
        self.completion_failed == Some(self.study_key())
    }

    /// Whether the window shows a scheme the study left pending.
    pub(super) fn shows_pending(&self) -> bool {
        let pending = self.study.pending();
        self.schemes_shown().iter().any(|s| pending.contains(s))
    }

    /// When the view shows a scheme the study left pending (a scheme or tab chosen just after
    /// an edit): waits for it (up to [`AppOptions::study_wait`], else [`super::STUDY_WAIT`])
    /// and has egui lay out the pass again with it, as [`Self::show_asked_study_now`] does.
    pub(super) fn complete_for_view(&mut self, ctx: &egui::Context) {
        if !self.shows_pending() || self.completion_gave_up() {
            return;
        }
        self.worker.complete(&self.study);
        if ctx.current_pass_index() > 0 {
            ctx.request_repaint();
            return;
        }
        let limit = self.options.study_wait.unwrap_or(super::STUDY_WAIT);
        if let Some(answer) = self.worker.wait(limit) {
            self.accept(answer, ctx);
            ctx.request_discard("the schemes this view shows have arrived");
        }
    }

    /// Puts a study the worker computed on screen.
    fn accept_study(&mut self, result: worker::Outcome, ctx: &egui::Context) {
        match result {
            Ok((study, inputs, ms)) => {
                self.study = Arc::new(study);
                self.inputs = inputs;
                self.error = None;
                self.status = match &self.study.measured {
                    Some(m) => format!("{} opened in {ms:.0} ms", m.source),
                    None => format!("study recomputed in {ms:.0} ms"),
                };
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
    /// Returns whether it did (the pass is then discarded).
    pub(super) fn show_asked_study_now(
        &mut self,
        ctx: &egui::Context,
        generation_before: u64,
    ) -> bool {
        let Some(limit) = self.options.study_wait else {
            return false;
        };
        // Only the first pass of a frame may be discarded (egui runs at most two).
        if self.worker.generation() == generation_before || ctx.current_pass_index() > 0 {
            return false;
        }
        let Some(answer) = self.worker.wait(limit) else {
            return false;
        };
        self.accept(answer, ctx);
        ctx.request_discard("the study this pass asked for has arrived");
        true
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
        // Files opened are a new study of every scheme (an edit computes what is shown first).
        self.worker
            .submit(inputs, Some(self.study.clone()), &Scheme::ALL);
    }

    /// Opens study files (as the Files section and drag and drop do): the study is recomputed
    /// off the UI thread, and kept as it is if a file is bad.
    pub fn open_files(
        &mut self,
        machine: Option<PathBuf>,
        plan: Option<PathBuf>,
        scenario: Option<PathBuf>,
    ) {
        self.paths = [
            path_text(&machine),
            path_text(&plan),
            path_text(&scenario),
            String::new(),
        ];
        self.load_files();
    }

    /// Sets one of the Files fields (0 machine, 1 plan, 2 scenario, 3 traces), as typing does.
    pub fn set_path_field(&mut self, slot: usize, text: &str) {
        if let Some(p) = self.paths.get_mut(slot) {
            *p = text.to_string();
        }
    }

    /// Opens a measurement folder (traces or raw captures) on the machine and plan of the
    /// Files fields, as the Files section, the dialog and drag and drop do.
    pub fn open_measurement(&mut self, folder: PathBuf) {
        self.paths[3] = folder.display().to_string();
        self.load_files();
    }
}

/// A path as the Files fields show it (empty: none).
pub(super) fn path_text(p: &Option<PathBuf>) -> String {
    p.as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default()
}
