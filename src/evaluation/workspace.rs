//! The workspace accuracy map (Fig. 7 generalised): where the tool tip goes over the
//! commandable workspace when the controller runs an identified model on the real machine, at
//! a grid of points on planes through the Z range, for every tool of the plan and the tool
//! orientations of its range (A and B at their extremes), **after the work offset is zeroed**:
//! touching off at the plan's first test of each tool removes a constant (the blind common Z
//! shift of the base among it), which is stated apart. For a simulated study the error is
//! against the truth; for any identification the ±1σ of that zeroed error follows from the
//! honest covariance of the parameters and of the platform joints' ΔP
//! ([`crate::calibration::coverage::TipCovariance`]).

use nalgebra::{DMatrix, Vector3};
use serde::Serialize;

use crate::calibration::Identification;
use crate::calibration::coverage::TipCovariance;
use crate::calibration::sensitivity::tip_sensitivity;
use crate::measurement::TestPlan;
use crate::model::controller::StrutModel;
use crate::model::params::{KinematicParams, ParamVector, PlatformErrors};
use crate::model::{Machine, Pose};

/// Grid points per side of each plane (those outside the workspace radius are left out).
pub const GRID_SIDE: usize = 9;
/// Planes through the Z range (the lowest, the middle, the highest).
pub const PLANES: usize = 3;

/// One point of the map: a position, a tool and an orientation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkspacePoint {
    /// Commanded tool-tip position, mm.
    pub xyz_mm: [f64; 3],
    /// Commanded A and B, degrees.
    pub ab_deg: [f64; 2],
    /// The tool's length, mm.
    pub tool_mm: f64,
    /// Actual − commanded tip position against the truth, the work offset zeroed, µm (`None`
    /// without a truth).
    pub error_um: Option<[f64; 3]>,
    /// Its length, µm.
    pub position_error_um: Option<f64>,
    /// Orientation error angle against the truth, µrad (no offset removes it).
    pub orientation_error_urad: Option<f64>,
    /// ±1σ of the zeroed tip position, µm (`None` without a covariance).
    pub sigma_um: Option<f64>,
}

/// What touching off removes for one tool: the error at its reference pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkOffset {
    /// The tool's length, mm.
    pub tool_mm: f64,
    /// The test whose centre it is zeroed at.
    pub reference: String,
    /// The offset removed (the tip error there against the truth), µm.
    pub offset_um: Option<[f64; 3]>,
    /// Of it, what the directions the tests cannot see moved the tip (the blind common Z
    /// shift of the base for Proposed), µm.
    pub blind_um: Option<[f64; 3]>,
}

/// The map of one model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkspaceMap {
    /// The Z of each plane, mm.
    pub planes_z_mm: Vec<f64>,
    /// The tools, mm.
    pub tools_mm: Vec<f64>,
    /// The orientations (A, B), degrees.
    pub orientations_deg: Vec<[f64; 2]>,
    /// Every reachable point, plane by plane, then tool and orientation.
    pub points: Vec<WorkspacePoint>,
    /// Per tool, the offset zeroed.
    pub offsets: Vec<WorkOffset>,
    /// Largest zeroed position error against the truth, µm.
    pub worst_um: Option<f64>,
    /// RMS zeroed position error, µm.
    pub rms_um: Option<f64>,
    /// Largest orientation error, µrad.
    pub worst_orientation_urad: Option<f64>,
    /// RMS orientation error, µrad.
    pub rms_orientation_urad: Option<f64>,
    /// Largest ±1σ, µm.
    pub worst_sigma_um: Option<f64>,
}

impl WorkspacePoint {
    /// What a map of it shows: its ±1σ (`sigma`, measured data) or its error against the truth.
    pub fn shown_um(&self, sigma: bool) -> Option<f64> {
        if sigma {
            self.sigma_um
        } else {
            self.position_error_um
        }
    }
}

impl WorkspaceMap {
    /// Per grid position (plane by plane), the largest value over the tools and orientations
    /// that a map shows (see [`WorkspacePoint::shown_um`]): what a plane's plot colours.
    pub fn worst_per_position(&self, sigma: bool) -> Vec<([f64; 3], f64)> {
        let mut out: Vec<([f64; 3], f64)> = Vec::new();
        for p in &self.points {
            let Some(v) = p.shown_um(sigma) else {
                continue;
            };
            match out.iter_mut().find(|(xyz, _)| *xyz == p.xyz_mm) {
                Some((_, w)) => *w = w.max(v),
                None => out.push((p.xyz_mm, v)),
            }
        }
        out
    }

