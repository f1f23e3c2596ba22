//! The identification problem built from a trace set: per-sample commanded strut lengths and
//! measurements, and one pass that predicts every sample under a hypothesis K and accumulates
//! the normal equations (with the centre shift projected out for Conv-A).

use std::sync::Arc;

use nalgebra::{Rotation3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use crate::calibration::centre::{compensate_centre, project_centre_shift};
use crate::calibration::groups::{TraceGroup, group_traces};
pub use crate::calibration::normal::NormalMatrix;
pub use crate::calibration::pass::{Evaluation, LinearTrace, Prediction};
pub use crate::calibration::prepared::PreparedTrace;
use crate::calibration::prepared::measured_of;
use crate::calibration::remeasure::Source;
use crate::calibration::sensitivity::{radial_row_solved, tip_sensitivity};
use crate::measurement::ballbar::angle_deg_normalised;
use crate::measurement::plan::{Direction, circle_poses};
use crate::measurement::scheme::Scheme;
use crate::measurement::traces::TraceSet;
use crate::model::kinematics::{SolvedState, forward_with_state};
use crate::model::lu6::Inverse6;
use crate::model::params::ParamVector;
use crate::model::{KinematicParams, KinematicsError, Machine, Pose, STRUTS, StrutModel};

/// One trace's predicted deviations (mm) and sensitivity rows, sample by sample.
pub type TracePrediction = (Vec<f64>, Vec<ParamVector>);

/// Why the identification could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The model could not reach a sample.
    #[error("test {test} ({direction}) at {angle_deg:.1}°: {reason}")]
    Kinematics {
        /// Test name.
        test: String,
        /// `ccw` / `cw`.
        direction: &'static str,
        /// Sample angle.
        angle_deg: f64,
        /// Why.
        reason: KinematicsError,
    },
    /// Not enough data for the free parameters.
    #[error(
        "the traces hold {samples} samples for {free} free parameters: too few to identify anything; add tests"
    )]
    TooFewSamples {
        /// Samples available.
        samples: usize,
        /// Parameters to identify.
        free: usize,
    },
    /// The sensitivity matrix has no usable direction.
    #[error(
        "no parameter is observable from these tests (rank 0 of {free}): add tests at other positions and orientations"
    )]
    NothingObservable {
        /// Free parameters.
        free: usize,
    },
    /// No parameter was left free.
    #[error("no parameter is free: select at least one (e.g. `all`)")]
    NoFreeParameters,
    /// The normal equations cannot be solved in the observable subspace.
    #[error(
        "the normal equations cannot be solved in the observable subspace (condition number {condition_number:.1e}): the rank threshold lets in directions the data do not fix; raise --rank-threshold or free fewer parameters"
    )]
    Unsolvable {
        /// Of the sensitivity matrix in that subspace.
        condition_number: f64,
    },
    /// A Gauss–Newton step led to a model that cannot reach the data.
    #[error(
        "the identification diverged at iteration {iteration} (a step of {step_um:.1} µm): {reason}; the data do not determine these parameters well enough (try --lm, fewer free parameters with --free, or more tests)"
    )]
    Diverged {
        /// The iteration whose step diverged.
        iteration: usize,
        /// Its size, µm (∞-norm).
        step_um: f64,
        /// What the model could not do.
        reason: Box<CalibrationError>,
    },
    /// The scheme measures nothing.
    #[error("scheme {0} has no measurement to identify from")]
    NoMeasurement(Scheme),
}

/// The whole problem.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Measurement procedure.
    pub scheme: Scheme,
    /// Reference radius, mm.
    pub radius_mm: f64,
    /// Traces (shared by the problems remeasured from this one).
    pub(super) traces: Arc<Vec<PreparedTrace>>,
    /// Per trace, the measurement used in the fit, mm (for Conv-A with the centre shift
    /// removed): all that another measurement of the same traces changes.
    pub(super) measured: Vec<Vec<f64>>,
    /// The traces grouped by the poses they visit.
    pub(super) groups: Arc<Vec<TraceGroup>>,
    /// What it was prepared from, less the measured values (see [`Problem::remeasured`]).
    pub(super) source: Arc<Source>,
}

/// Per-trace prediction at one K.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceFit {
    /// Test name.
    pub test: String,
    /// Direction.
    pub direction: Direction,
    /// Measured deviation used in the fit, µm.
    pub measured_um: Vec<f32>,
    /// Model-predicted deviation, µm.
    pub predicted_um: Vec<f32>,
}

