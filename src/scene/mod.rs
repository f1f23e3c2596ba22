//! From a study state to a draw list: mesh instances, line strips and labels in glam f32.
//!
//! Pure CPU code with no GPU types, so it is tested without an adapter. Everything the picture
//! means (which pose, which trace, how much magnification) is decided here; the renderer only
//! draws. The domain's f64 nalgebra values become f32 glam values in this module and nowhere
//! else.

mod camera;
mod machine;
mod overlays;

pub use camera::{Camera, CameraPreset};
pub use overlays::{nice_scale_um, trajectory_points};

use glam::{Mat4, Quat, Vec2, Vec3};

use crate::measurement::plan::Direction;
use crate::measurement::scenario::streams;
use crate::measurement::{ResolvedTest, SamplingOptions, Scheme, simulate};
use crate::model::KinematicParams;
use crate::study::{SchemeResult, Study};

/// The primitive shapes the renderer knows, each in a unit size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    /// Radius 1, from z = 0 to z = 1, capped.
    Cylinder,
    /// Radius 1 about the origin.
    Sphere,
    /// −0.5 … 0.5 on every axis.
    Cube,
    /// Base radius 1 at z = 0, apex at z = 1.
    Cone,
}

/// Surface look.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Linear RGB.
    pub color: [f32; 3],
    /// 0 (mirror) … 1 (chalk).
    pub roughness: f32,
}

/// One placed shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshInstance {
    /// Which shape.
    pub shape: Shape,
    /// Unit shape → world, mm.
    pub transform: Mat4,
    /// Its look.
    pub material: Material,
}

/// A polyline drawn with a width in pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct LineStrip {
    /// Vertices, mm.
    pub points: Vec<Vec3>,
    /// Linear RGBA.
    pub color: [f32; 4],
    /// Width on screen, px.
    pub width_px: f32,
    /// Drawn over the machine (overlays) rather than hidden by it.
    pub on_top: bool,
    /// What it shows, for tests and legends.
    pub kind: StripKind,
}

/// What a line strip shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StripKind {
    /// The nominal circle of radius R̂.
    ReferenceCircle,
    /// The jig test measured with the selected iteration's model, magnified.
    Trajectory,
    /// The model's prediction of the calibration trace at the selected iteration, magnified.
    Predicted,
    /// The calibration trace, magnified.
    Measured,
    /// Centre deviation arrow.
    CentreArrow,
    /// Identified base-joint correction arrows.
    BaseCorrection,
    /// Axis triad.
    Axis,
    /// Scale bar.
    ScaleBar,
    /// Ball bar between the balls.
    BallBar,
}

/// Where a label sits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Anchor {
    /// Projected from a world point, mm; text centred on it.
    World(Vec3),
    /// Pixels from the top-left corner of the image.
    Screen(Vec2),
    /// Pixels from the bottom-left corner.
    ScreenBottom(Vec2),
}

/// Text in the picture.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// The text.
    pub text: String,
    /// Where.
    pub anchor: Anchor,
    /// Text height, px.
    pub size_px: f32,
    /// sRGB colour, 0–255.
    pub color: [u8; 4],
}

/// A flat rectangle in screen space (legend swatches, panel backgrounds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenRect {
    /// Top-left, px from the top-left corner (or from the bottom-left when `from_bottom`).
    pub min: Vec2,
    /// Size, px.
    pub size: Vec2,
    /// sRGB colour with alpha, 0–255.
    pub color: [u8; 4],
    /// Measured from the bottom edge.
    pub from_bottom: bool,
}

/// The whole draw list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Lit shapes.
    pub meshes: Vec<MeshInstance>,
    /// Lines.
    pub lines: Vec<LineStrip>,
    /// Text.
    pub labels: Vec<Label>,
    /// Flat screen rectangles, drawn under the text.
    pub rects: Vec<ScreenRect>,
    /// World-space bounds of the machine, for framing, mm.
    pub bounds: (Vec3, Vec3),
    /// Facts about what was drawn, for tests and the app.
    pub facts: SceneFacts,
}

