//! The hexapod model: pose convention, machine description, inverse and forward kinematics,
//! and the kinematic parameter vector K.

pub mod calibrated;
pub mod controller;
pub mod kinematics;
pub mod lu6;
pub mod machine;
pub mod params;
pub mod pose;
mod reach;

pub use controller::StrutModel;
pub use kinematics::{
    ForwardOptions, ForwardSolution, KinematicsError, forward, inverse, jacobian,
};
pub use machine::{Geometry, Machine, STRUTS};
pub use params::{KinematicParams, PARAM_COUNT, ParamSet, PlatformErrors};
pub use pose::Pose;
