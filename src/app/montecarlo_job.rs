//! The Monte Carlo tab's runs, computed off the UI thread on the shown study's machine, plan
//! and scenario; the window is woken when they are done.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError, channel};

use super::HexacalApp;
use crate::study::montecarlo::{MonteCarlo, monte_carlo};

/// A Monte Carlo being computed: its outcome.
pub(super) type MonteCarloJob = Receiver<Result<MonteCarlo, String>>;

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
        let ctx = self.worker.context();
        let (sender, receiver) = channel();
        std::thread::spawn(move || {
            let result = monte_carlo(&machine, &plan, &scenario, runs, 1, &|_| {})
                .map_err(|e| e.to_string());
            let _ = sender.send(result);
            ctx.request_repaint();
        });
        self.status = format!("Monte Carlo: {runs} runs…");
        self.montecarlo_job = Some(receiver);
    }

    /// Takes the runs once they are done.
    pub(super) fn take_montecarlo_result(&mut self) {
        let Some(job) = &self.montecarlo_job else {
            return;
        };
        match job.try_recv() {
            Ok(Ok(mc)) => {
                self.status = format!("Monte Carlo: {} runs done", mc.runs.len());
                self.montecarlo = Some(Arc::new(mc));
                self.montecarlo_job = None;
            }
            Ok(Err(e)) => {
                self.error = Some(format!("Monte Carlo: {e}"));
                self.montecarlo_job = None;
            }
            Err(TryRecvError::Empty) => {}
            Err(TryRecvError::Disconnected) => {
                self.error = Some("Monte Carlo: the runs stopped".into());
                self.montecarlo_job = None;
            }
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