/// Numbers behind the picture.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneFacts {
    /// Base joint (true) and platform joint (at the solved pose) of each strut, mm.
    pub strut_ends: Vec<(Vec3, Vec3)>,
    /// Strut lengths, mm.
    pub strut_lengths: Vec<f32>,
    /// Stroke use of each strut, 0–1.
    pub stroke_use: Vec<f32>,
    /// Colour of each strut's outer tube.
    pub strut_colors: Vec<[f32; 3]>,
    /// Circle centre (commanded), mm.
    pub circle_center: Vec3,
    /// Least-squares centre offset of the shown trajectory from the commanded centre, µm.
    pub center_offset_um: Vec2,
    /// Largest |ΔR| of the shown trajectory, µm.
    pub peak_error_um: f32,
    /// The iteration shown (0 = prior).
    pub iteration: usize,
    /// Number of iterations available after the prior.
    pub iterations: usize,
}

/// How the struts are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum StrutColouring {
    /// By stroke use, blue (short) → green → red (long).
    #[default]
    StrokeUse,
    /// By identified |ΔL| at the selected iteration, grey → orange.
    LengthError,
}

/// Which calibration iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum IterationSel {
    /// A given one, 0 being the prior (clamped to the last).
    Index(usize),
    /// The converged one.
    #[default]
    Last,
}

/// What to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layers {
    /// Base frame, struts, platform, spindle.
    pub machine: bool,
    /// Table, jig plate, holder, balls.
    pub jig: bool,
    /// The ball bar.
    pub ballbar: bool,
    /// The nominal circle.
    pub reference_circle: bool,
    /// The jig test measured with this iteration's model (Fig. 6).
    pub trajectory: bool,
    /// The model's prediction of the calibration trace.
    pub predicted: bool,
    /// The calibration trace itself.
    pub measured: bool,
    /// Centre deviation arrow.
    pub centre_arrow: bool,
    /// Identified base-joint corrections.
    pub base_corrections: bool,
    /// Axis triad.
    pub triad: bool,
    /// Scale bar.
    pub scale_bar: bool,
    /// Text: title, legend, bore numbers.
    pub labels: bool,
}

impl Default for Layers {
    fn default() -> Self {
        Self {
            machine: true,
            jig: true,
            ballbar: true,
            reference_circle: true,
            trajectory: true,
            predicted: false,
            measured: false,
            centre_arrow: true,
            base_corrections: false,
            triad: true,
            scale_bar: true,
            labels: true,
        }
    }
}

/// The state the picture shows.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewState {
    /// Test name (`a` … `o`).
    pub test: String,
    /// Scheme.
    pub scheme: Scheme,
    /// Iteration.
    pub iteration: IterationSel,
    /// Magnification of errors (×M).
    pub magnification: f32,
    /// Which trace.
    pub direction: Direction,
    /// Where the machine is along the circle, degrees from +X.
    pub angle_deg: f32,
    /// Strut colouring.
    pub colouring: StrutColouring,
    /// Layers.
    pub layers: Layers,
}

/// Default magnification: 100 µm reads as 50 mm against the 150 mm circle.
pub const DEFAULT_MAGNIFICATION: f32 = 500.0;
/// Range of magnification the UI and CLI accept.
pub const MAGNIFICATION_RANGE: (f32, f32) = (10.0, 10_000.0);

impl Default for ViewState {
    fn default() -> Self {
        Self {
            test: "d".into(),
            scheme: Scheme::Proposed,
            iteration: IterationSel::Last,
            magnification: DEFAULT_MAGNIFICATION,
            direction: Direction::Ccw,
            angle_deg: 45.0,
            colouring: StrutColouring::StrokeUse,
            layers: Layers::default(),
        }
    }
}

