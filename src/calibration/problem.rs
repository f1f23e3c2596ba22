//! The identification problem built from a trace set: per-sample commanded strut lengths and
//! measurements, and one pass that predicts every sample under a hypothesis K and accumulates
//! the normal equations (with the centre shift projected out for Conv-A).

use nalgebra::{Matrix2, Rotation3, SMatrix, Vector2, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::calibration::sensitivity::{radial_row_solved, tip_sensitivity};
use crate::measurement::ballbar::angle_deg_normalised;
use crate::measurement::plan::Direction;
use crate::measurement::scheme::Scheme;
use crate::measurement::traces::TraceSet;
use crate::model::kinematics::forward_with_state;
use crate::model::lu6::Lu6;
use crate::model::params::{PARAM_COUNT, ParamVector};
use crate::model::{Geometry, KinematicParams, KinematicsError, Machine, Pose, STRUTS, StrutModel};

/// One trace's predicted deviations (mm) and sensitivity rows, sample by sample.
pub type TracePrediction = (Vec<f64>, Vec<ParamVector>);

/// `AᵀA` and friends.
pub type NormalMatrix = SMatrix<f64, PARAM_COUNT, PARAM_COUNT>;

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
    /// The scheme measures nothing.
    #[error("scheme {0} has no measurement to identify from")]
    NoMeasurement(Scheme),
}

/// One trace, ready for repeated prediction.
#[derive(Clone, Debug)]
pub struct PreparedTrace {
    /// Test name.
    pub test: String,
    /// Direction.
    pub direction: Direction,
    /// Nominal joints of the tool used.
    pub nominal: Geometry,
    /// Known fixed-ball position, mm.
    pub fixed_ball: Vector3<f64>,
    /// Commanded angles, rad.
    pub theta: Vec<f64>,
    /// Strut lengths the controller commanded at each sample, mm.
    pub commanded: Vec<[f64; STRUTS]>,
    /// Commanded poses (warm starts for the first prediction).
    pub commanded_poses: Vec<Pose>,
    /// Commanded strut lengths at the circle centre (where a ball set under the spindle sits).
    pub centre_commanded: [f64; STRUTS],
    /// Commanded centre pose.
    pub centre_pose: Pose,
    /// Measurement used in the fit, mm (for Conv-A with the centre shift removed).
    pub measured_mm: Vec<f64>,
}

/// The whole problem.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Measurement procedure.
    pub scheme: Scheme,
    /// Reference radius, mm.
    pub radius_mm: f64,
    /// Traces.
    pub traces: Vec<PreparedTrace>,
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

/// Everything one pass over the data gives.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// `AᵀA`.
    pub normal: NormalMatrix,
    /// `Aᵀr` with `r = measured − predicted`.
    pub gradient: ParamVector,
    /// `rᵀr`, mm².
    pub residual_sq: f64,
    /// Largest |r|, mm.
    pub residual_max: f64,
    /// Number of samples.
    pub samples: usize,
    /// Per-trace prediction, when asked for.
    pub fits: Option<Vec<TraceFit>>,
    /// Solved poses and factorisations, for the next pass's warm start.
    pub warm: Vec<TraceWarm>,
}

/// What one pass leaves for the next on one trace: each sample's solved pose and, when the
/// problem is small enough to keep them, the factorised Jacobian there.
#[derive(Clone, Debug, Default)]
pub struct TraceWarm {
    /// Solved pose per sample.
    pub poses: Vec<Pose>,
    /// Factorised Jacobian per sample (empty when not kept).
    pub factors: Vec<Lu6>,
}

/// Factorisations are kept between passes up to this many samples (≈ 400 bytes each); beyond,
/// each sample starts from its predecessor's, which at the ball bar's 1 kHz is just as close.
const FACTOR_CACHE_SAMPLES: usize = 200_000;

