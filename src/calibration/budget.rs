//! The identification's uncertainty budget: what is known of the measurement's errors. A
//! test's set-up errors (the fixed ball's seating in its bore or its shift under the spindle,
//! the moving ball's offset) are the same for every sample of that test, the bar's length error
//! the same for every reading, and the platform joints' errors ΔP the same for the whole
//! measurement: they do not average out. The measured deviations' covariance is therefore
//!
//! `Σ = σₙ²·I + Σ_t B_t S_t B_tᵀ + σ_ℓ²·11ᵀ + σ_P²·A_P A_Pᵀ`
//!
//! (`B_t` a test's samples' sensitivity to its set-up, `A_P = ∂R/∂ΔP`). The identification
//! weighs its samples by it and states the sandwich covariance of its estimate under it, one
//! term a source ([`crate::calibration::weighting`]); the sums come from
//! [`crate::calibration::setup`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::measurement::plan::TestPlan;
use crate::model::Machine;

/// The residual is "much larger" than the budget explains beyond this χ²/dof (its σ twice).
pub const CHI2_WARNING: f64 = 4.0;

/// What an identification is told of its measurement's errors, σ in µm (`None`: not known).
/// They live where the user knows them: the holders' repeatability and the set-up's in the
/// plan, the platform joints' in the machine file. The bar's white noise is estimated from
/// the readings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorSources {
    /// Per holder: the mean distance by which the fixed ball misses its place in a bore.
    pub holder_repeatability_um: BTreeMap<String, f64>,
    /// The bar's calibrated length.
    pub bar_length_um: Option<f64>,
    /// A measured and removed set-up error (the moving ball's offset; Conv-B's ball shift).
    pub measured_setup_um: Option<f64>,
    /// Conv-A's unmeasured shift of a ball set under the spindle.
    pub conv_a_ball_shift_um: Option<f64>,
    /// Conv-A's unmeasured moving-ball offset.
    pub conv_a_moving_ball_offset_um: Option<f64>,
    /// Each component of the platform joints' errors ΔP.
    pub platform_joints_um: Option<f64>,
}

impl ErrorSources {
    /// The sources a plan and a machine file state.
    pub fn of(plan: &TestPlan, machine: &Machine) -> Self {
        let u = &plan.uncertainty;
        Self {
            holder_repeatability_um: plan
                .jig
                .holders
                .iter()
                .filter_map(|(name, h)| Some((name.clone(), h.repeatability_um?)))
                .collect(),
            bar_length_um: u.bar_length_um,
            measured_setup_um: u.measured_setup_um,
            conv_a_ball_shift_um: u.conv_a_ball_shift_um,
            conv_a_moving_ball_offset_um: u.conv_a_moving_ball_offset_um,
            platform_joints_um: machine.platform_joint_sigma_um,
        }
    }

    /// The sources for traces whose manifest names the plan `traces_plan`: `plan`'s when one
    /// is given, else the built-in plan's when the traces name it, else only the machine
    /// file's (the plan's terms are then missing, and the σ a lower bound that says so).
    pub fn for_traces(plan: Option<&TestPlan>, traces_plan: &str, machine: &Machine) -> Self {
        match plan {
            Some(p) => Self::of(p, machine),
            None => {
                let builtin = TestPlan::builtin();
                if traces_plan == builtin.name {
                    Self::of(&builtin, machine)
                } else {
                    Self {
                        platform_joints_um: machine.platform_joint_sigma_um,
                        ..Self::default()
                    }
                }
            }
        }
    }
}

/// One source's part of the parameters' uncertainty.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceTerm {
    /// What it is.
    pub source: String,
    /// Its σ as given (or estimated, for the reading noise), µm; for the fixed ball, the
    /// largest of its holders' σ per axis.
    pub sigma_um: f64,
    /// Each parameter's σ from this source alone, µm.
    pub std_um: Vec<f64>,
}

/// The names of the sources, as reports show them.
pub mod source {
    /// White noise of the readings (estimated from them).
    pub const NOISE: &str = "reading noise";
    /// The fixed ball's seating in its bore, or its shift under the spindle.
    pub const FIXED_BALL: &str = "fixed ball";
    /// The moving ball's offset from the spindle axis.
    pub const MOVING_BALL: &str = "moving ball";
    /// The bar's calibrated length.
    pub const BAR_LENGTH: &str = "bar length";
    /// The platform joints' errors ΔP (not identified).
    pub const PLATFORM_JOINTS: &str = "platform joints ΔP";
}
