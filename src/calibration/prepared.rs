//! One trace made ready for repeated prediction: its commanded strut lengths and poses, the
//! fixed ball and the measurement the fit uses. Below the problem and the trace grouping, which
//! both read it.

use nalgebra::Vector3;

use crate::calibration::centre::compensate_centre;
use crate::measurement::plan::Direction;
use crate::measurement::scheme::Scheme;
use crate::model::{Geometry, Pose, STRUTS};

/// One trace, ready for repeated prediction.
#[derive(Clone, Debug)]
pub struct PreparedTrace {
    /// Test name.
    pub test: String,
    /// Direction.
    pub direction: Direction,
    /// The fixed ball's holder (its repeatability is a term of the uncertainty budget).
    pub holder: String,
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
    /// Commanded strut lengths at the circle centre (where a ball set under the spindle sits).
    pub centre_commanded: [f64; STRUTS],
    /// Commanded centre pose.
    pub centre_pose: Pose,
}

impl PreparedTrace {
    /// The commanded pose of sample `s` on a circle of `radius_mm` (the warm start of a
    /// first prediction): the centre pose moved along the circle, its orientation kept. Made
    /// when needed rather than stored, as a raw capture has millions of samples.
    pub fn commanded_pose(&self, s: usize, radius_mm: f64) -> Pose {
        let [c, d] = self.unit[s];
        let p = self.centre_pose.position;
        Pose {
            position: Vector3::new(p.x + radius_mm * c, p.y + radius_mm * d, p.z),
            rotation: self.centre_pose.rotation,
        }
    }
}

/// The measurement a fit uses from a trace's deviations (µm) at the angles whose `(cos θ,
/// sin θ)` are `unit`: in mm, and for a centre-compensated scheme with the centre shift removed.
pub(crate) fn measured_of(
    scheme: Scheme,
    unit: &[[f64; 2]],
    deviation_um: &[f64],
    radius_mm: f64,
) -> Vec<f64> {
    let measured_mm: Vec<f64> = deviation_um.iter().map(|d| d * 1e-3).collect();
    if scheme.center_compensated() {
        compensate_centre(unit, &measured_mm, radius_mm)
    } else {
        measured_mm
    }
}
