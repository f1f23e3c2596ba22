//! The jig plate and the test plan (Table II): bores, ball holders, Z levels, circular tests,
//! and the evaluation moves of Section IV. All of it is data (`assets/plans/`), parsed here.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::input::{InputError, check_finite, load_toml, parse_toml};
use crate::measurement::capture::protocol::CaptureSpec;
use crate::model::Pose;

/// The most samples a plan may ask for per circle (sampled or raw): above a 1 kHz bar's count
/// on a circle of radius 300 mm at 100 mm/min (1.1 million), far above any real capture.
pub const MAX_SAMPLES_PER_CIRCLE: usize = 2_000_000;
/// The most steps of the parallelity move (one forward solve each).
pub const MAX_PARALLELITY_STEPS: usize = 1_000_000;

/// Direction of travel around a test circle, seen from above (+Z).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Counter-clockwise: the angle increases.
    Ccw,
    /// Clockwise: the angle decreases.
    Cw,
}

impl Direction {
    /// `+1` for CCW, `−1` for CW.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Ccw => 1.0,
            Direction::Cw => -1.0,
        }
    }

    /// `ccw` or `cw`.
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::Ccw => "ccw",
            Direction::Cw => "cw",
        }
    }

    /// `CCW` or `CW`, as tables head them.
    pub fn label(self) -> &'static str {
        match self {
            Direction::Ccw => "CCW",
            Direction::Cw => "CW",
        }
    }
}

/// One taper bore of the jig plate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bore {
    /// Bore number as engraved on the plate (1–9).
    pub number: u32,
    /// Bore axis position in machine coordinates (CMM-measured), mm.
    pub xy_mm: [f64; 2],
}

/// A ball holder that fits the bores.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Holder {
    /// Height of the fixed ball centre above the plate top (machine Z), mm.
    pub ball_height_mm: f64,
    /// Mean distance by which the fixed ball's centre misses its place when the holder is set
    /// in a bore again (CMM, repeated insertions), µm: a term of the uncertainty budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeatability_um: Option<f64>,
}

/// The plan's `[uncertainty]`: σ (per axis, µm) of the measurement's errors that are the same
/// for every sample of a test (or of the whole measurement), which the uncertainty budget
/// propagates. The bar's white noise is estimated from the readings; the fixed ball's seating
/// is each holder's `repeatability_um`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanUncertainty {
    /// The ball bar's calibrated length (common to every reading), µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bar_length_um: Option<f64>,
    /// A set-up error that is measured and removed: the moving ball's offset from the spindle
    /// axis, and (Conv-B) the shift of a fixed ball set under the spindle, µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_setup_um: Option<f64>,
    /// Conv-A: the shift of a fixed ball set under the spindle, not measured, µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conv_a_ball_shift_um: Option<f64>,
    /// Conv-A: the moving ball's offset from the spindle axis, not measured, µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conv_a_moving_ball_offset_um: Option<f64>,
}

/// The jig plate: bores and holders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Jig {
    /// Side of the plate, mm (for drawing).
    pub size_mm: f64,
    /// Thickness of the plate, mm (for drawing; its top is Z = 0).
    pub thickness_mm: f64,
    /// The bores.
    pub bores: Vec<Bore>,
    /// Holders by name (`short`, `long`).
    pub holders: BTreeMap<String, Holder>,
}

/// A platform height: which holder carries the fixed ball and how long the moving-ball tool is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZLevel {
    /// 1 (lowest platform) to 3 (highest).
    pub level: u32,
    /// Holder name in [`Jig::holders`].
    pub holder: String,
    /// Length of the moving-ball tool below the spindle nose, mm.
    pub tool_length_mm: f64,
}

/// One circular test of Table II.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestSpec {
    /// `a` … `o`.
    pub name: String,
    /// Bore holding the fixed ball.
    pub bore: u32,
    /// Z level (platform height).
    pub z_level: u32,
    /// Tool orientation A, degrees.
    pub a_deg: f64,
    /// Tool orientation B, degrees.
    pub b_deg: f64,
}

