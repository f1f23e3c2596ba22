//! The study recomputed off the UI thread: the newest request wins, and a failure leaves the
//! study on screen as it was. A request may ask for some schemes first (those the views show):
//! the rest of that study is computed when the app says its frame is drawn, and given up as
//! soon as a newer request comes.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

// The browser has no `std::time::Instant`; `web_time` is it on the desktop.
use web_time::Instant;

use crate::measurement::Scheme;
use crate::study::progress::Progress;
use crate::study::{Study, StudyInputs, compute_schemes_reporting};

/// A study, the inputs it was computed from and its computing time (ms); or why it failed.
pub(crate) type Outcome = Result<(Study, StudyInputs, f64), String>;

/// What the worker answers.
pub(crate) enum Answer {
    /// The study asked for (perhaps of some schemes only, see [`Study::pending`]).
    Study(Box<Outcome>),
    /// `of` with its pending schemes computed, and the time that took (ms).
    Completed {
        of: Arc<Study>,
        study: Result<(Box<Study>, f64), String>,
    },
}

/// What a computation sends: a study asked for, or the completion of one (`None`: given up).
enum Message {
    Study(Box<Outcome>),
    Completed {
        id: u64,
        of: Arc<Study>,
        study: Result<Option<(Box<Study>, f64)>, String>,
    },
}

/// What a study is computed from, the study it may take over from, and the schemes wanted
/// first.
type Request = (StudyInputs, Option<Arc<Study>>, Vec<Scheme>);

