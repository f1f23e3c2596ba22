//! Measured ball-bar traces and their files: a `manifest.toml` naming each trace's test,
//! direction, holder, centre and orientation, and one CSV per trace (`angle_deg,deviation_um`).
//! Format documented in docs/file-formats.md; every problem is reported with file, line and column.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::input::{InputError, check_finite, load_toml};
use crate::measurement::plan::Direction;
use crate::measurement::scheme::Scheme;
use crate::measurement::trace_checks::{
    MAX_TRACES, check_samples, check_spreads, check_unique, entry_path,
};
use crate::measurement::trace_csv::{TraceSamples, read_trace_csv};
use crate::model::{KinematicParams, STRUTS};

/// Identifier of the manifest format.
pub const MANIFEST_FORMAT: &str = "hexacal-traces/1";
/// File name of the manifest in a trace folder.
pub const MANIFEST_NAME: &str = "manifest.toml";

/// One circle measured in one direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Test name (`a` … `o`).
    pub test: String,
    /// Direction of travel.
    pub direction: Direction,
    /// Holder carrying the fixed ball.
    pub holder: String,
    /// Moving-ball tool length, mm.
    pub tool_length_mm: f64,
    /// Commanded circle centre, mm.
    pub center_mm: [f64; 3],
    /// Commanded orientation A, B, degrees.
    pub orientation_deg: [f64; 2],
    /// Where the fixed ball is known to be, mm (the jig's CMM position; for the conventional
    /// procedures the commanded centre).
    pub fixed_ball_mm: [f64; 3],
    /// Commanded angle of each sample, degrees, measured from +X, counter-clockwise.
    pub angles_deg: Vec<f64>,
    /// Measured bar length minus the reference radius, µm.
    pub deviation_um: Vec<f64>,
}

/// The traces of one scheme's measurement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceSet {
    /// The measurement procedure.
    pub scheme: Scheme,
    /// Plan name.
    pub plan: String,
    /// Machine name.
    pub machine: String,
    /// Reference radius R̂, mm.
    pub radius_mm: f64,
    /// The parameters the controller used while measuring (zero: design values).
    pub controller: KinematicParams,
    /// The traces.
    pub traces: Vec<Trace>,
}

impl Trace {
    /// A trace of `test` in `direction`: its holder, tool, commanded centre and orientation,
    /// with the fixed ball at `fixed_ball_mm` and these samples.
    pub fn of_test(
        test: &crate::measurement::plan::ResolvedTest,
        direction: Direction,
        fixed_ball_mm: [f64; 3],
        angles_deg: Vec<f64>,
        deviation_um: Vec<f64>,
    ) -> Self {
        Self {
            test: test.name.clone(),
            direction,
            holder: test.holder.clone(),
            tool_length_mm: test.tool_length_mm,
            center_mm: test.commanded_center_mm(),
            orientation_deg: test.orientation_deg,
            fixed_ball_mm,
            angles_deg,
            deviation_um,
        }
    }
}

impl TraceSet {
    /// The same scheme, plan, machine, radius and controller, with no trace.
    pub fn clone_empty(&self) -> Self {
        Self {
            scheme: self.scheme,
            plan: self.plan.clone(),
            machine: self.machine.clone(),
            radius_mm: self.radius_mm,
            controller: self.controller,
            traces: Vec::new(),
        }
    }

    /// Total number of samples.
    pub fn sample_count(&self) -> usize {
        self.traces.iter().map(|t| t.angles_deg.len()).sum()
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    scheme: Scheme,
    plan: String,
    machine: String,
    radius_mm: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    controller: Option<ControllerEntry>,
    traces: Vec<ManifestEntry>,
}

/// The `[controller]` table of a manifest: the model the controller ran while measuring, µm.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub(crate) struct ControllerEntry {
    dL_um: Vec<f64>,
    dQ_um: Vec<[f64; 3]>,
}

impl ControllerEntry {
    /// The table of `p`; none for the design values.
    pub(crate) fn of(p: &KinematicParams) -> Option<Self> {
        (*p != KinematicParams::zero()).then(|| Self {
            dL_um: p.dl_mm.iter().map(|v| v * 1e3).collect(),
            dQ_um: p.dq_mm.iter().map(|q| q.map(|v| v * 1e3)).collect(),
        })
    }