/// Flatness measurement of Fig. 7(a).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlatnessSpec {
    /// Commanded tool-tip Z, mm.
    pub z_mm: f64,
    /// Tool used, mm.
    pub tool_length_mm: f64,
    /// The points, mm.
    pub points_xy_mm: Vec<[f64; 2]>,
    /// The point whose height is the reference level, mm.
    pub reference_xy_mm: [f64; 2],
}

/// Parallelity measurement of Fig. 7(b): a straight move along +X.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParallelitySpec {
    /// Start of the move, mm.
    pub start_xy_mm: [f64; 2],
    /// Length of the move along +X, mm.
    pub length_mm: f64,
    /// Sampling step, mm.
    pub step_mm: f64,
    /// Commanded tool-tip Z, mm.
    pub z_mm: f64,
    /// Tool used, mm.
    pub tool_length_mm: f64,
}

/// The evaluation of Section IV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvaluationSpec {
    /// Tests re-run on the jig after calibration (the first one sets the work offset): names of
    /// the plan's tests or of `tests` below.
    pub positions: Vec<String>,
    /// Jig tests only the evaluation runs, not the calibration (a designed plan keeps the
    /// evaluation positions of the plan it started from this way).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tests: Vec<TestSpec>,
    /// Flatness points.
    pub flatness: FlatnessSpec,
    /// Parallelity move.
    pub parallelity: ParallelitySpec,
}

/// A whole test plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestPlan {
    /// Short name.
    pub name: String,
    /// What the plan is.
    #[serde(default)]
    pub description: String,
    /// Reference radius R̂, mm.
    pub radius_mm: f64,
    /// Feed along the circle, mm/min.
    pub feed_mm_per_min: f64,
    /// Directions measured for every test.
    pub directions: Vec<Direction>,
    /// Samples per circle in the standard mode.
    pub samples_per_circle: usize,
    /// Ball-bar sampling rate for the raw mode, Hz.
    pub ballbar_sample_rate_hz: f64,
    /// The jig plate.
    pub jig: Jig,
    /// Z levels.
    pub z_levels: Vec<ZLevel>,
    /// The tests, in order.
    pub tests: Vec<TestSpec>,
    /// Section IV evaluation.
    pub evaluation: EvaluationSpec,
    /// How each test's capture is run (the part program's timing, which the importer reads).
    #[serde(default)]
    pub capture: CaptureSpec,
    /// What the uncertainty budget takes for the errors of each test's set-up.
    #[serde(default)]
    pub uncertainty: PlanUncertainty,
}

/// Refuses a σ that is not one: negative, not finite, or above 10 mm (a value in another unit).
fn check_sigma(path: &Path, field: &str, v: Option<f64>) -> Result<(), InputError> {
    match v {
        Some(v) if !(v.is_finite() && (0.0..=10_000.0).contains(&v)) => Err(InputError::new(
            path,
            format!("{field}: expected a σ of 0 to 10000 µm, found {v}"),
        )),
        _ => Ok(()),
    }
}

/// The built-in plan: the 15 tests of Table II.
pub const BUILTIN_PLAN_TOML: &str = include_str!("../../assets/plans/table2.toml");

/// Everything a test needs, resolved from the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedTest {
    /// Test name.
    pub name: String,
    /// Bore number.
    pub bore: u32,
    /// Z level.
    pub z_level: u32,
    /// Holder name.
    pub holder: String,
    /// Moving-ball tool length, mm.
    pub tool_length_mm: f64,
    /// Circle centre = nominal fixed-ball position, mm.
    pub center_mm: [f64; 3],
    /// A, B, degrees.
    pub orientation_deg: [f64; 2],
    /// Work offset added to every command (the ball stays in its bore), mm.
    pub work_offset_mm: [f64; 2],
}