    /// The smallest and largest value [`Self::worst_per_position`] gives: the colour scale, so
    /// that a nearly uniform error still shows its shape. `None` when no point has a value.
    pub fn shown_range_um(&self, sigma: bool) -> Option<(f64, f64)> {
        let values = self.worst_per_position(sigma);
        let first = values.first()?.1;
        Some(
            values
                .iter()
                .fold((first, first), |(l, h), (_, v)| (l.min(*v), h.max(*v))),
        )
    }

    /// The top of the colour scale every view of the map uses, µm: the largest value shown
    /// rounded up to 1, 2 or 5 of its decade. The scale starts at zero, so that a spread of a
    /// few µm over a large error does not look like a large spread.
    pub fn colour_scale_um(&self, sigma: bool) -> Option<f64> {
        let (_, top) = self.shown_range_um(sigma)?;
        Some(crate::report::round_up_1_2_5(top.max(1e-3)))
    }

    /// Worst, RMS and worst ±1σ of the points of one tool and orientation, µm.
    pub fn figures_of(&self, tool_mm: f64, ab_deg: [f64; 2]) -> [Option<f64>; 3] {
        let of = |p: &&WorkspacePoint| p.tool_mm == tool_mm && p.ab_deg == ab_deg;
        let errors: Vec<f64> = self
            .points
            .iter()
            .filter(of)
            .filter_map(|p| p.position_error_um)
            .collect();
        let sigma = self
            .points
            .iter()
            .filter(of)
            .filter_map(|p| p.sigma_um)
            .reduce(f64::max);
        [errors.iter().copied().reduce(f64::max), rms(&errors), sigma]
    }
}

fn rms(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
}

/// The real machine, when the truth is known.
pub struct Truth<'a> {
    /// ΔL and ΔQ.
    pub params: &'a KinematicParams,
    /// ΔP.
    pub platform: &'a PlatformErrors,
}

/// The grid: `GRID_SIDE` × `GRID_SIDE` points across the workspace diameter on each plane, kept
/// where they lie within the radius and the machine reaches them with the nominal model.
pub fn grid(machine: &Machine) -> (Vec<f64>, Vec<[f64; 3]>) {
    let ws = &machine.workspace;
    let tool = ws.reference_tool_mm;
    let nominal = machine.geometry(tool);
    let planes: Vec<f64> = (0..PLANES)
        .map(|k| ws.z_min_mm + (ws.z_max_mm - ws.z_min_mm) * k as f64 / (PLANES - 1) as f64)
        .collect();
    let half = (GRID_SIDE - 1) as f64 / 2.0;
    let mut points = Vec::new();
    for &z in &planes {
        for i in 0..GRID_SIDE {
            for j in 0..GRID_SIDE {
                let x = ws.radius_mm * (i as f64 - half) / half;
                let y = ws.radius_mm * (j as f64 - half) / half;
                if x.hypot(y) > ws.radius_mm + 1e-9 {
                    continue;
                }
                let pose = Pose::from_xyz_abc_deg([x, y, z], [0.0; 3]);
                if machine.check_reachable(&nominal, &pose).is_ok() {
                    points.push([x, y, z]);
                }
            }
        }
    }
    (planes, points)
}

/// A tool's length (mm), the test it is zeroed at and that test's centre pose.
type ToolReference = (f64, String, Pose);

/// The plan's tools, each with the test it is zeroed at (its first, evaluation positions
/// first), and the orientations of its range: A = B = 0 and each of A and B at its extremes.
/// A plan with no test gives the machine's reference tool, zeroed at the workspace's centre.
fn tools_and_orientations(
    machine: &Machine,
    plan: &TestPlan,
) -> (Vec<ToolReference>, Vec<[f64; 2]>) {
    let mut tests = plan.resolved_tests();
    let position = |name: &str| {
        plan.evaluation
            .positions
            .iter()
            .position(|p| p == name)
            .unwrap_or(usize::MAX)
    };
    tests.sort_by_key(|t| position(&t.name));
    let mut tools: Vec<ToolReference> = Vec::new();
    for t in &tests {
        if !tools.iter().any(|(l, _, _)| *l == t.tool_length_mm) {
            tools.push((t.tool_length_mm, t.name.clone(), t.center_pose()));
        }
    }
    if tools.is_empty() {
        let ws = &machine.workspace;
        let z = 0.5 * (ws.z_min_mm + ws.z_max_mm);
        tools.push((
            ws.reference_tool_mm,
            "the workspace centre".into(),
            Pose::from_xyz_abc_deg([0.0, 0.0, z], [0.0; 3]),
        ));
    }
    let range = |k: usize| {
        tests.iter().fold((0.0f64, 0.0f64), |(lo, hi), t| {
            (lo.min(t.orientation_deg[k]), hi.max(t.orientation_deg[k]))
        })
    };
    let (a, b) = (range(0), range(1));
    let mut orientations = vec![[0.0, 0.0]];
    for o in [[a.0, 0.0], [a.1, 0.0], [0.0, b.0], [0.0, b.1]] {
        if !orientations.contains(&o) {
            orientations.push(o);
        }
    }
    (tools, orientations)
}

