//! The study recomputed off the UI thread: the newest request wins, and a failure leaves the
//! study on screen as it was.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

use crate::study::{Study, StudyInputs, compute_study_after};

/// A study, the inputs it was computed from and its computing time (ms); or why it failed.
pub(crate) type Outcome = Result<(Study, StudyInputs, f64), String>;

/// What a study is computed from, and the study it may take over from.
type Request = (StudyInputs, Option<Arc<Study>>);

/// One computation at a time, off the UI thread. Requests made while one runs are coalesced:
/// only the newest waits, and starts when the running one ends (a drag of a value asks many
/// times a second; each study would otherwise compete with the next for the cores). Every
/// answer is shown as it arrives, so the views follow the edit.
pub struct Worker {
    ctx: egui::Context,
    sender: Sender<(u64, Outcome)>,
    receiver: Receiver<(u64, Outcome)>,
    /// Number of the newest request.
    generation: u64,
    /// Whether a computation is running.
    running: bool,
    /// The newest request made while one was running.
    queued: Option<(u64, Request)>,
    /// When the newest request was made.
    submitted: Instant,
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
            running: false,
            queued: None,
            submitted: Instant::now(),
        }
    }

    /// The context it wakes.
    pub fn context(&self) -> egui::Context {
        self.ctx.clone()
    }

    /// Asks for a study of `inputs`: started now, or as soon as the running one ends. What
    /// `previous` prepared is taken over where it serves (a what-if edit of the study shown).
    pub fn submit(&mut self, inputs: StudyInputs, previous: Option<Arc<Study>>) {
        self.generation += 1;
        self.submitted = Instant::now();
        if self.running {
            self.queued = Some((self.generation, (inputs, previous)));
        } else {
            self.start(self.generation, (inputs, previous));
        }
    }

    fn start(&mut self, generation: u64, (inputs, previous): Request) {
        self.running = true;
        let sender = self.sender.clone();
        let ctx = self.ctx.clone();
        // On the study's thread pool itself, so that no other thread (one at the window's
        // priority, say) stands between its parallel parts.
        rayon::spawn(move || {
            let started = Instant::now();
            // A panic in a pool job would end the process: it becomes an error the UI shows,
            // and the study shown stays.
            let computed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                compute_study_after(&inputs, previous.as_deref()).map_err(|e| e.to_string())
            }))
            .unwrap_or_else(|_| Err("the study could not be computed (internal error)".into()));
            let outcome = computed.map(|s| (s, inputs, started.elapsed().as_secs_f64() * 1e3));
            let _ = sender.send((generation, outcome));
            ctx.request_repaint();
        });
    }

    /// When the newest request was made.
    pub fn submitted(&self) -> Instant {
        self.submitted
    }

    /// Whether a request is running or waiting.
    pub fn busy(&self) -> bool {
        self.running || self.queued.is_some()
    }

    /// Number of the newest request (it changes with every [`Self::submit`]).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The answer that arrived since the last call, if any; the waiting request, if any, is
    /// started then. A failure is returned only for the newest request (an older one's is
    /// overtaken by the request after it).
    pub fn poll(&mut self) -> Option<Outcome> {
        self.collect(None)
    }

    /// As [`Self::poll`], but waits up to `timeout` for the running request's answer.
    pub fn wait(&mut self, timeout: Duration) -> Option<Outcome> {
        self.collect(Some(timeout))
    }

    fn collect(&mut self, timeout: Option<Duration>) -> Option<Outcome> {
        let mut first = match timeout {
            Some(t) if self.running => self.receiver.recv_timeout(t).ok(),
            _ => None,
        };
        let mut answer = None;
        while let Some((generation, outcome)) =
            first.take().or_else(|| self.receiver.try_recv().ok())
        {
            self.running = false;
            if outcome.is_ok() || generation == self.generation {
                answer = Some(outcome);
            }
        }
        if !self.running
            && let Some((generation, request)) = self.queued.take()
        {
            self.start(generation, request);
        }
        answer
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement::Scenario;

    fn wait_for(worker: &mut Worker) -> Outcome {
        let started = Instant::now();
        loop {
            if let Some(outcome) = worker.poll() {
                return outcome;
            }
            assert!(started.elapsed().as_secs() < 120, "no answer");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    #[test]
    fn requests_made_while_one_runs_are_coalesced_into_the_newest() {
        let mut worker = Worker::new(egui::Context::default());
        let with_seed = |seed| {
            let mut scenario = Scenario::builtin();
            scenario.seed = seed;
            StudyInputs {
                scenario_override: Some(scenario),
                ..StudyInputs::default()
            }
        };
        worker.submit(with_seed(1), None);
        // Three more while the first runs: only the last is computed after it.
        worker.submit(with_seed(2), None);
        worker.submit(with_seed(3), None);
        worker.submit(with_seed(4), None);
        assert!(worker.busy());
        let first = wait_for(&mut worker).expect("study");
        assert_eq!(first.0.scenario.seed, 1);
        let second = wait_for(&mut worker).expect("study");
        assert_eq!(second.0.scenario.seed, 4);
        assert!(!worker.busy());
    }

    #[test]
    fn wait_returns_the_answer_once_it_arrives_and_nothing_when_idle() {
        let mut worker = Worker::new(egui::Context::default());
        // Nothing asked: no wait, no answer.
        let started = Instant::now();
        assert!(worker.wait(Duration::from_secs(5)).is_none());
        assert!(started.elapsed() < Duration::from_secs(1));
        worker.submit(StudyInputs::default(), None);
        let generation = worker.generation();
        let answer = worker.wait(Duration::from_secs(120)).expect("an answer");
        assert!(answer.is_ok());
        assert!(!worker.busy());
        assert_eq!(worker.generation(), generation);
    }
}