/// Why a scene could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// No such test in the plan.
    #[error("unknown test `{name}`: the plan has {known}")]
    UnknownTest {
        /// Asked for.
        name: String,
        /// What there is.
        known: String,
    },
    /// The study has no result for the scheme.
    #[error("the study has no {0} result")]
    MissingScheme(Scheme),
    /// Magnification out of range.
    #[error("magnification {0} is outside {min}–{max}", min = MAGNIFICATION_RANGE.0, max = MAGNIFICATION_RANGE.1)]
    Magnification(f32),
    /// The jig test cannot be simulated with this model.
    #[error("{0}")]
    Simulation(String),
    /// The machine cannot take the pose.
    #[error("test {test} at {angle_deg}°: {reason}")]
    Pose {
        /// Test.
        test: String,
        /// Angle.
        angle_deg: f32,
        /// Why.
        reason: String,
    },
}

/// The trajectory data of one test under one scheme at one iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceView {
    /// Commanded angles of the jig test, rad.
    pub theta: Vec<f64>,
    /// The jig circular test (fixed ball in its bore) measured with the controller running on
    /// this iteration's model, µm: the paper's Fig. 6 trajectory.
    pub measured_um: Vec<f64>,
    /// Commanded angles of the scheme's calibration trace of this test, rad.
    pub calibration_theta: Vec<f64>,
    /// The scheme's calibration measurement of this test, µm (empty for Default).
    pub calibration_um: Vec<f64>,
    /// The model's prediction of that measurement at this iteration, µm (empty for Default).
    pub predicted_um: Vec<f64>,
    /// Iteration shown.
    pub iteration: usize,
    /// Iterations available after the prior.
    pub iterations: usize,
    /// Parameters at that iteration.
    pub params: KinematicParams,
    /// Work offset applied to the jig test (zeroed at the first evaluation position), mm.
    pub work_offset_mm: [f64; 2],
}

/// The trajectories of `test`/`direction` under `scheme` at `iteration`. Default is the
/// uncalibrated machine (no model, nothing identified).
pub fn trace_view(
    study: &Study,
    scheme: Scheme,
    test: &str,
    direction: Direction,
    iteration: IterationSel,
) -> Result<TraceView, SceneError> {
    let mut views = trace_views(study, scheme, test, &[direction], iteration)?;
    views.pop().ok_or(SceneError::MissingScheme(scheme))
}

/// [`trace_view`] for each of `directions`, with the reference run that sets the work offset
/// shared by all of them.
pub fn trace_views(
    study: &Study,
    scheme: Scheme,
    test: &str,
    directions: &[Direction],
    iteration: IterationSel,
) -> Result<Vec<TraceView>, SceneError> {
    let resolved = study
        .plan
        .resolve(test)
        .ok_or_else(|| unknown_test(study, test))?;
    let result: &SchemeResult = study
        .results
        .iter()
        .find(|r| r.scheme == scheme)
        .ok_or(SceneError::MissingScheme(scheme))?;
    let mut views: Vec<TraceView> = directions
        .iter()
        .map(|&direction| calibration_view(result, test, direction, iteration))
        .collect();
    let params = views.first().map_or(KinematicParams::zero(), |v| v.params);
    let offsets = work_offsets_mm(study, &params, directions)?;
    for ((view, &direction), offset) in views.iter_mut().zip(directions).zip(offsets) {
        let mut t = resolved.clone();
        t.work_offset_mm = offset;
        view.work_offset_mm = offset;
        let set = jig_run(study, &params, &t, direction)?;
        if let Some(trace) = set.traces.first() {
            view.theta = trace.angles_deg.iter().map(|a| a.to_radians()).collect();
            view.measured_um = trace.deviation_um.clone();
        }
    }
    Ok(views)
}

