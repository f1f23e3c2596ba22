//! One trace made ready for repeated prediction: its commanded strut lengths and poses, the
//! fixed ball and the measurement the fit uses. Below the problem and the trace grouping, which
//! both read it.

use nalgebra::Vector3;

use crate::measurement::plan::Direction;
use crate::model::{Geometry, Pose, STRUTS};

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
    /// The machine model's own strut offsets, mm (identified ΔL are on top of them).
    pub strut_offsets_mm: [f64; STRUTS],
    /// Commanded angles, rad.
    pub theta: Vec<f64>,
    /// `(cos θ, sin θ)` of each sample (the centre compensation's basis).
    pub unit: Vec<[f64; 2]>,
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