    /// The parameters of the table, checked, naming `manifest` in errors.
    pub(crate) fn params(&self, manifest: &Path) -> Result<KinematicParams, InputError> {
        if self.dL_um.len() != STRUTS || self.dQ_um.len() != STRUTS {
            return Err(InputError::new(
                manifest,
                format!("controller: expected {STRUTS} dL_um and {STRUTS} dQ_um entries"),
            ));
        }
        check_finite(manifest, "controller.dL_um", &self.dL_um)?;
        let mut p = KinematicParams::zero();
        for i in 0..STRUTS {
            check_finite(manifest, &format!("controller.dQ_um[{i}]"), &self.dQ_um[i])?;
            p.dl_mm[i] = self.dL_um[i] * 1e-3;
            p.dq_mm[i] = self.dQ_um[i].map(|v| v * 1e-3);
        }
        Ok(p)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestEntry {
    file: String,
    test: String,
    direction: Direction,
    holder: String,
    tool_length_mm: f64,
    center_mm: [f64; 3],
    orientation_deg: [f64; 2],
    /// Required for Proposed (the jig's CMM position); the conventional schemes set the ball
    /// under the spindle, so for them it defaults to the commanded centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fixed_ball_mm: Option<[f64; 3]>,
}

/// File name of a trace's CSV.
pub fn trace_file_name(test: &str, direction: Direction) -> String {
    format!("{test}-{}.csv", direction.as_str())
}

/// Writes a trace folder. Refuses to write into a folder that already holds a manifest, so no
/// earlier measurement is overwritten.
pub fn write_trace_set(dir: &Path, set: &TraceSet) -> Result<(), InputError> {
    let manifest_path = dir.join(MANIFEST_NAME);
    if manifest_path.exists() {
        return Err(InputError::new(
            &manifest_path,
            "a trace set is already here; choose another folder or remove it first",
        ));
    }
    // Nothing is written if any file would be overwritten.
    if let Some(p) = set
        .traces
        .iter()
        .map(|t| dir.join(trace_file_name(&t.test, t.direction)))
        .find(|p| p.exists())
    {
        return Err(InputError::new(
            &p,
            "already exists; choose another folder (nothing was written)",
        ));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| InputError::new(dir, format!("cannot create folder: {e}")))?;
    let controller = ControllerEntry::of(&set.controller);
    let mut entries = Vec::new();
    for t in &set.traces {
        let file = trace_file_name(&t.test, t.direction);
        let path = dir.join(&file);
        let mut text = String::with_capacity(t.angles_deg.len() * 28);
        text.push_str("angle_deg,deviation_um\n");
        for (a, d) in t.angles_deg.iter().zip(&t.deviation_um) {
            // Enough digits to round-trip noise-free simulations to well under a nanometre.
            text.push_str(&format!("{a:.9},{d:.6}\n"));
        }
        std::fs::write(&path, text)
            .map_err(|e| InputError::new(&path, format!("cannot write: {e}")))?;
        entries.push(ManifestEntry {
            file,
            test: t.test.clone(),
            direction: t.direction,
            holder: t.holder.clone(),
            tool_length_mm: t.tool_length_mm,
            center_mm: t.center_mm,
            orientation_deg: t.orientation_deg,
            fixed_ball_mm: Some(t.fixed_ball_mm),
        });
    }
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        scheme: set.scheme,
        plan: set.plan.clone(),
        machine: set.machine.clone(),
        radius_mm: set.radius_mm,
        controller,
        traces: entries,
    };
    let text = toml::to_string(&manifest)
        .map_err(|e| InputError::new(&manifest_path, format!("cannot encode manifest: {e}")))?;
    let mut f = std::fs::File::create(&manifest_path)
        .map_err(|e| InputError::new(&manifest_path, format!("cannot write: {e}")))?;
    f.write_all(text.as_bytes())
        .map_err(|e| InputError::new(&manifest_path, format!("cannot write: {e}")))?;
    Ok(())
}

/// The manifest of a trace folder (or the manifest file itself).
pub fn manifest_path(path: &Path) -> PathBuf {
    if crate::input::is_dir(path) {
        path.join(MANIFEST_NAME)
    } else {
        path.to_path_buf()
    }
}

/// Reads a trace folder (or the manifest file itself). It does not know the machine or plan
/// the traces are used with: `trace_match::read_checked` checks those.
pub fn read_trace_set(path: &Path) -> Result<TraceSet, InputError> {
    let manifest_path = manifest_path(path);
    if !crate::input::exists(&manifest_path) {
        return Err(InputError::new(
            &manifest_path,
            "no such file: expected a trace folder with a manifest.toml",
        ));
    }
    let dir = manifest_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let m: Manifest = load_toml(&manifest_path)?;
    if m.format != MANIFEST_FORMAT {
        return Err(InputError::new(
            &manifest_path,
            format!(
                "format: expected \"{MANIFEST_FORMAT}\", found \"{}\"",
                m.format
            ),
        ));
    }
    if m.scheme == Scheme::Default {
        return Err(InputError::new(
            &manifest_path,
            "scheme: expected conv-a, conv-b or proposed (default measures nothing)",
        ));
    }
    check_finite(&manifest_path, "radius_mm", &[m.radius_mm])?;
    if m.radius_mm <= 0.0 {
        return Err(InputError::new(
            &manifest_path,
            format!("radius_mm: expected > 0, found {}", m.radius_mm),
        ));
    }
    let controller = match &m.controller {
        Some(c) => c.params(&manifest_path)?,
        None => KinematicParams::zero(),
    };
    if m.traces.is_empty() {
        return Err(InputError::new(
            &manifest_path,
            "traces: the manifest lists no trace",
        ));
    }
    if m.traces.len() > MAX_TRACES {
        return Err(InputError::new(
            &manifest_path,
            format!(
                "traces: the manifest lists {} traces; at most {MAX_TRACES} are read",
                m.traces.len()
            ),
        ));
    }
    check_unique(
        &manifest_path,
        m.traces
            .iter()
            .map(|e| (e.test.clone(), e.direction, e.file.clone())),
    )?;
    let mut traces = Vec::with_capacity(m.traces.len());
    for (i, e) in m.traces.iter().enumerate() {
        let field = format!("traces[{i}] ({} {})", e.test, e.direction.as_str());
        check_finite(&manifest_path, &format!("{field}.center_mm"), &e.center_mm)?;
        check_finite(
            &manifest_path,
            &format!("{field}.orientation_deg"),
            &e.orientation_deg,
        )?;
        let fixed_ball_mm = match (e.fixed_ball_mm, m.scheme) {
            (Some(b), _) => b,
            (None, Scheme::Proposed) => {
                return Err(InputError::new(
                    &manifest_path,
                    format!(
                        "{field}.fixed_ball_mm: Proposed needs the fixed ball's measured (CMM) position in its bore"
                    ),
                ));
            }
            (None, _) => e.center_mm,
        };
        check_finite(
            &manifest_path,
            &format!("{field}.fixed_ball_mm"),
            &fixed_ball_mm,
        )?;
        check_finite(
            &manifest_path,
            &format!("{field}.tool_length_mm"),
            &[e.tool_length_mm],
        )?;
        let csv = entry_path(&dir, &manifest_path, &field, &e.file)?;
        let samples = read_trace_csv(&csv)?;
        check_samples(&csv, e.direction, &samples)?;
        let TraceSamples {
            angles_deg,
            deviation_um,
            ..
        } = samples;
        traces.push(Trace {
            test: e.test.clone(),
            direction: e.direction,
            holder: e.holder.clone(),
            tool_length_mm: e.tool_length_mm,
            center_mm: e.center_mm,
            orientation_deg: e.orientation_deg,
            fixed_ball_mm,
            angles_deg,
            deviation_um,
        });
    }
    let csvs: Vec<PathBuf> = m.traces.iter().map(|e| dir.join(&e.file)).collect();
    let spreads: Vec<(&Path, &[f64])> = csvs
        .iter()
        .zip(&traces)
        .map(|(p, t)| (p.as_path(), t.deviation_um.as_slice()))
        .collect();
    check_spreads(&spreads, m.radius_mm)?;
    Ok(TraceSet {
        scheme: m.scheme,
        plan: m.plan,
        machine: m.machine,
        radius_mm: m.radius_mm,
        controller,
        traces,
    })
}