/// Circularity and centre deviation of every test's jig circle (CCW) with the controller on
/// `scheme`'s final model, in plan order; `None` for a test that cannot be run or measured.
/// The tests are run side by side, with one reference run for the work offset.
pub fn test_metrics(
    study: &Study,
    scheme: Scheme,
) -> Result<Vec<(String, Option<crate::evaluation::TraceMetrics>)>, SceneError> {
    use rayon::prelude::*;
    let result: &SchemeResult = study
        .results
        .iter()
        .find(|r| r.scheme == scheme)
        .ok_or(SceneError::MissingScheme(scheme))?;
    let params = result
        .identification
        .as_ref()
        .and_then(|id| id.history.last())
        .map_or(KinematicParams::zero(), |r| r.params);
    let offset = work_offsets_mm(study, &params, &[Direction::Ccw])?
        .pop()
        .unwrap_or([0.0, 0.0]);
    let tests = study.plan.resolved_tests();
    Ok(tests
        .par_iter()
        .map(|t| {
            let mut t = t.clone();
            t.work_offset_mm = offset;
            let metrics = jig_run(study, &params, &t, Direction::Ccw)
                .ok()
                .and_then(|set| {
                    let trace = set.traces.first()?;
                    crate::evaluation::circle_metrics(&[trace], study.plan.radius_mm)
                });
            (t.name.clone(), metrics)
        })
        .collect())
}

/// The calibration side of a view: the scheme's measurement of the test and the model's
/// prediction at the iteration (nothing for Default), and that iteration's parameters.
fn calibration_view(
    result: &SchemeResult,
    test: &str,
    direction: Direction,
    iteration: IterationSel,
) -> TraceView {
    let mut view = TraceView {
        theta: Vec::new(),
        measured_um: Vec::new(),
        calibration_theta: Vec::new(),
        calibration_um: Vec::new(),
        predicted_um: Vec::new(),
        iteration: 0,
        iterations: 0,
        params: KinematicParams::zero(),
        work_offset_mm: [0.0, 0.0],
    };
    if let (Some(set), Some(id)) = (&result.traces, &result.identification) {
        view.iterations = id.iterations();
        view.iteration = match iteration {
            IterationSel::Last => view.iterations,
            IterationSel::Index(i) => i.min(view.iterations),
        };
        let record = &id.history[view.iteration];
        view.params = record.params;
        if let Some(index) = set
            .traces
            .iter()
            .position(|t| t.test == test && t.direction == direction)
        {
            let trace = &set.traces[index];
            view.calibration_theta = trace.angles_deg.iter().map(|a| a.to_radians()).collect();
            match record.traces.as_ref().and_then(|f| f.get(index)) {
                Some(fit) => {
                    view.calibration_um = fit.measured_um.iter().map(|v| f64::from(*v)).collect();
                    view.predicted_um = fit.predicted_um.iter().map(|v| f64::from(*v)).collect();
                }
                None => view.calibration_um = trace.deviation_um.clone(),
            }
        }
    }
    view
}

/// The jig test `t` in `direction` with the controller on `params`, measured as Section IV
/// measures it.
fn jig_run(
    study: &Study,
    params: &KinematicParams,
    t: &ResolvedTest,
    direction: Direction,
) -> Result<crate::measurement::TraceSet, SceneError> {
    let sampling = SamplingOptions {
        samples_per_circle: study.plan.samples_per_circle,
        directions: vec![direction],
    };
    simulate(
        &study.machine,
        &study.plan,
        std::slice::from_ref(t),
        &study.scenario,
        Scheme::Proposed,
        params,
        &sampling,
        streams::EVALUATE,
    )
    .map_err(|e| SceneError::Simulation(e.to_string()))
}

/// Per direction, the work offset that zeroes the centre of the plan's first evaluation
/// position run in that direction (Table III zeroes it there), mm; none without one.
fn work_offsets_mm(
    study: &Study,
    params: &KinematicParams,
    directions: &[Direction],
) -> Result<Vec<[f64; 2]>, SceneError> {
    let Some(first) = study
        .plan
        .evaluation
        .positions
        .first()
        .and_then(|n| study.plan.resolve(n))
    else {
        return Ok(vec![[0.0, 0.0]; directions.len()]);
    };
    // One run in every direction: the machine is solved along the circle once.
    let sampling = SamplingOptions {
        samples_per_circle: study.plan.samples_per_circle,
        directions: directions.to_vec(),
    };
    let reference = simulate(
        &study.machine,
        &study.plan,
        std::slice::from_ref(&first),
        &study.scenario,
        Scheme::Proposed,
        params,
        &sampling,
        streams::EVALUATE,
    )
    .map_err(|e| SceneError::Simulation(e.to_string()))?;
    Ok(directions
        .iter()
        .map(|d| {
            reference
                .traces
                .iter()
                .find(|t| t.direction == *d)
                .and_then(|t| {
                    let pts: Vec<[f64; 2]> = t
                        .angles_deg
                        .iter()
                        .zip(&t.deviation_um)
                        .map(|(a, dev)| {
                            let r = study.plan.radius_mm + dev * 1e-3;
                            [r * a.to_radians().cos(), r * a.to_radians().sin()]
                        })
                        .collect();
                    crate::measurement::circle::fit_circle(&pts)
                })
                .map_or([0.0, 0.0], |fit| [-fit.center[0], -fit.center[1]])
        })
        .collect())
}

