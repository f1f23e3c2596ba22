//! A blind direction shown on the machine: the machine moved along one of the scheme's blind
//! directions (magnified like the errors, ×M), running the same commanded circle, with its
//! ball-bar reading beside it, which does not change to first order; and, for contrast, the
//! weakest direction the scheme does see, with its σ. For a conventional scheme the fixed ball
//! is set under the spindle, so it moves with the machine; on the jig it stays in its bore.

use glam::Vec2;

use super::{Anchor, Label, Scene, ViewState};
use crate::measurement::{ResolvedTest, Scheme};
use crate::model::controller::StrutModel;
use crate::model::params::{KinematicParams, PARAM_COUNT, ParamVector, param_name};
use crate::model::{Machine, Pose};
use crate::study::Study;

/// How far along the direction the animation goes (before magnification), µm.
pub const BLIND_STEP_UM: f64 = 10.0;

/// Which direction the picture moves the machine along, and how far (−1 … 1 of the step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlindView {
    /// Index into the scheme's blind directions; their count means the weakest observable
    /// direction.
    pub direction: usize,
    /// Where along it, −1 … 1 of [`BLIND_STEP_UM`].
    pub amount: f32,
}

/// One direction to show.
#[derive(Clone, Debug, PartialEq)]
pub struct ShownDirection {
    /// What it is.
    pub name: String,
    /// Unit vector over the 24 parameters.
    pub vector: ParamVector,
    /// For the weakest observable direction, the identification's σ along it, µm.
    pub sigma_um: Option<f64>,
}

/// The scheme's blind directions, then its weakest observable one.
pub fn directions(study: &Study, scheme: Scheme) -> Vec<ShownDirection> {
    let Some(id) = study.result(scheme).and_then(|r| r.identification.as_ref()) else {
        return Vec::new();
    };
    let o = &id.observability;
    let mut out: Vec<ShownDirection> = o
        .blind_directions
        .iter()
        .map(|b| {
            let mut v = ParamVector::zeros();
            for (name, c) in &b.components {
                if let Some(i) = (0..PARAM_COUNT).find(|&i| param_name(i) == *name) {
                    v[i] = *c;
                }
            }
            ShownDirection {
                name: format!("blind: {}", short_name(&b.name)),
                vector: v,
                sigma_um: None,
            }
        })
        .collect();
    if let Some(w) = o.basis.last()
        && o.min_singular_value > 0.0
    {
        out.push(ShownDirection {
            name: "the weakest direction it sees".into(),
            vector: *w,
            // Its σ from the stated covariance (the whole uncertainty budget).
            sigma_um: id
                .uncertainty
                .covariance_mm2()
                .map(|c| (w.transpose() * c * w)[(0, 0)].max(0.0).sqrt() * 1e3),
        });
    }
    out
}

/// A blind direction's name without its formula in brackets.
fn short_name(name: &str) -> &str {
    name.split(" (").next().unwrap_or(name)
}

/// The displacement of the truth the picture draws, mm (magnified ×M), when it shows one.
pub fn shown_shift(study: &Study, view: &ViewState) -> Option<ParamVector> {
    let b = view.blind?;
    let d = directions(study, view.scheme)
        .into_iter()
        .nth(b.direction)?;
    Some(d.vector * (f64::from(b.amount) * BLIND_STEP_UM * 1e-3 * f64::from(view.magnification)))
}

/// Where the fixed ball is: under the spindle as the machine `real` places it (conventional
/// set-up), or in the jig's bore.
pub fn fixed_ball(
    test: &ResolvedTest,
    scheme: Scheme,
    controller: &StrutModel,
    real: &StrutModel,
) -> [f64; 3] {
    if scheme.ball_under_spindle() {
        let centre = test.center_pose();
        if let Ok(s) = real.realise(&controller.command(&centre), &centre) {
            let p = s.pose.position;
            return [p.x, p.y, p.z];
        }
    }
    test.center_mm
}

/// The ball bar's first-order reading change at `pose_at` for ±[`BLIND_STEP_UM`] along `v`
/// about the design machine (a central difference), µm.
fn first_order_reading_um(
    machine: &Machine,
    test: &ResolvedTest,
    scheme: Scheme,
    commanded: &Pose,
    v: &ParamVector,
) -> Option<f64> {
    let tool = test.tool_length_mm;
    let controller = StrutModel::new(machine, tool, &KinematicParams::zero());
    let reading = |s: f64| -> Option<f64> {
        let params = KinematicParams::from_vector(&(v * (s * BLIND_STEP_UM * 1e-3)));
        let real = StrutModel::new(machine, tool, &params);
        let tip = real
            .realise(&controller.command(commanded), commanded)
            .ok()?
            .pose
            .position;
        let ball = fixed_ball(test, scheme, &controller, &real);
        Some((tip - nalgebra::Vector3::from(ball)).norm())
    };
    Some((reading(1.0)? - reading(-1.0)?) / 2.0 * 1e3)
}

/// The lines saying what is shown, under the title.
pub fn add_text(scene: &mut Scene, study: &Study, test: &ResolvedTest, view: &ViewState) {
    let Some(b) = view.blind else { return };
    let Some(d) = directions(study, view.scheme).into_iter().nth(b.direction) else {
        return;
    };
    let theta = f64::from(view.angle_deg).to_radians();
    let commanded = test.pose_at(study.plan.radius_mm, theta);
    let change = first_order_reading_um(&study.machine, test, view.scheme, &commanded, &d.vector);
    let mut lines = vec![
        format!("{} · {}", view.scheme.label(), d.name),
        format!(
            "the machine moved {:+.1} µm along it (shown ×{})",
            f64::from(b.amount) * BLIND_STEP_UM,
            view.magnification
        ),
    ];
    lines.push(match change {
        Some(c) => format!(
            "ball-bar reading, first order for {BLIND_STEP_UM} µm: {:+.4} µm{}",
            c,
            d.sigma_um
                .map_or(String::new(), |s| format!(" · σ along it {s:.1} µm"))
        ),
        None => "ball-bar reading: the pose cannot be solved".into(),
    });
    for (k, text) in lines.into_iter().enumerate() {
        scene.labels.push(Label {
            text,
            anchor: Anchor::Screen(Vec2::new(16.0, 124.0 + 22.0 * k as f32)),
            size_px: 15.0,
            color: [150, 40, 30, 255],
            occlusion_margin_mm: None,
        });
    }
}
