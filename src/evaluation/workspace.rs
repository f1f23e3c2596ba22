//! The workspace accuracy map (Fig. 7 generalised): the tool tip's position and orientation
//! error over the commandable workspace when the controller runs an identified model on the
//! real machine, at a grid of points on planes through the Z range. For a simulated study the
//! error is against the truth; for any identification the ±1σ of the tip position follows from
//! the parameters' covariance (`σ_p = √trace(J C Jᵀ)`, `J = ∂p/∂K` at the point).

use nalgebra::SMatrix;
use serde::Serialize;

use crate::calibration::Uncertainty;
use crate::calibration::sensitivity::tip_sensitivity;
use crate::model::controller::StrutModel;
use crate::model::params::{KinematicParams, PlatformErrors};
use crate::model::{Machine, Pose};

/// Grid points per side of each plane (those outside the workspace radius are left out).
pub const GRID_SIDE: usize = 9;
/// Planes through the Z range (the lowest, the middle, the highest).
pub const PLANES: usize = 3;

/// One point of the map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkspacePoint {
    /// Commanded tool-tip position (reference tool, A = B = 0), mm.
    pub xyz_mm: [f64; 3],
    /// Actual − commanded tip position against the truth, µm (`None` without a truth).
    pub error_um: Option<[f64; 3]>,
    /// Its length, µm.
    pub position_error_um: Option<f64>,
    /// Orientation error angle against the truth, µrad.
    pub orientation_error_urad: Option<f64>,
    /// ±1σ of the tip position from the identification's covariance, µm (`None` without one).
    pub sigma_um: Option<f64>,
}

/// The map of one model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkspaceMap {
    /// The Z of each plane, mm.
    pub planes_z_mm: Vec<f64>,
    /// Every reachable grid point, plane by plane.
    pub points: Vec<WorkspacePoint>,
    /// Largest position error against the truth, µm.
    pub worst_um: Option<f64>,
    /// RMS position error, µm.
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
    /// The smallest and largest value a map of it shows (see [`WorkspacePoint::shown_um`]): its
    /// colour scale, so that a nearly uniform error (a blind direction's offset) still shows
    /// its shape. `None` when no point has a value.
    pub fn shown_range_um(&self, sigma: bool) -> Option<(f64, f64)> {
        let mut values = self.points.iter().filter_map(|p| p.shown_um(sigma));
        let first = values.next()?;
        Some(values.fold((first, first), |(l, h), v| (l.min(v), h.max(v))))
    }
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

/// The map of `model` run on the real machine (`truth`, when known), with the ±1σ from
/// `uncertainty` (when there is one).
pub fn workspace_map(
    machine: &Machine,
    model: &KinematicParams,
    truth: Option<&Truth<'_>>,
    uncertainty: Option<&Uncertainty>,
) -> WorkspaceMap {
    let tool = machine.workspace.reference_tool_mm;
    let controller = StrutModel::new(machine, tool, model);
    let real = truth.map(|t| StrutModel::real(machine, tool, t.params, t.platform));
    let model_geometry = model.apply_to(&machine.geometry(tool));
    let covariance = uncertainty.and_then(Uncertainty::covariance_mm2);
    let (planes_z_mm, grid_points) = grid(machine);
    let points: Vec<WorkspacePoint> = grid_points
        .iter()
        .map(|&xyz| {
            let pose = Pose::from_xyz_abc_deg(xyz, [0.0; 3]);
            let actual = real.as_ref().and_then(|r| {
                let lengths = controller.command(&pose);
                r.realise(&lengths, &pose).ok().map(|s| s.pose)
            });
            let error_um = actual.map(|a| {
                let d = (a.position - pose.position) * 1e3;
                [d.x, d.y, d.z]
            });
            let orientation_error_urad = actual.map(|a| a.distance_to(&pose).1 * 1e6);
            let sigma_um = covariance.as_ref().and_then(|c| {
                let j = tip_sensitivity(&model_geometry, &pose)?;
                let var: SMatrix<f64, 3, 3> = j * c * j.transpose();
                Some(var.trace().max(0.0).sqrt() * 1e3)
            });
            WorkspacePoint {
                xyz_mm: xyz,
                position_error_um: error_um.map(|e| e.iter().map(|v| v * v).sum::<f64>().sqrt()),
                error_um,
                orientation_error_urad,
                sigma_um,
            }
        })
        .collect();
    let worst =
        |f: fn(&WorkspacePoint) -> Option<f64>| points.iter().filter_map(f).reduce(f64::max);
    let rms = |f: fn(&WorkspacePoint) -> Option<f64>| {
        let v: Vec<f64> = points.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
    };
    WorkspaceMap {
        planes_z_mm,
        worst_um: worst(|p| p.position_error_um),
        rms_um: rms(|p| p.position_error_um),
        worst_orientation_urad: worst(|p| p.orientation_error_urad),
        rms_orientation_urad: rms(|p| p.orientation_error_urad),
        worst_sigma_um: worst(|p| p.sigma_um),
        points,
    }
}
