//! From a study state to a draw list: mesh instances, line strips and labels in glam f32.
//!
//! Pure CPU code with no GPU types, so it is tested without an adapter. Everything the picture
//! means (which pose, which trace, how much magnification) is decided here; the renderer only
//! draws. The domain's f64 nalgebra values become f32 glam values in this module and nowhere
//! else.

mod blind;
mod camera;
mod machine;
mod occlusion;
mod overlays;
mod plan;
mod screen;
mod workspace;

pub use crate::evaluation::jig::{IterationSel, TraceView};
pub use blind::{BLIND_STEP_UM, BlindView, ShownDirection, directions as shown_directions};
pub use camera::{Camera, CameraPreset};
pub use occlusion::visible_from;
pub use overlays::{nice_scale_um, trajectory_points};
pub use plan::{PlanMark, PlanOverlay, overlay_of};
pub use screen::{TriadAxis, legend_panels, triad_axes, triad_origin};
pub use workspace::heat_srgb;

use glam::{Mat4, Quat, Vec2, Vec3};

use crate::measurement::plan::Direction;
use crate::measurement::{ResolvedTest, Scheme};
use crate::study::Study;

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
    /// For a label anchored in the world: it is not drawn when a shape lies between the eye
    /// and the anchor more than this far before it (mm). `None`: always drawn.
    pub occlusion_margin_mm: Option<f32>,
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
    /// Whether the axis triad is drawn in the picture's bottom-right corner, turned with the
    /// camera.
    pub triad: bool,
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
    /// The test's centre deviation (both directions, work offset zeroed at the first
    /// position: [`Study::test_figure`], as every view shows it), µm; NaN when unknown.
    pub center_deviation_um: f32,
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
    /// The workspace accuracy map of the scheme's model, as tiles on planes.
    pub workspace: bool,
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
            workspace: false,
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
    /// The machine moved along a blind (or the weakest observable) direction, when shown.
    pub blind: Option<BlindView>,
    /// A designed plan drawn on the jig, when shown.
    pub plan: Option<std::sync::Arc<PlanOverlay>>,
    /// A caption that takes the title card's place (the demo's story): a title, then lines.
    pub caption: Option<Vec<String>>,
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
            blind: None,
            plan: None,
            caption: None,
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
    /// The jig test cannot be run with this model.
    #[error(transparent)]
    Jig(#[from] crate::evaluation::JigError),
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

pub(crate) fn unknown_test(study: &Study, name: &str) -> SceneError {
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
    check_view(study, view)?;
    let traces = study.trace_view(view.scheme, &view.test, view.direction, view.iteration)?;
    build_with(study, view, &traces)
}

/// [`build`] with the view's jig test already run (`traces`: the study's
/// [`Study::trace_view`] of the view's scheme, test, direction and iteration), as a window
/// that shows those trajectories in its plots has them.
pub fn build_with(
    study: &Study,
    view: &ViewState,
    traces: &TraceView,
) -> Result<Scene, SceneError> {
    let test = check_view(study, view)?;
    let mut scene = Scene::default();
    machine::add_machine(&mut scene, study, &test, &traces.params, view)?;
    overlays::add_overlays(&mut scene, study, &test, traces, view);
    if view.layers.workspace {
        workspace::add_workspace(&mut scene, study, view);
    }
    if view.layers.labels {
        blind::add_text(&mut scene, study, &test, view);
    }
    if let Some(p) = &view.plan {
        plan::add_plan(&mut scene, p);
    }
    Ok(scene)
}

/// The view's test, where the view can be drawn.
fn check_view(study: &Study, view: &ViewState) -> Result<ResolvedTest, SceneError> {
    let m = view.magnification;
    if !(MAGNIFICATION_RANGE.0..=MAGNIFICATION_RANGE.1).contains(&m) {
        return Err(SceneError::Magnification(m));
    }
    let test = study
        .plan
        .resolve(&view.test)
        .ok_or_else(|| unknown_test(study, &view.test))?;
    study
        .result(view.scheme)
        .ok_or(SceneError::MissingScheme(view.scheme))?;
    Ok(test)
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
