//! Work the app runs off the UI thread (a report, a Monte Carlo): its outcome arrives on a
//! channel, and the window is woken when it has.

use std::sync::mpsc::{Receiver, TryRecvError, channel};

/// One piece of work under way.
pub(super) struct Job<T>(Receiver<Result<T, String>>);

impl<T: Send + 'static> Job<T> {
    /// Runs `work` on a thread of its own; `ctx` is repainted when it is done.
    pub(super) fn spawn(
        ctx: egui::Context,
        work: impl FnOnce() -> Result<T, String> + Send + 'static,
    ) -> Self {
        let (sender, receiver) = channel();
        let run = move || {
            let _ = sender.send(work());
            ctx.request_repaint();
        };
        // A page has no threads to spawn: there the work runs on its own thread, now.
        #[cfg(not(target_arch = "wasm32"))]
        std::thread::spawn(run);
        #[cfg(target_arch = "wasm32")]
        run();
        Self(receiver)
    }

    /// Its outcome once it is done (a thread that ended without one is an error), `None` while
    /// it runs.
    pub(super) fn poll(&self) -> Option<Result<T, String>> {
        match self.0.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err("the work stopped before its end".into())),
        }
    }
}