/// One computation at a time, off the UI thread. Requests made while one runs are coalesced:
/// only the newest waits, and starts when the running one ends (a drag of a value asks many
/// times a second; each study would otherwise compete with the next for the cores). Every
/// answer is shown as it arrives, so the views follow the edit. The rest of a study of some
/// schemes is computed beside them, on a thread of its own that a request does not wait for.
pub struct Worker {
    ctx: egui::Context,
    sender: Sender<(u64, Message)>,
    receiver: Receiver<(u64, Message)>,
    /// Number of the newest request.
    generation: u64,
    /// Whether a request is being computed.
    running: bool,
    /// The completion running, if one is: its number, and the flag that gives it up.
    completion: Option<(u64, Arc<AtomicBool>)>,
    /// Number of the last completion started.
    completions: u64,
    /// The thread completions run on (made with the first one).
    completion_pool: Option<Arc<rayon::ThreadPool>>,
    /// The newest request made while one was running.
    queued: Option<(u64, Request)>,
    /// When the newest request was made.
    submitted: Instant,
    /// The running request's progress, with its number (a measured study reports its stages).
    progress: Arc<Mutex<Option<(u64, Progress)>>>,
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
            completion: None,
            completions: 0,
            completion_pool: None,
            queued: None,
            submitted: Instant::now(),
            progress: Arc::default(),
        }
    }

    /// The context it wakes.
    pub fn context(&self) -> egui::Context {
        self.ctx.clone()
    }

    /// Asks for a study of `inputs`, `schemes` first: started now, or as soon as the running
    /// request ends (a completion running is given up, not waited for). What `previous`
    /// prepared is taken over where it serves (a what-if edit of the study shown).
    pub fn submit(
        &mut self,
        inputs: StudyInputs,
        previous: Option<Arc<Study>>,
        schemes: &[Scheme],
    ) {
        self.generation += 1;
        self.submitted = Instant::now();
        if let Some((_, cancel)) = &self.completion {
            cancel.store(true, Ordering::Relaxed);
        }
        let request = (inputs, previous, schemes.to_vec());
        if self.running {
            self.queued = Some((self.generation, request));
        } else {
            self.start(self.generation, request);
        }
    }

    /// Computes the schemes `study` left pending, unless it is complete, a request is being
    /// computed or waits, or a completion runs: the answer is [`Answer::Completed`]. The
    /// completion has one thread, made by the window's thread and so of its scheduling
    /// class: a request made meanwhile takes the cores from it, and the window keeps one to
    /// draw and take the next edit. Giving it up takes effect between two of a scheme's steps.
    pub fn complete(&mut self, study: &Arc<Study>) {
        if study.is_complete() || self.running || self.queued.is_some() || self.completion.is_some()
        {
            return;
        }
        let pool = match &self.completion_pool {
            Some(p) => p.clone(),
            None => match rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(|_| "hexacal-completion".into())
                .build()
            {
                Ok(p) => self.completion_pool.insert(Arc::new(p)).clone(),
                // No thread to be had: the views wait for the schemes they show instead.
                Err(_) => return,
            },
        };
        self.completions += 1;
        let cancel = Arc::new(AtomicBool::new(false));
        self.completion = Some((self.completions, cancel.clone()));
        let (sender, ctx, id, generation, of) = (
            self.sender.clone(),
            self.ctx.clone(),
            self.completions,
            self.generation,
            study.clone(),
        );
        pool.spawn(move || {
            let started = Instant::now();
            let cancelled = || cancel.load(Ordering::Relaxed);
            let computed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                of.complete(&|_| {}, &cancelled).map_err(|e| e.to_string())
            }))
            .unwrap_or_else(|_| Err("the study could not be computed (internal error)".into()));
            let study =
                computed.map(|s| s.map(|s| (Box::new(s), started.elapsed().as_secs_f64() * 1e3)));
            let _ = sender.send((generation, Message::Completed { id, of, study }));
            ctx.request_repaint();
        });
    }

    fn start(&mut self, generation: u64, (inputs, previous, schemes): Request) {
        self.running = true;
        let sender = self.sender.clone();
        let ctx = self.ctx.clone();
        let slot = self.progress.clone();
        // On the study's thread pool itself, so that no other thread (one at the window's
        // priority, say) stands between its parallel parts.
        off_the_ui(move || {
            let started = Instant::now();
            // A panic in a pool job would end the process: it becomes an error the UI shows,
            // and the study shown stays.
            let computed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let report = |p: Progress| {
                    if let Ok(mut slot) = slot.lock() {
                        *slot = Some((generation, p));
                    }
                    ctx.request_repaint();
                };
                compute_schemes_reporting(&inputs, previous.as_deref(), &schemes, &report)
                    .map_err(|e| e.to_string())
            }))
            .unwrap_or_else(|_| Err("the study could not be computed (internal error)".into()));
            let outcome = computed.map(|s| (s, inputs, started.elapsed().as_secs_f64() * 1e3));
            let _ = sender.send((generation, Message::Study(Box::new(outcome))));
            ctx.request_repaint();
        });
    }

    /// When the newest request was made.
    pub fn submitted(&self) -> Instant {
        self.submitted
    }

    /// The progress the running request last reported, if it is the newest and reports any
    /// (a measured study does).
    pub fn progress(&self) -> Option<Progress> {
        if !self.running {
            return None;
        }
        let slot = self.progress.lock().ok()?;
        slot.as_ref()
            .filter(|(g, _)| *g == self.generation)
            .map(|(_, p)| p.clone())
    }

    /// Whether a request is running or waiting (a completion is not one).
    pub fn busy(&self) -> bool {
        self.running || self.queued.is_some()
    }

    /// Number of the newest request (it changes with every [`Self::submit`]).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The answer that arrived since the last call, if any; the waiting request, if any, is
    /// started then. A failure is returned only for the newest request (an older one's is
    /// overtaken by the request after it), a completion only if no request came after it.
    pub fn poll(&mut self) -> Option<Answer> {
        self.collect(None)
    }

    /// As [`Self::poll`], but waits up to `timeout` for the running computation's answer.
    pub fn wait(&mut self, timeout: Duration) -> Option<Answer> {
        self.collect(Some(timeout))
    }

    fn collect(&mut self, timeout: Option<Duration>) -> Option<Answer> {
        let deadline = timeout.map(|t| Instant::now() + t);
        loop {
            let message = match deadline {
                Some(d) if self.running || self.completion.is_some() => self
                    .receiver
                    .recv_timeout(d.saturating_duration_since(Instant::now()))
                    .ok(),
                _ => self.receiver.try_recv().ok(),
            };
            let (generation, message) = message?;
            let newest = generation == self.generation;
            let answer = match message {
                Message::Study(outcome) => {
                    self.running = false;
                    if let Some((generation, request)) = self.queued.take() {
                        self.start(generation, request);
                    }
                    (outcome.is_ok() || newest).then_some(Answer::Study(outcome))
                }
                Message::Completed { id, of, study } => {
                    if self.completion.as_ref().is_some_and(|(c, _)| *c == id) {
                        self.completion = None;
                    }
                    // Only a completion that no request came after (one given up says
                    // nothing).
                    match newest {
                        true => study
                            .transpose()
                            .map(|study| Answer::Completed { of, study }),
                        false => None,
                    }
                }
            };
            if answer.is_some() {
                return answer;
            }
        }
    }
}

