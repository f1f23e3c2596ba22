//! Evaluation: circular-test metrics (Table III, ISO 230-4), the Section IV procedure, flatness
//! and parallelity (Fig. 7), and the paper's published values for comparison.

pub mod jig;
pub mod metrics;
pub mod paper;
pub mod section4;
pub mod workspace;

pub use jig::{Experiment, IterationSel, JigError, TraceView};
pub use metrics::{TraceMetrics, circle_metrics};
pub use paper::PaperTable3;
pub use section4::{
    FlatnessResult, ParallelityResult, PositionResult, SchemeEvaluation, evaluate_scheme,
};
