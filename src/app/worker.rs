//! The study recomputed off the UI thread: the newest request wins, and a failure leaves the
//! study on screen as it was.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Instant;

use crate::measurement::{Scenario, TestPlan};
use crate::model::Machine;
use crate::study::{Study, StudyOptions};

/// Where the study comes from.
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
}

impl StudyInputs {
    /// The scenario these inputs name (the edited one first).
    pub fn scenario(&self) -> Result<Scenario, String> {
        if let Some(s) = &self.scenario_override {
            return Ok(s.clone());
        }
        match &self.scenario {
            Some(p) => Scenario::load(p).map_err(|e| e.to_string()),
            None => Ok(Scenario::builtin()),
        }
    }
}

/// Loads the inputs and runs the whole study (all four schemes, the evaluation).
pub fn compute_study(inputs: &StudyInputs) -> Result<Study, String> {
    let machine = match &inputs.machine {
        Some(p) => Machine::load(p).map_err(|e| e.to_string())?,
        None => Machine::builtin(),
    };
    let plan = match &inputs.plan {
        Some(p) => TestPlan::load(p).map_err(|e| e.to_string())?,
        None => TestPlan::builtin(),
    };
    let scenario = inputs.scenario()?;
    let options = StudyOptions::standard(&plan);
    Study::run(machine, plan, scenario, &options, &|_| {}).map_err(|e| e.to_string())
}

type Outcome = Result<(Study, StudyInputs, f64), String>;

/// One background thread per request; only the newest request's answer is taken.
pub struct Worker {
    ctx: egui::Context,
    sender: Sender<(u64, Outcome)>,
    receiver: Receiver<(u64, Outcome)>,
    generation: u64,
    pending: bool,
}

impl Worker {
    /// A worker that wakes `ctx` when it has an answer.
    pub fn new(ctx: egui::Context) -> Self {
        let (sender, receiver) = channel();
        Self {
            ctx,
            sender,
            receiver,
            generation: 0,
            pending: false,
        }
    }

    /// Starts computing a study for `inputs`.
    pub fn submit(&mut self, inputs: StudyInputs) {
        self.generation += 1;
        self.pending = true;
        let generation = self.generation;
        let sender = self.sender.clone();
        let ctx = self.ctx.clone();
        std::thread::spawn(move || {
            let started = Instant::now();
            let outcome =
                compute_study(&inputs).map(|s| (s, inputs, started.elapsed().as_secs_f64() * 1e3));
            let _ = sender.send((generation, outcome));
            ctx.request_repaint();
        });
    }

    /// Whether a request is running.
    pub fn busy(&self) -> bool {
        self.pending
    }

    /// The newest request's answer, once.
    pub fn poll(&mut self) -> Option<Outcome> {
        let mut newest = None;
        while let Ok((generation, outcome)) = self.receiver.try_recv() {
            if generation == self.generation {
                newest = Some(outcome);
                self.pending = false;
            }
        }
        newest
    }
}