impl TraceFit {
    /// The fit of trace `t`, measured `measured_mm`, with the model's prediction
    /// `predicted_mm` of each sample.
    pub(super) fn of(
        t: &PreparedTrace,
        measured_mm: &[f64],
        predicted_mm: impl Iterator<Item = f64>,
    ) -> Self {
        Self {
            test: t.test.clone(),
            direction: t.direction,
            measured_um: measured_mm.iter().map(|m| (m * 1e3) as f32).collect(),
            predicted_um: predicted_mm.map(|p| (p * 1e3) as f32).collect(),
        }
    }
}

/// What one pass leaves for the next on one trace: each sample's solved pose and, when the
/// problem is small enough to keep them, the factorised Jacobian there.
#[derive(Clone, Debug, Default)]
pub struct TraceWarm {
    /// Solved pose per sample.
    pub poses: Vec<Pose>,
    /// Factorised Jacobian per sample (empty when not kept).
    pub factors: Vec<Option<Inverse6>>,
}

/// Factorisations are kept between passes up to this many samples (≈ 300 bytes each); beyond,
/// each sample starts from its predecessor's, which at the ball bar's 1 kHz is just as close.
pub(super) const FACTOR_CACHE_SAMPLES: usize = 200_000;

impl Problem {
    /// Prepares a trace set measured on `machine`.
    pub fn new(machine: &Machine, set: &TraceSet) -> Result<Self, CalibrationError> {
        if set.scheme == Scheme::Default {
            return Err(CalibrationError::NoMeasurement(set.scheme));
        }
        let radius = set.radius_mm;
        let (traces, measured): (Vec<PreparedTrace>, Vec<Vec<f64>>) = set
            .traces
            .par_iter()
            .map(|t| {
                let nominal = machine.geometry(t.tool_length_mm);
                let ctrl = StrutModel::new(machine, t.tool_length_mm, &set.controller);
                let theta: Vec<f64> = t.angles_deg.iter().map(|a| a.to_radians()).collect();
                let unit: Vec<[f64; 2]> = theta.iter().map(|th| [th.cos(), th.sin()]).collect();
                let abc = [t.orientation_deg[0], t.orientation_deg[1], 0.0];
                let circle = circle_poses(t.center_mm, abc, radius);
                let commanded = theta.iter().map(|&th| ctrl.command(&circle(th))).collect();
                let centre_pose = Pose::from_xyz_abc_deg(t.center_mm, abc);
                let measured_mm = measured_of(set.scheme, &unit, &t.deviation_um, radius);
                let prepared = PreparedTrace {
                    test: t.test.clone(),
                    direction: t.direction,
                    holder: t.holder.clone(),
                    nominal,
                    fixed_ball: Vector3::from(t.fixed_ball_mm),
                    strut_offsets_mm: machine.strut_offsets_mm,
                    theta,
                    unit,
                    commanded,
                    centre_commanded: ctrl.command(&centre_pose),
                    centre_pose,
                };
                (prepared, measured_mm)
            })
            .unzip();
        let groups = group_traces(&traces);
        Ok(Self {
            scheme: set.scheme,
            radius_mm: radius,
            traces: Arc::new(traces),
            measured,
            groups: Arc::new(groups),
            source: Arc::new(Source::of(machine, set)),
        })
    }

    /// The prepared traces, in the order of the trace set.
    pub fn traces(&self) -> &[PreparedTrace] {
        &self.traces
    }

    /// Number of traces whose poses are solved in a pass (the others share them).
    pub fn solved_trace_count(&self) -> usize {
        self.groups.len()
    }

    /// Number of samples.
    pub fn sample_count(&self) -> usize {
        self.traces.iter().map(|t| t.theta.len()).sum()
    }

