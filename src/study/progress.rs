//! How far a long computation is (a measured study takes seconds): what it does now and the
//! fraction done, for a bar that a window or a terminal draws.

/// One report of progress.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// What is being done, in words.
    pub stage: String,
    /// The fraction done before it, 0–1.
    pub fraction: f32,
}

/// Where progress goes.
pub type ProgressFn<'a> = &'a (dyn Fn(Progress) + Sync);

/// Reports `stage`, `fraction` done.
pub fn report(progress: ProgressFn<'_>, stage: impl Into<String>, fraction: f32) {
    progress(Progress {
        stage: stage.into(),
        fraction,
    });
}
