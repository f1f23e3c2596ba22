//! The Monte Carlo tab's runs, computed off the UI thread on the shown study's machine, plan
//! and scenario; the window is woken when they are done.

use std::sync::Arc;

use super::HexacalApp;
use super::job::Job;
use crate::study::montecarlo::{MonteCarlo, monte_carlo};

impl HexacalApp {
    /// Starts `montecarlo_runs` runs (a second start waits for the first to end).
    pub(super) fn start_montecarlo(&mut self) {
        if self.montecarlo_job.is_some() {
            return;
        }
        let (machine, plan, scenario) = (
            self.study.machine.clone(),
            self.study.plan.clone(),
            self.study.scenario.clone(),
        );
        let runs = self.montecarlo_runs;
        let job = Job::spawn(self.worker.context(), move || {
            monte_carlo(&machine, &plan, &scenario, runs, 1, &|_| {}).map_err(|e| e.to_string())
        });
        self.status = format!("Monte Carlo: {runs} runs…");
        self.montecarlo_job = Some(job);
    }

    /// Takes the runs once they are done.
    pub(super) fn take_montecarlo_result(&mut self) {
        let Some(outcome) = self.montecarlo_job.as_ref().and_then(Job::poll) else {
            return;
        };
        self.montecarlo_job = None;
        match outcome {
            Ok(mc) => {
                self.status = format!("Monte Carlo: {} runs done", mc.runs.len());
                self.montecarlo = Some(Arc::new(mc));
            }
            Err(e) => self.error = Some(format!("Monte Carlo: {e}")),
        }
    }

    /// Shows these runs in the Monte Carlo tab (as `hexacal plot montecarlo` and the report do).
    pub fn set_montecarlo(&mut self, mc: Arc<MonteCarlo>) {
        self.montecarlo = Some(mc);
    }

    /// The runs shown, if any.
    pub fn montecarlo(&self) -> Option<&MonteCarlo> {
        self.montecarlo.as_deref()
    }
}
