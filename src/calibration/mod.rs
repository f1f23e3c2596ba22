//! Calibration: exact sensitivities, rank analysis with named blind directions, and the
//! Gauss–Newton / Levenberg–Marquardt identification with its iteration history.

pub mod budget;
pub mod centre;
pub mod coverage;
mod groups;
mod linear;
pub mod normal;
pub mod observability;
mod pass;
mod prepared;
pub mod problem;
mod remeasure;
pub mod residual;
pub mod sensitivity;
mod setup;
pub mod solver;
pub mod validation;
pub mod weighting;

pub use budget::{ErrorSources, SourceTerm};
pub use coverage::ErrorCheck;
pub use observability::{BlindDirection, Observability};
pub use problem::{CalibrationError, Problem, TraceFit};
pub use solver::{
    Identification, IterationRecord, SolverOptions, Start, Uncertainty, identify, identify_reusing,
};
pub use validation::{
    HeldOut, LastPass, Validation, identify_keeping_last_pass, identify_validated,
    leave_one_test_out, validate,
};
pub use weighting::Weighting;
