//! # hexacal
//!
//! Kinematic calibration of hexapod (Stewart platform) machine tools by circular tests with a
//! double ball bar, after Ibaraki et al. The layers, lowest first:
//!
//! - [`model`]: pose convention `R = Rz(C)·Ry(B)·Rx(A)`, the [`model::Machine`], closed-form
//!   inverse and Newton–Raphson forward kinematics, the 24 parameters K (ΔL, ΔQ).
//! - [`measurement`]: the jig plate and [`measurement::TestPlan`] (Table II), the error
//!   [`measurement::Scenario`], ball-bar simulation of Conv-A, Conv-B and Proposed, trace files.
//! - [`calibration`]: exact sensitivities, SVD rank analysis with named blind directions,
//!   Gauss–Newton on the observable subspace, the iteration history, uncertainty.
//! - [`evaluation`]: circle fit, centre deviation, radial error, circularity, ISO 230-4 G and F,
//!   flatness and parallelity, Table III.
//! - [`study`]: one machine + plan + scenario with the results of all four schemes, loaded
//!   from its files, and its jig views.
//! - [`report`]: what every table, plot and report shows, as data (Table III, Fig. 7,
//!   parameters).
//!
//! Units: mm and degrees at interfaces, µm for displayed errors, radians and f64 inside.

// Strut-indexed numeric loops read like the equations they implement; iterator chains over
// several parallel arrays would hide that.
#![allow(clippy::needless_range_loop)]

pub mod app;
pub mod calibration;
pub mod evaluation;
pub mod export;
pub mod history;
pub mod input;
pub mod measurement;
pub mod model;
pub mod render;
pub mod report;
pub mod scene;
pub mod snapshot;
pub mod study;