impl ResolvedTest {
    /// The commanded circle centre: the nominal centre plus the work offset.
    pub fn commanded_center_mm(&self) -> [f64; 3] {
        let [cx, cy, cz] = self.center_mm;
        [cx + self.work_offset_mm[0], cy + self.work_offset_mm[1], cz]
    }

    /// Commanded pose at angle `theta` (rad) on a circle of radius `radius_mm`.
    pub fn pose_at(&self, radius_mm: f64, theta: f64) -> Pose {
        self.circle(radius_mm)(theta)
    }

    /// [`Self::pose_at`] as a function of the angle, with the orientation (the same all round)
    /// computed once: what a loop over a circle's samples uses.
    pub fn circle(&self, radius_mm: f64) -> impl Fn(f64) -> Pose + use<> {
        circle_poses(
            self.commanded_center_mm(),
            [self.orientation_deg[0], self.orientation_deg[1], 0.0],
            radius_mm,
        )
    }

    /// Commanded pose at the circle centre.
    pub fn center_pose(&self) -> Pose {
        Pose::from_xyz_abc_deg(
            self.commanded_center_mm(),
            [self.orientation_deg[0], self.orientation_deg[1], 0.0],
        )
    }
}

/// The commanded pose at angle `theta` (rad) on a circle of radius `radius_mm` about
/// `center_mm` in the XY plane, the tool held at the `abc_deg` orientation all round (computed
/// once), as a function of the angle.
pub fn circle_poses(
    center_mm: [f64; 3],
    abc_deg: [f64; 3],
    radius_mm: f64,
) -> impl Fn(f64) -> Pose + use<> {
    let [cx, cy, cz] = center_mm;
    let rotation = Pose::from_xyz_abc_deg(center_mm, abc_deg).rotation;
    move |theta| Pose {
        position: nalgebra::Vector3::new(
            cx + radius_mm * theta.cos(),
            cy + radius_mm * theta.sin(),
            cz,
        ),
        rotation,
    }
}