impl Problem {
    /// Prepares a trace set measured on `machine`.
    pub fn new(machine: &Machine, set: &TraceSet) -> Result<Self, CalibrationError> {
        if set.scheme == Scheme::Default {
            return Err(CalibrationError::NoMeasurement(set.scheme));
        }
        let radius = set.radius_mm;
        let traces = set
            .traces
            .iter()
            .map(|t| {
                let nominal = machine.geometry(t.tool_length_mm);
                let ctrl = StrutModel::new(machine, t.tool_length_mm, &set.controller);
                let theta: Vec<f64> = t.angles_deg.iter().map(|a| a.to_radians()).collect();
                let [cx, cy, cz] = t.center_mm;
                let abc = [t.orientation_deg[0], t.orientation_deg[1], 0.0];
                let commanded_poses: Vec<Pose> = theta
                    .iter()
                    .map(|th| {
                        Pose::from_xyz_abc_deg(
                            [cx + radius * th.cos(), cy + radius * th.sin(), cz],
                            abc,
                        )
                    })
                    .collect();
                let commanded = commanded_poses.iter().map(|p| ctrl.command(p)).collect();
                let centre_pose = Pose::from_xyz_abc_deg(t.center_mm, abc);
                let mut measured_mm: Vec<f64> = t.deviation_um.iter().map(|d| d * 1e-3).collect();
                if set.scheme.center_compensated() {
                    measured_mm = compensate_centre(&theta, &measured_mm, radius);
                }
                PreparedTrace {
                    test: t.test.clone(),
                    direction: t.direction,
                    nominal,
                    fixed_ball: Vector3::from(t.fixed_ball_mm),
                    theta,
                    commanded,
                    commanded_poses,
                    centre_commanded: ctrl.command(&centre_pose),
                    centre_pose,
                    measured_mm,
                }
            })
            .collect();
        Ok(Self {
            scheme: set.scheme,
            radius_mm: radius,
            traces,
        })
    }

    /// Number of samples.
    pub fn sample_count(&self) -> usize {
        self.traces.iter().map(|t| t.theta.len()).sum()
    }

    /// Predicts every sample at `k` and accumulates the normal equations. `warm` holds what a
    /// previous pass left (or `None` to start from the commanded poses); its buffers are
    /// overwritten and handed on in the result.
    pub fn evaluate(
        &self,
        k: &ParamVector,
        warm: Option<Vec<TraceWarm>>,
        want_fits: bool,
    ) -> Result<Evaluation, CalibrationError> {
        let params = KinematicParams::from_vector(k);
        let keep_factors = self.sample_count() <= FACTOR_CACHE_SAMPLES;
        let mut warm = warm.unwrap_or_default();
        warm.resize_with(self.traces.len(), TraceWarm::default);
        let parts: Result<Vec<TracePass>, CalibrationError> = self
            .traces
            .par_iter()
            .zip(warm)
            .map(|(t, w)| self.evaluate_trace(t, &params, w, keep_factors, want_fits))
            .collect();
        let parts = parts?;
        let mut out = Evaluation {
            normal: NormalMatrix::zeros(),
            gradient: ParamVector::zeros(),
            residual_sq: 0.0,
            residual_max: 0.0,
            samples: 0,
            fits: want_fits.then(Vec::new),
            warm: Vec::with_capacity(parts.len()),
        };
        for p in parts {
            out.normal += p.normal;
            out.gradient += p.gradient;
            out.residual_sq += p.residual_sq;
            out.residual_max = out.residual_max.max(p.residual_max);
            out.samples += p.samples;
            if let (Some(f), Some(fit)) = (out.fits.as_mut(), p.fit) {
                f.push(fit);
            }
            out.warm.push(p.warm);
        }
        Ok(out)
    }