/// Runs `work` on the study's thread pool; a page has no threads to spawn (its pool is the
/// page's own thread, which runs a spawned job only when it waits), so there it runs now.
fn off_the_ui(work: impl FnOnce() + Send + 'static) {
    #[cfg(not(target_arch = "wasm32"))]
    rayon::spawn(work);
    #[cfg(target_arch = "wasm32")]
    work();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement::Scenario;

    fn wait_for(worker: &mut Worker) -> Outcome {
        let started = Instant::now();
        loop {
            if let Some(Answer::Study(outcome)) = worker.poll() {
                return *outcome;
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
        worker.submit(with_seed(1), None, &Scheme::ALL);
        // Three more while the first runs: only the last is computed after it.
        worker.submit(with_seed(2), None, &Scheme::ALL);
        worker.submit(with_seed(3), None, &Scheme::ALL);
        worker.submit(with_seed(4), None, &Scheme::ALL);
        assert!(worker.busy());
        let first = wait_for(&mut worker).expect("study");
        assert_eq!(first.0.scenario.seed, 1);
        let second = wait_for(&mut worker).expect("study");
        assert_eq!(second.0.scenario.seed, 4);
        assert!(!worker.busy());
    }

    /// The built-in study with dL1 moved by `dl_mm`.
    fn edit(dl_mm: f64) -> StudyInputs {
        let mut scenario = Scenario::builtin();
        scenario.truth.dl_mm[0] += dl_mm;
        StudyInputs {
            scenario_override: Some(scenario),
            ..StudyInputs::default()
        }
    }

    #[test]
    fn a_study_of_the_schemes_shown_is_completed_when_asked_and_only_then() {
        let mut worker = Worker::new(egui::Context::default());
        worker.submit(edit(0.01), None, &[Scheme::Default]);
        let Answer::Study(outcome) = worker.wait(Duration::from_secs(120)).expect("an answer")
        else {
            panic!("the study asked for");
        };
        let (first, _, _) = outcome.expect("study");
        assert_eq!(
            first.pending(),
            [Scheme::ConvA, Scheme::ConvB, Scheme::Proposed]
        );
        // Nothing more comes until the app asks for the rest.
        assert!(worker.wait(Duration::from_millis(200)).is_none());
        let first = Arc::new(first);
        worker.complete(&first);
        assert!(
            !worker.busy(),
            "a completion is not a request the status waits on"
        );
        let Answer::Completed { of, study } =
            worker.wait(Duration::from_secs(120)).expect("an answer")
        else {
            panic!("the completion");
        };
        assert!(Arc::ptr_eq(&of, &first));
        let (done, _) = study.expect("completed");
        assert!(done.is_complete());
        assert_eq!(done.results.len(), Scheme::ALL.len());
        // A complete study has nothing to complete.
        worker.complete(&Arc::new(*done));
        assert!(worker.wait(Duration::from_millis(200)).is_none());
    }

    #[test]
    fn a_request_made_while_a_completion_runs_gives_it_up_and_is_answered() {
        let mut worker = Worker::new(egui::Context::default());
        worker.submit(edit(0.01), None, &[Scheme::Default]);
        let Some(Answer::Study(outcome)) = worker.wait(Duration::from_secs(120)) else {
            panic!("the study asked for");
        };
        let (first, _, _) = outcome.expect("study");
        let first = Arc::new(first);
        worker.complete(&first);
        worker.submit(edit(0.02), Some(first.clone()), &[Scheme::Default]);
        assert!(worker.busy());
        // The completion of the first edit is not shown: only the second edit's study is.
        let answer = worker.wait(Duration::from_secs(120)).expect("an answer");
        let Answer::Study(outcome) = answer else {
            panic!("the newer request's study, not the older one's completion");
        };
        let (second, _, _) = outcome.expect("study");
        assert!(
            (second.scenario.truth.dl_mm[0] - first.scenario.truth.dl_mm[0] - 0.01).abs() < 1e-12
        );
        assert!(!second.is_complete());
        assert!(worker.wait(Duration::from_millis(200)).is_none());
    }

    #[test]
    fn wait_returns_the_answer_once_it_arrives_and_nothing_when_idle() {
        let mut worker = Worker::new(egui::Context::default());
        // Nothing asked: no wait, no answer.
        let started = Instant::now();
        assert!(worker.wait(Duration::from_secs(5)).is_none());
        assert!(started.elapsed() < Duration::from_secs(1));
        worker.submit(StudyInputs::default(), None, &Scheme::ALL);
        let generation = worker.generation();
        let answer = worker.wait(Duration::from_secs(120)).expect("an answer");
        assert!(matches!(answer, Answer::Study(o) if o.is_ok()));
        assert!(!worker.busy());
        assert_eq!(worker.generation(), generation);
    }
}
