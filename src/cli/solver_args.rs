//! The identification's settings, as every command that identifies takes them.

use anyhow::{Result, bail};
use clap::Args;

use hexacal::calibration::{SolverOptions, Weighting};
use hexacal::model::params::ParamSet;

/// Identification settings.
#[derive(Args, Clone)]
pub struct SolverArgs {
    /// Parameters to identify: `all`, names (`dQ2.y`), patterns (`dL*`, `dQ*.z`), `-` removes.
    #[arg(long, default_value = "all", value_name = "SPEC")]
    free: String,
    /// Use Levenberg–Marquardt damping instead of plain Gauss–Newton.
    #[arg(long)]
    lm: bool,
    /// Singular values below this fraction of the largest are blind directions.
    #[arg(long, default_value_t = 1e-6, value_name = "RATIO")]
    rank_threshold: f64,
    /// Iteration limit.
    #[arg(long, default_value_t = 20, value_name = "N")]
    max_iterations: usize,
    /// How the samples weigh: `generalised` by the uncertainty budget (a test's set-up errors
    /// weigh as what they are; the nearer estimate), or `ordinary`, every sample alike.
    #[arg(long, default_value = "generalised", value_parser = ["generalised", "ordinary"])]
    weighting: String,
}

impl SolverArgs {
    pub fn options(&self) -> Result<SolverOptions> {
        let free = ParamSet::parse(&self.free).map_err(|e| anyhow::anyhow!("--free: {e}"))?;
        if !(self.rank_threshold > 0.0 && self.rank_threshold < 1.0) {
            bail!(
                "--rank-threshold: expected a ratio between 0 and 1, found {}",
                self.rank_threshold
            );
        }
        Ok(SolverOptions {
            free,
            damping: if self.lm { 1e-3 } else { 0.0 },
            rank_threshold: self.rank_threshold,
            max_iterations: self.max_iterations,
            weighting: if self.weighting == "ordinary" {
                Weighting::Ordinary
            } else {
                Weighting::Generalised
            },
            ..SolverOptions::default()
        })
    }
}