fn unknown_test(study: &Study, name: &str) -> SceneError {
    SceneError::UnknownTest {
        name: name.to_string(),
        known: study.plan.test_names().join(", "),
    }
}

/// The commanded centre of a test's circle, mm (the origin for an unknown test): what the
/// cameras frame.
pub fn test_focus(plan: &crate::measurement::TestPlan, test: &str) -> Vec3 {
    plan.resolve(test).map_or(Vec3::ZERO, |t| {
        let c = t.commanded_center_mm();
        Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)
    })
}

/// Builds the scene of `view` on `study`.
pub fn build(study: &Study, view: &ViewState) -> Result<Scene, SceneError> {
    let m = view.magnification;
    if !(MAGNIFICATION_RANGE.0..=MAGNIFICATION_RANGE.1).contains(&m) {
        return Err(SceneError::Magnification(m));
    }
    let test: ResolvedTest = study
        .plan
        .resolve(&view.test)
        .ok_or_else(|| unknown_test(study, &view.test))?;
    let traces = trace_view(
        study,
        view.scheme,
        &view.test,
        view.direction,
        view.iteration,
    )?;
    let mut scene = Scene::default();
    machine::add_machine(&mut scene, study, &test, &traces.params, view)?;
    overlays::add_overlays(&mut scene, study, &test, &traces, view);
    Ok(scene)
}

/// A transform placing the unit cylinder (or cone) from `a` to `b` with `radius`.
pub fn segment_transform(a: Vec3, b: Vec3, radius: f32) -> Mat4 {
    let d = b - a;
    let len = d.length().max(1e-6);
    let rot = Quat::from_rotation_arc(Vec3::Z, d / len);
    Mat4::from_scale_rotation_translation(Vec3::new(radius, radius, len), rot, a)
}

/// The sphere of `radius` at `c`.
pub fn sphere_transform(c: Vec3, radius: f32) -> Mat4 {
    Mat4::from_scale_rotation_translation(Vec3::splat(radius), Quat::IDENTITY, c)
}

/// Blue (0) → green (0.5) → red (1), linear RGB.
pub fn stroke_colour(t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        [0.10, 0.25, 0.85],
        [0.10, 0.65, 0.30],
        [0.95, 0.75, 0.10],
        [0.85, 0.12, 0.10],
    ];
    let x = t * (stops.len() - 1) as f32;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f32;
    std::array::from_fn(|k| stops[i][k] * (1.0 - f) + stops[i + 1][k] * f)
}

/// Linear → sRGB bytes (for legend swatches that must match lit colours roughly).
pub fn srgb_u8(c: [f32; 3], alpha: u8) -> [u8; 4] {
    let enc = |v: f32| {
        let v = v.clamp(0.0, 1.0);
        let s = if v <= 0.003_130_8 {
            12.92 * v
        } else {
            1.055 * v.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0 + 0.5) as u8
    };
    [enc(c[0]), enc(c[1]), enc(c[2]), alpha]
}

/// f64 nalgebra point → f32 glam point: the one conversion boundary.
#[inline]
pub fn v3(p: &nalgebra::Vector3<f64>) -> Vec3 {
    Vec3::new(p.x as f32, p.y as f32, p.z as f32)
}
