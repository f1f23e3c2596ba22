//! The part program of each test's capture, in plain RS-274 as LinuxCNC's interpreter reads it
//! (mm, absolute, XY plane, exact-path mode, incremental arc centres I J). It runs the timeline
//! of [`crate::measurement::capture::protocol`]: one rapid to the start pose at `R + f` on +X of
//! the circle centre with the test's orientation, a stop for the operator to fit the bar and
//! start the capture, a dwell, the radial feed-in of `f`, a dwell, each direction's full circle
//! (G03 CCW, G02 CW) from angle 0 with a dwell after it, the feed-out and a dwell, and a stop.
//! Coordinates are the tool tip (the moving ball's centre) in the machine frame; A and B are
//! held through the circle, C is 0.

use crate::measurement::plan::{Direction, ResolvedTest, TestPlan};
use crate::model::Machine;

/// Numbers as the program writes them: enough digits for a micrometre, no exponent.
fn num(v: f64) -> String {
    format!("{:.4}", if v.abs() < 5e-5 { 0.0 } else { v })
}

/// The comment text of a line: RS-274 ends a comment at `)`, so none may be inside.
fn comment(text: &str) -> String {
    format!("({})", text.replace(['(', ')'], "'"))
}

/// The capture program of `test`.
pub fn capture_program(
    machine: &Machine,
    plan: &TestPlan,
    test: &ResolvedTest,
    version: &str,
) -> String {
    let r = plan.radius_mm;
    let c = &plan.capture;
    let f = c.feed_in_mm;
    let [cx, cy, cz] = test.commanded_center_mm();
    let [a, b] = test.orientation_deg;
    let feed = plan.feed_mm_per_min;
    let dwell = c.dwell_s;
    let bore_xy = plan
        .jig
        .bores
        .iter()
        .find(|bore| bore.number == test.bore)
        .map_or([cx, cy], |bore| bore.xy_mm);
    let height = plan
        .jig
        .holders
        .get(&test.holder)
        .map_or(cz, |h| h.ball_height_mm);
    let mut p = String::new();
    let mut line = |text: String| {
        p.push_str(&text);
        p.push('\n');
    };
    line("%".into());
    line(comment(&format!(
        "hexacal {version} capture program: test {} of plan {}, machine {}",
        test.name, plan.name, machine.name
    )));
    line(comment(&format!(
        "set up: the {} holder in bore {} at X{} Y{}, fixed ball {} mm above the plate top",
        test.holder,
        test.bore,
        num(bore_xy[0]),
        num(bore_xy[1]),
        num(height)
    )));
    line(comment(&format!(
        "set up: the moving-ball tool, {} mm below the spindle nose; the controller's control point is its ball centre",
        num(test.tool_length_mm)
    )));
    line(comment(&format!(
        "set up: a ball bar of {} mm; sample at {} Hz from before cycle start to after the last dwell",
        num(r),
        plan.ballbar_sample_rate_hz
    )));
    line(comment(&format!(
        "circle: centre X{} Y{} Z{}, A{} B{}, radius {} mm at F{}; feed-in {} mm, dwells {} s",
        num(cx),
        num(cy),
        num(cz),
        num(a),
        num(b),
        num(r),
        num(feed),
        num(f),
        num(dwell)
    )));
    line("G21 G90 G17 G40 G49 G94 G61".into());
    line(comment(
        "approach: one rapid to the start pose; clear the path first",
    ));
    line(format!(
        "G0 X{} Y{} Z{} A{} B{} C0",
        num(cx + r + f),
        num(cy),
        num(cz),
        num(a),
        num(b)
    ));
    line(format!(
        "M0 {}",
        comment("fit the bar between the balls, start the capture, then cycle start")
    ));
    line(format!("G4 P{}", num(dwell)));
    line(format!(
        "G1 X{} F{} {}",
        num(cx + r),
        num(feed),
        comment("feed-in")
    ));
    line(format!("G4 P{}", num(dwell)));
    for d in &plan.directions {
        let (g, name) = match d {
            Direction::Ccw => ("G3", "CCW circle"),
            Direction::Cw => ("G2", "CW circle"),
        };
        line(format!(
            "{g} X{} Y{} I{} J0 F{} {}",
            num(cx + r),
            num(cy),
            num(-r),
            num(feed),
            comment(name)
        ));
        line(format!("G4 P{}", num(dwell)));
    }
    line(format!(
        "G1 X{} F{} {}",
        num(cx + r + f),
        num(feed),
        comment("feed-out")
    ));
    line(format!("G4 P{}", num(dwell)));
    line(format!(
        "M0 {}",
        comment("stop the capture, then remove the bar")
    ));
    line("M2".into());
    line("%".into());
    p
}