    /// Predicts one trace at `params`: calls `visit(sample, predicted deviation mm, ∂R/∂K)`
    /// for every sample, in order, and returns what the next pass starts from.
    fn predict_trace(
        &self,
        t: &PreparedTrace,
        params: &KinematicParams,
        mut warm: TraceWarm,
        keep_factors: bool,
        mut visit: impl FnMut(usize, f64, &ParamVector),
    ) -> Result<TraceWarm, CalibrationError> {
        let g = params.apply_to(&t.nominal);
        let dl = params.dl_mm;
        let fail = |theta: f64, reason| CalibrationError::Kinematics {
            test: t.test.clone(),
            direction: t.direction.as_str(),
            angle_deg: angle_deg_normalised(theta),
            reason,
        };
        let solve = |lengths: &[f64; STRUTS], start: &Pose, factor: &mut Option<Lu6>| {
            let actual: [f64; STRUTS] = std::array::from_fn(|i| lengths[i] + dl[i]);
            forward_with_state(&g, &actual, start, factor, &Default::default())
        };
        // Ball set under the spindle: the reference is the model's actual centre position.
        let (ball, ball_sens) = if self.scheme.ball_under_spindle() {
            let (c, _) =
                solve(&t.centre_commanded, &t.centre_pose, &mut None).map_err(|e| fail(0.0, e))?;
            let s =
                tip_sensitivity(&g, &c.pose).ok_or_else(|| fail(0.0, KinematicsError::Singular))?;
            (c.pose.position, Some(s))
        } else {
            (t.fixed_ball, None)
        };
        let n = t.theta.len();
        // What a previous pass left for this trace, if it matches; overwritten as we go.
        let have_poses = warm.poses.len() == n;
        let have_factors = warm.factors.len() == n;
        if !have_poses {
            warm.poses.clear();
            warm.poses.reserve(n);
        }
        if !keep_factors {
            warm.factors = Vec::new();
        } else if !have_factors {
            warm.factors.clear();
            warm.factors.reserve(n);
        }
        // The factorisation slot: the previous sample's, unless this sample has its own from
        // the previous pass.
        let mut factor: Option<Lu6> = None;
        // The previous sample's error (solved pose against commanded pose).
        let mut prev_error: Option<(Vector3<f64>, Rotation3<f64>)> = None;
        for s in 0..n {
            // Warm start: this sample's pose from the previous pass; else its commanded pose
            // carrying the previous sample's error, which is micrometres from the answer.
            let cmd = &t.commanded_poses[s];
            let start = match (have_poses, prev_error) {
                (true, _) => warm.poses[s],
                (false, Some((dp, dr))) => Pose {
                    position: cmd.position + dp,
                    rotation: dr * cmd.rotation,
                },
                (false, None) => *cmd,
            };
            if have_factors {
                factor = Some(warm.factors[s]);
            }
            let (sol, state) =
                solve(&t.commanded[s], &start, &mut factor).map_err(|e| fail(t.theta[s], e))?;
            let singular = || fail(t.theta[s], KinematicsError::Singular);
            let lu = factor.as_ref().ok_or_else(singular)?;
            let d = sol.pose.position - ball;
            let r = d.norm();
            let nrm = d / r;
            let mut row = radial_row_solved(&state, lu, &nrm).ok_or_else(singular)?;
            if let Some(bs) = &ball_sens {
                row -= bs.transpose() * nrm;
            }
            visit(s, r - self.radius_mm, &row);
            if have_poses {
                warm.poses[s] = sol.pose;
            } else {
                warm.poses.push(sol.pose);
            }
            if have_factors {
                warm.factors[s] = *lu;
            } else if keep_factors {
                warm.factors.push(*lu);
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
                self.predict_trace(t, &params, TraceWarm::default(), false, |_, p, row| {
                    pred.push(p);
                    rows.push(*row);
                })?;
                Ok((pred, rows))
            })
            .collect()
    }

    fn evaluate_trace(
        &self,
        t: &PreparedTrace,
        params: &KinematicParams,
        warm: TraceWarm,
        keep_factors: bool,
        want_fit: bool,
    ) -> Result<TracePass, CalibrationError> {
        let n = t.theta.len();
        let mut acc = NormalAccumulator::default();
        let mut predicted = Vec::with_capacity(n);
        let warm = if self.scheme.center_compensated() {
            // Conv-A: compensate the prediction exactly as the measurement (eq. 6); the
            // sensitivity is its first-order form, the projection of the centre shift.
            let mut rows = Vec::with_capacity(n);
            let next = self.predict_trace(t, params, warm, keep_factors, |_, p, row| {
                predicted.push(p);
                rows.push(*row);
            })?;
            predicted = compensate_centre(&t.theta, &predicted, self.radius_mm);
            project_centre_shift(&t.theta, &mut rows);
            for (s, row) in rows.iter().enumerate() {
                acc.add(row, t.measured_mm[s] - predicted[s]);
            }
            next
        } else {
            self.predict_trace(t, params, warm, keep_factors, |s, p, row| {
                predicted.push(p);
                acc.add(row, t.measured_mm[s] - p);
            })?
        };
        let fit = want_fit.then(|| TraceFit {
            test: t.test.clone(),
            direction: t.direction,
            measured_um: t.measured_mm.iter().map(|m| (m * 1e3) as f32).collect(),
            predicted_um: predicted.iter().map(|p| (p * 1e3) as f32).collect(),
        });
        let residual_max = t
            .measured_mm
            .iter()
            .zip(&predicted)
            .fold(0.0f64, |a, (m, p)| a.max((m - p).abs()));
        Ok(TracePass {
            normal: acc.normal(),
            gradient: acc.gradient,
            residual_sq: acc.residual_sq,
            residual_max,
            samples: n,
            fit,
            warm,
        })
    }
}