    /// Predicts one trace at `params`: calls `visit(sample, predicted deviation mm, ∂R/∂K)`
    /// for every sample, in order, and returns what the next pass starts from. Without
    /// `rows` the row is not computed (a prediction alone) and `visit` sees zeros.
    pub(super) fn predict_trace(
        &self,
        t: &PreparedTrace,
        params: &KinematicParams,
        mut warm: TraceWarm,
        keep_factors: bool,
        rows: bool,
        mut visit: impl FnMut(usize, f64, &ParamVector),
    ) -> Result<TraceWarm, CalibrationError> {
        let g = params.apply_to(&t.nominal);
        let dl: [f64; STRUTS] = std::array::from_fn(|i| t.strut_offsets_mm[i] + params.dl_mm[i]);
        let fail = |theta: f64, reason| CalibrationError::Kinematics {
            test: t.test.clone(),
            direction: t.direction.as_str(),
            angle_deg: angle_deg_normalised(theta),
            reason,
        };
        // The strut state at each sample's solution, written in place by the solve.
        let mut state = SolvedState::ZERO;
        let solve = |lengths: &[f64; STRUTS],
                     start: &Pose,
                     factor: &mut Option<Inverse6>,
                     state: &mut SolvedState| {
            let actual: [f64; STRUTS] = std::array::from_fn(|i| lengths[i] + dl[i]);
            forward_with_state(&g, &actual, start, factor, state, &Default::default())
        };
        // Ball set under the spindle: the reference is the model's actual centre position.
        let zero = ParamVector::zeros();
        let (ball, ball_sens) = if self.scheme.ball_under_spindle() {
            let c = solve(&t.centre_commanded, &t.centre_pose, &mut None, &mut state)
                .map_err(|e| fail(0.0, e))?;
            let s =
                tip_sensitivity(&g, &c.pose).ok_or_else(|| fail(0.0, KinematicsError::Singular))?;
            (c.pose.position, Some(s))
        } else {
            (t.fixed_ball, None)
        };
        let n = t.theta.len();
        // What a previous pass left for this trace, if it matches; overwritten as we go.
        // Without kept factorisations (a raw capture's millions of samples) the poses are not
        // kept either: the previous sample's error carried to this one's command starts it as
        // close, and the problem's memory stays that of its traces.
        let have_poses = keep_factors && warm.poses.len() == n;
        let have_factors = warm.factors.len() == n;
        if !keep_factors {
            warm.poses = Vec::new();
        } else if !have_poses {
            warm.poses.clear();
            warm.poses.reserve(n);
        }
        if !keep_factors {
            warm.factors = Vec::new();
        } else if !have_factors {
            warm.factors.clear();
            warm.factors.reserve(n);
        }
        // The factorisation slot when none are kept: each sample starts from the previous one's.
        let mut factor: Option<Inverse6> = None;
        // The previous sample's error (solved pose against commanded pose).
        let mut prev_error: Option<(Vector3<f64>, Rotation3<f64>)> = None;
        for s in 0..n {
            // Warm start: this sample's pose from the previous pass; else its commanded pose
            // carrying the previous sample's error, which is micrometres from the answer.
            let cmd = &t.commanded_pose(s, self.radius_mm);
            let start = match (have_poses, prev_error) {
                (true, _) => warm.poses[s],
                (false, Some((dp, dr))) => Pose {
                    position: cmd.position + dp,
                    rotation: dr * cmd.rotation,
                },
                (false, None) => *cmd,
            };
            // Solved in place in the kept factorisations (they are hundreds of bytes each).
            // The first pass starts each with none: the predecessor's, a sample's step away,
            // is too far for the adjoint to refine, and a solve that needs a step factorises
            // where it starts, micrometres from the answer, which the adjoint then refines.
            let slot = if keep_factors {
                if !have_factors {
                    warm.factors.push(None);
                }
                &mut warm.factors[s]
            } else {
                &mut factor
            };
            let sol = solve(&t.commanded[s], &start, slot, &mut state)
                .map_err(|e| fail(t.theta[s], e))?;
            let singular = || fail(t.theta[s], KinematicsError::Singular);
            let lu = slot.as_mut().ok_or_else(singular)?;
            let d = sol.pose.position - ball;
            let r = d.norm();
            let nrm = d / r;
            if rows {
                let mut row = radial_row_solved(&state, lu, &nrm).ok_or_else(singular)?;
                if let Some(bs) = &ball_sens {
                    row -= bs.transpose() * nrm;
                }
                visit(s, r - self.radius_mm, &row);
            } else {
                visit(s, r - self.radius_mm, &zero);
            }
            if have_poses {
                warm.poses[s] = sol.pose;
            } else if keep_factors {
                warm.poses.push(sol.pose);
            }
            prev_error = Some((
                sol.pose.position - cmd.position,
                sol.pose.rotation * cmd.rotation.inverse(),
            ));
        }
        Ok(warm)
    }

    /// Predicted deviation (mm) and sensitivity row of every sample at `k`, per trace, before
    /// any centre compensation: what the analytic-derivative tests check.
    pub fn predict(&self, k: &ParamVector) -> Result<Vec<TracePrediction>, CalibrationError> {
        let params = KinematicParams::from_vector(k);
        self.traces
            .iter()
            .map(|t| {
                let mut pred = Vec::with_capacity(t.theta.len());
                let mut rows = Vec::with_capacity(t.theta.len());
                self.predict_trace(
                    t,
                    &params,
                    TraceWarm::default(),
                    false,
                    true,
                    |_, p, row| {
                        pred.push(p);
                        rows.push(*row);
                    },
                )?;
                Ok((pred, rows))
            })
            .collect()
    }
}