impl TestPlan {
    /// Loads and checks a plan file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let plan: TestPlan = load_toml(path)?;
        plan.validate(path)?;
        Ok(plan)
    }

    /// Parses plan TOML text; `path` names the source in errors.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self, InputError> {
        let plan: TestPlan = parse_toml(path, text)?;
        plan.validate(path)?;
        Ok(plan)
    }

    /// The built-in Table II plan.
    pub fn builtin() -> Self {
        match Self::from_toml_str(Path::new("assets/plans/table2.toml"), BUILTIN_PLAN_TOML) {
            Ok(p) => p,
            // Compiled in and covered by a test.
            Err(e) => unreachable!("built-in plan is invalid: {e}"),
        }
    }

    fn validate(&self, path: &Path) -> Result<(), InputError> {
        let err = |m: String| Err(InputError::new(path, m));
        check_finite(
            path,
            "radius_mm",
            &[
                self.radius_mm,
                self.feed_mm_per_min,
                self.ballbar_sample_rate_hz,
            ],
        )?;
        if self.radius_mm <= 0.0 {
            return err(format!(
                "radius_mm: expected a positive radius, found {}",
                self.radius_mm
            ));
        }
        if self.feed_mm_per_min <= 0.0 || self.ballbar_sample_rate_hz <= 0.0 {
            return err(
                "feed_mm_per_min and ballbar_sample_rate_hz: expected positive values".into(),
            );
        }
        if !(8..=MAX_SAMPLES_PER_CIRCLE).contains(&self.samples_per_circle) {
            return err(format!(
                "samples_per_circle: expected 8 to {MAX_SAMPLES_PER_CIRCLE} samples per circle, found {}",
                self.samples_per_circle
            ));
        }
        // What `--raw` samples: one circle at the feed, at the bar's rate.
        let raw_seconds = std::f64::consts::TAU * self.radius_mm / (self.feed_mm_per_min / 60.0);
        let raw = raw_seconds * self.ballbar_sample_rate_hz;
        if !(raw.is_finite() && raw <= MAX_SAMPLES_PER_CIRCLE as f64) {
            return err(format!(
                "feed_mm_per_min = {}, ballbar_sample_rate_hz = {}: a circle of radius {} mm would take {raw:.3e} samples at the bar's rate; at most {MAX_SAMPLES_PER_CIRCLE} are allowed (is the feed in mm/min?)",
                self.feed_mm_per_min, self.ballbar_sample_rate_hz, self.radius_mm
            ));
        }
        if self.directions.is_empty() {
            return err("directions: expected at least one of \"ccw\", \"cw\"".into());
        }
        if self.tests.is_empty() {
            return err("tests: the plan has no circular test".into());
        }
        let mut numbers = std::collections::BTreeSet::new();
        for b in &self.jig.bores {
            check_finite(path, &format!("jig.bores (number {})", b.number), &b.xy_mm)?;
            if !numbers.insert(b.number) {
                return err(format!("jig.bores: bore number {} appears twice", b.number));
            }
        }
        for (name, h) in &self.jig.holders {
            check_finite(
                path,
                &format!("jig.holders.{name}.ball_height_mm"),
                &[h.ball_height_mm],
            )?;
            check_sigma(
                path,
                &format!("jig.holders.{name}.repeatability_um"),
                h.repeatability_um,
            )?;
        }
        let u = &self.uncertainty;
        for (field, v) in [
            ("bar_length_um", u.bar_length_um),
            ("measured_setup_um", u.measured_setup_um),
            ("conv_a_ball_shift_um", u.conv_a_ball_shift_um),
            (
                "conv_a_moving_ball_offset_um",
                u.conv_a_moving_ball_offset_um,
            ),
        ] {
            check_sigma(path, &format!("uncertainty.{field}"), v)?;
        }
        for z in &self.z_levels {
            if !self.jig.holders.contains_key(&z.holder) {
                return err(format!(
                    "z_levels (level {}): holder \"{}\" is not one of the jig's holders {:?}",
                    z.level,
                    z.holder,
                    self.jig.holders.keys().collect::<Vec<_>>()
                ));
            }
            check_finite(
                path,
                &format!("z_levels (level {}).tool_length_mm", z.level),
                &[z.tool_length_mm],
            )?;
        }
        let mut seen = std::collections::BTreeSet::new();
        let all = self
            .tests
            .iter()
            .enumerate()
            .map(|(i, t)| (format!("tests[{i}]"), t))
            .chain(
                self.evaluation
                    .tests
                    .iter()
                    .enumerate()
                    .map(|(i, t)| (format!("evaluation.tests[{i}]"), t)),
            );
        for (at, t) in all {
            if !seen.insert(t.name.clone()) {
                return err(format!("{at}: test name \"{}\" appears twice", t.name));
            }
            check_finite(
                path,
                &format!("{at} ({}) orientation", t.name),
                &[t.a_deg, t.b_deg],
            )?;
            if !self.jig.bores.iter().any(|b| b.number == t.bore) {
                return err(format!(
                    "{at} ({}): bore {} is not on the jig plate",
                    t.name, t.bore
                ));
            }
            if !self.z_levels.iter().any(|z| z.level == t.z_level) {
                return err(format!(
                    "{at} ({}): z_level {} is not defined in z_levels",
                    t.name, t.z_level
                ));
            }
        }
        if self.evaluation.positions.is_empty() {
            return err(
                "evaluation.positions: expected at least one test to evaluate (the first sets the work offset)".into(),
            );
        }
        let mut listed = std::collections::BTreeSet::new();
        for p in &self.evaluation.positions {
            if !listed.insert(p) {
                return err(format!("evaluation.positions: \"{p}\" is listed twice"));
            }
            if !seen.contains(p) {
                return err(format!(
                    "evaluation.positions: \"{p}\" is not a test of this plan"
                ));
            }
        }
        let f = &self.evaluation.flatness;
        if f.points_xy_mm.len() < 2 {
            return err("evaluation.flatness.points_xy_mm: expected at least 2 points".into());
        }
        let pa = &self.evaluation.parallelity;
        if !(pa.length_mm > 0.0 && pa.step_mm > 0.0) {
            return err("evaluation.parallelity: expected positive length_mm and step_mm".into());
        }
        let c = &self.capture;
        check_finite(
            path,
            "capture (feed_in_mm, dwell_s, acceleration_mm_s2, trim_deg)",
            &[c.feed_in_mm, c.dwell_s, c.acceleration_mm_s2, c.trim_deg],
        )?;
        if !(0.1..=1.5).contains(&c.feed_in_mm) {
            return err(format!(
                "capture.feed_in_mm: expected 0.1 to 1.5 mm (the bar reads the feed-in within its ±2 mm range), found {}",
                c.feed_in_mm
            ));
        }
        if !(0.2..=60.0).contains(&c.dwell_s) {
            return err(format!(
                "capture.dwell_s: expected 0.2 to 60 s, found {}",
                c.dwell_s
            ));
        }
        let v = self.feed_mm_per_min / 60.0;
        if !(c.acceleration_mm_s2 >= v * v / c.feed_in_mm && c.acceleration_mm_s2 <= 1e6) {
            return err(format!(
                "capture.acceleration_mm_s2: expected at least {:.1} mm/s² (the feed-in must reach the feed) and at most 1e6, found {}",
                v * v / c.feed_in_mm,
                c.acceleration_mm_s2
            ));
        }
        let ramp_deg = (v * v / (2.0 * c.acceleration_mm_s2) / self.radius_mm).to_degrees();
        if !(c.trim_deg > ramp_deg && c.trim_deg < 45.0) {
            return err(format!(
                "capture.trim_deg: expected more than the acceleration ramp ({ramp_deg:.3}°) and less than 45°, found {}",
                c.trim_deg
            ));
        }
        let steps = pa.length_mm / pa.step_mm;
        if !(steps.is_finite() && steps <= MAX_PARALLELITY_STEPS as f64) {
            return err(format!(
                "evaluation.parallelity: length_mm / step_mm = {steps:.3e} steps; at most {MAX_PARALLELITY_STEPS} are allowed"
            ));
        }
        Ok(())
    }

    /// Resolves a test by name.
    pub fn resolve(&self, name: &str) -> Option<ResolvedTest> {
        let t = self
            .tests
            .iter()
            .chain(&self.evaluation.tests)
            .find(|t| t.name == name)?;
        self.resolve_spec(t)
    }

    /// The test names, in plan order.
    pub fn test_names(&self) -> Vec<String> {
        self.tests.iter().map(|t| t.name.clone()).collect()
    }

    /// Resolves every test, in plan order.
    pub fn resolved_tests(&self) -> Vec<ResolvedTest> {
        self.tests
            .iter()
            .filter_map(|t| self.resolve_spec(t))
            .collect()
    }

    /// Resolves one test specification against the jig and the Z levels.
    pub fn resolve_spec(&self, t: &TestSpec) -> Option<ResolvedTest> {
        let bore = self.jig.bores.iter().find(|b| b.number == t.bore)?;
        let level = self.z_levels.iter().find(|z| z.level == t.z_level)?;
        let holder = self.jig.holders.get(&level.holder)?;
        Some(ResolvedTest {
            name: t.name.clone(),
            bore: t.bore,
            z_level: t.z_level,
            holder: level.holder.clone(),
            tool_length_mm: level.tool_length_mm,
            center_mm: [bore.xy_mm[0], bore.xy_mm[1], holder.ball_height_mm],
            orientation_deg: [t.a_deg, t.b_deg],
            work_offset_mm: [0.0, 0.0],
        })
    }

    /// Samples per circle at the ball bar's native rate (the raw mode): circumference / feed × rate.
    pub fn raw_samples_per_circle(&self) -> usize {
        let seconds = std::f64::consts::TAU * self.radius_mm / (self.feed_mm_per_min / 60.0);
        (seconds * self.ballbar_sample_rate_hz).round() as usize
    }
}
