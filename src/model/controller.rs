//! A machine with a given set of kinematic parameters, used two ways: as the controller's model
//! (pose → commanded strut lengths) and as the real machine (commanded lengths → actual pose).

use crate::model::kinematics::{
    ForwardOptions, ForwardSolution, KinematicsError, forward, inverse,
};
use crate::model::machine::{Geometry, Machine, STRUTS};
use crate::model::params::{KinematicParams, PlatformErrors};
use crate::model::pose::Pose;

/// Geometry of one tool plus the strut reference-length errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrutModel {
    /// Joints (with ΔQ and, for a real machine, ΔP applied).
    pub geometry: Geometry,
    /// ΔL_i: a strut commanded to `L` is `L + ΔL_i` long, mm.
    pub dl_mm: [f64; STRUTS],
}

impl StrutModel {
    /// The model `nominal + params` for a tool of `tool_length_mm` (the machine's own strut
    /// offsets included).
    pub fn new(machine: &Machine, tool_length_mm: f64, params: &KinematicParams) -> Self {
        Self {
            geometry: params.apply_to(&machine.geometry(tool_length_mm)),
            dl_mm: std::array::from_fn(|i| machine.strut_offsets_mm[i] + params.dl_mm[i]),
        }
    }

    /// A real machine: `nominal + params` with platform-joint errors too.
    pub fn real(
        machine: &Machine,
        tool_length_mm: f64,
        params: &KinematicParams,
        dp: &PlatformErrors,
    ) -> Self {
        let mut m = Self::new(machine, tool_length_mm, params);
        m.geometry = dp.apply_to(&m.geometry);
        m
    }

    /// As a controller: the strut lengths to command so that, by this model, the tool reaches `pose`.
    pub fn command(&self, pose: &Pose) -> [f64; STRUTS] {
        let l = inverse(&self.geometry, pose);
        std::array::from_fn(|i| l[i] - self.dl_mm[i])
    }

    /// As a real machine: the pose it takes when commanded `lengths`, solved from `warm`.
    pub fn realise(
        &self,
        lengths: &[f64; STRUTS],
        warm: &Pose,
    ) -> Result<ForwardSolution, KinematicsError> {
        let actual: [f64; STRUTS] = std::array::from_fn(|i| lengths[i] + self.dl_mm[i]);
        forward(&self.geometry, &actual, warm, &ForwardOptions::default())
    }
}
