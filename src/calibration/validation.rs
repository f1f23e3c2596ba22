//! Leave-one-test-out validation: for each test, the identification made from every other test
//! predicts the held-out test's traces, and the prediction error is reported. The fit residual
//! only says how well the model explains the data it was fitted to; the held-out error says
//! how it will do on a measurement it has not seen, which is what the machine will run.

use rayon::prelude::*;
use serde::Serialize;

use crate::calibration::problem::{CalibrationError, Problem};
use crate::calibration::solver::{SolverOptions, identify};
use crate::measurement::traces::TraceSet;
use crate::model::Machine;

/// One held-out test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldOut {
    /// The test left out.
    pub test: String,
    /// Rank of the identification without it.
    pub rank: usize,
    /// RMS of (measured − predicted) over the held-out traces, µm.
    pub rms_um: f64,
    /// Largest |measured − predicted| there, µm.
    pub max_um: f64,
    /// Samples held out.
    pub samples: usize,
    /// Why the test could not be validated (the others alone could not be identified, or the
    /// model could not predict it), instead of the figures.
    pub failed: Option<String>,
}

/// The validation of one identification.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Validation {
    /// Per test, in the order the traces first name them.
    pub tests: Vec<HeldOut>,
    /// RMS over every held-out sample of the tests that could be validated, µm.
    pub rms_um: f64,
}

/// Leaves each test of `set` out in turn, identifies from the rest with `options`, and
/// predicts the test with the result.
pub fn leave_one_test_out(
    machine: &Machine,
    set: &TraceSet,
    options: &SolverOptions,
) -> Validation {
    let mut names: Vec<String> = Vec::new();
    for t in &set.traces {
        if !names.contains(&t.test) {
            names.push(t.test.clone());
        }
    }
    let options = SolverOptions {
        record_traces: false,
        ..options.clone()
    };
    let tests: Vec<HeldOut> = names
        .par_iter()
        .map(|name| {
            let split = |keep: bool| TraceSet {
                traces: set
                    .traces
                    .iter()
                    .filter(|t| (t.test == *name) != keep)
                    .cloned()
                    .collect(),
                ..set.clone_empty()
            };
            let (rest, held) = (split(true), split(false));
            let samples = held.sample_count();
            let run = || -> Result<(usize, f64, f64), CalibrationError> {
                let id = identify(&Problem::new(machine, &rest)?, machine, &options)?;
                let e =
                    Problem::new(machine, &held)?.evaluate(&id.params.to_vector(), None, false)?;
                let rms = (e.residual_sq / e.samples.max(1) as f64).sqrt() * 1e3;
                Ok((id.observability.rank, rms, e.residual_max * 1e3))
            };
            match run() {
                Ok((rank, rms_um, max_um)) => HeldOut {
                    test: name.clone(),
                    rank,
                    rms_um,
                    max_um,
                    samples,
                    failed: None,
                },
                Err(e) => HeldOut {
                    test: name.clone(),
                    rank: 0,
                    rms_um: f64::NAN,
                    max_um: f64::NAN,
                    samples,
                    failed: Some(e.to_string()),
                },
            }
        })
        .collect();
    let (sq, n) = tests
        .iter()
        .filter(|t| t.failed.is_none())
        .fold((0.0, 0usize), |(sq, n), t| {
            (sq + t.rms_um * t.rms_um * t.samples as f64, n + t.samples)
        });
    Validation {
        tests,
        rms_um: if n > 0 {
            (sq / n as f64).sqrt()
        } else {
            f64::NAN
        },
    }
}