/// The map of `model` (identified by `id`, when it was) run on the real machine (`truth`, when
/// known), over `plan`'s tools and orientations.
pub fn workspace_map(
    machine: &Machine,
    plan: &TestPlan,
    model: &KinematicParams,
    truth: Option<&Truth<'_>>,
    id: Option<&Identification>,
) -> WorkspaceMap {
    let tip = id.and_then(|id| id.uncertainty.tip_covariance());
    let blind = id.and_then(|id| blind_part(id, truth?.params));
    let (planes_z_mm, grid_points) = grid(machine);
    let (tools, orientations) = tools_and_orientations(machine, plan);
    let mut points = Vec::new();
    let mut offsets = Vec::new();
    for (tool, reference, reference_pose) in &tools {
        let controller = StrutModel::new(machine, *tool, model);
        let real = truth.map(|t| StrutModel::real(machine, *tool, t.params, t.platform));
        let nominal = machine.geometry(*tool);
        // Where the tip goes at `pose`, against where it was commanded, and `F` there.
        let at = |pose: &Pose| {
            let actual = real.as_ref().and_then(|r| {
                r.realise(&controller.command(pose), pose)
                    .ok()
                    .map(|s| s.pose)
            });
            let f = tip
                .as_ref()
                .and(TipCovariance::map(&controller.geometry, pose));
            (actual, f)
        };
        let (actual0, f0) = at(reference_pose);
        let offset = actual0.map(|a| a.position - reference_pose.position);
        offsets.push(WorkOffset {
            tool_mm: *tool,
            reference: reference.clone(),
            offset_um: offset.map(|o| um(&o)),
            blind_um: blind.and_then(|b| {
                let j = tip_sensitivity(&controller.geometry, reference_pose)?;
                Some(um(&(j * b)))
            }),
        });
        for &xyz in &grid_points {
            for ab in &orientations {
                let pose = Pose::from_xyz_abc_deg(xyz, [ab[0], ab[1], 0.0]);
                if machine.check_reachable(&nominal, &pose).is_err() {
                    continue;
                }
                let (actual, f) = at(&pose);
                let error = actual
                    .zip(offset)
                    .map(|(a, o)| a.position - pose.position - o);
                let sigma_um = match (&tip, f, &f0) {
                    (Some(tip), Some(f), Some(f0)) => {
                        let d: DMatrix<f64> = f - f0;
                        Some(tip.of(&d).trace().max(0.0).sqrt() * 1e3)
                    }
                    _ => None,
                };
                points.push(WorkspacePoint {
                    xyz_mm: xyz,
                    ab_deg: *ab,
                    tool_mm: *tool,
                    error_um: error.map(|e| um(&e)),
                    position_error_um: error.map(|e| e.norm() * 1e3),
                    orientation_error_urad: actual.map(|a| a.distance_to(&pose).1 * 1e6),
                    sigma_um,
                });
            }
        }
    }
    // Plane by plane, as the grid is.
    points.sort_by(|a, b| a.xyz_mm[2].total_cmp(&b.xyz_mm[2]));
    let worst =
        |f: fn(&WorkspacePoint) -> Option<f64>| points.iter().filter_map(f).reduce(f64::max);
    let all = |f: fn(&WorkspacePoint) -> Option<f64>| {
        rms(&points.iter().filter_map(f).collect::<Vec<_>>())
    };
    WorkspaceMap {
        planes_z_mm,
        tools_mm: tools.iter().map(|(t, _, _)| *t).collect(),
        orientations_deg: orientations,
        worst_um: worst(|p| p.position_error_um),
        rms_um: all(|p| p.position_error_um),
        worst_orientation_urad: worst(|p| p.orientation_error_urad),
        rms_orientation_urad: all(|p| p.orientation_error_urad),
        worst_sigma_um: worst(|p| p.sigma_um),
        offsets,
        points,
    }
}

/// mm → µm, as an array.
fn um(v: &Vector3<f64>) -> [f64; 3] {
    [v.x * 1e3, v.y * 1e3, v.z * 1e3]
}

/// The part of `truth − identified` the tests cannot see (outside the observable subspace);
/// `None` where the identification has lost its basis (one read back from a file).
fn blind_part(id: &Identification, truth: &KinematicParams) -> Option<ParamVector> {
    let o = &id.observability;
    if o.basis.len() != o.rank {
        return None;
    }
    let d = truth.to_vector() - id.params.to_vector();
    let seen: ParamVector = o.basis.iter().map(|v| v * v.dot(&d)).sum();
    Some(d - seen)
}