struct TracePass {
    normal: NormalMatrix,
    gradient: ParamVector,
    residual_sq: f64,
    residual_max: f64,
    samples: usize,
    fit: Option<TraceFit>,
    warm: TraceWarm,
}

/// Rows buffered before each rank-k update of `AᵀA`: large enough for the matrix product to
/// run at full speed, small enough to stay in cache.
const ACCUMULATOR_CHUNK: usize = 2048;

/// Accumulates `AᵀA`, `Aᵀr`, `rᵀr`. Rows are buffered and added as one matrix product per
/// chunk, which uses the widest vector instructions the processor has.
struct NormalAccumulator {
    normal: [f64; PARAM_COUNT * PARAM_COUNT],
    rows: Vec<f64>,
    gradient: ParamVector,
    residual_sq: f64,
}

impl Default for NormalAccumulator {
    fn default() -> Self {
        Self {
            normal: [0.0; PARAM_COUNT * PARAM_COUNT],
            rows: Vec::with_capacity(ACCUMULATOR_CHUNK * PARAM_COUNT),
            gradient: ParamVector::zeros(),
            residual_sq: 0.0,
        }
    }
}

impl NormalAccumulator {
    #[inline]
    fn add(&mut self, row: &ParamVector, residual: f64) {
        self.rows.extend_from_slice(row.as_slice());
        self.gradient += row * residual;
        self.residual_sq += residual * residual;
        if self.rows.len() >= ACCUMULATOR_CHUNK * PARAM_COUNT {
            self.flush();
        }
    }

    /// `normal += Bᵀ·B` for the buffered rows `B` (row-major, `PARAM_COUNT` wide).
    fn flush(&mut self) {
        let k = self.rows.len() / PARAM_COUNT;
        if k == 0 {
            return;
        }
        let n = PARAM_COUNT as isize;
        let b = self.rows.as_ptr();
        // SAFETY: `rows` holds `k` rows of `PARAM_COUNT` values, read as the k×24 matrix B
        // (row stride 24, column stride 1) and as its transpose Bᵀ (24×k: row stride 1,
        // column stride 24); `normal` is a separate 24×24 row-major buffer, written only.
        unsafe {
            matrixmultiply::dgemm(
                PARAM_COUNT,
                k,
                PARAM_COUNT,
                1.0,
                b,
                1,
                n,
                b,
                n,
                1,
                1.0,
                self.normal.as_mut_ptr(),
                n,
                1,
            );
        }
        self.rows.clear();
    }

    fn normal(&mut self) -> NormalMatrix {
        self.flush();
        // Symmetrised so that the rounding of the product cannot leave it slightly skew.
        let a = &self.normal;
        NormalMatrix::from_fn(|i, j| 0.5 * (a[i * PARAM_COUNT + j] + a[j * PARAM_COUNT + i]))
    }
}

/// Removes the least-squares `(cos θ, sin θ)` component — a centre shift, to first order — from
/// every sensitivity column of one trace.
pub fn project_centre_shift(theta: &[f64], rows: &mut [ParamVector]) {
    let mut ctc = Matrix2::zeros();
    let mut cta = SMatrix::<f64, 2, PARAM_COUNT>::zeros();
    for (s, th) in theta.iter().enumerate() {
        let c = Vector2::new(th.cos(), th.sin());
        ctc += c * c.transpose();
        cta += c * rows[s].transpose();
    }
    let Some(inv) = ctc.try_inverse() else { return };
    let coef_a = inv * cta;
    for (s, th) in theta.iter().enumerate() {
        let c = Vector2::new(th.cos(), th.sin());
        rows[s] -= (c.transpose() * coef_a).transpose();
    }
}

/// Centre compensation of a measured trace (eq. 6): fit the least-squares circle to the trace
/// points and re-compute the deviation from the reference radius about the fitted centre.
pub fn compensate_centre(theta: &[f64], deviation_mm: &[f64], radius_mm: f64) -> Vec<f64> {
    let points: Vec<[f64; 2]> = theta
        .iter()
        .zip(deviation_mm)
        .map(|(th, d)| [(radius_mm + d) * th.cos(), (radius_mm + d) * th.sin()])
        .collect();
    let Some(fit) = crate::measurement::circle::fit_circle(&points) else {
        return deviation_mm.to_vec();
    };
    points
        .iter()
        .map(|p| (p[0] - fit.center[0]).hypot(p[1] - fit.center[1]) - radius_mm)
        .collect()
}
