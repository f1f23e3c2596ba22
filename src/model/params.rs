//! The kinematic parameter vector K: strut reference-length errors ΔL_i and base-joint location
//! errors ΔQ_i (24 numbers, mm inside, named `dL3`, `dQ2.y`), plus platform-joint errors ΔP_i,
//! which the simulator injects but the calibration does not identify.

use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};

use std::path::Path;

pub use crate::input::InputFile;
use crate::input::{InputError, check_finite, load_toml};
use crate::model::machine::{Geometry, STRUTS};

/// Identifier of the parameter-file format.
pub const PARAMS_FORMAT: &str = "hexacal-params/1";

/// A parameter file: what `hexacal calibrate --save` writes and `hexacal evaluate --params` reads.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct ParamsFile {
    format: String,
    #[serde(default)]
    source: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    machine: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    created: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    hexacal: String,
    dL_um: Vec<f64>,
    dQ_um: Vec<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    inputs: Vec<InputFile>,
}

/// Where a parameter file came from: what it was identified from, on which machine, when and
/// by which hexacal. Carried into every export of it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Provenance {
    /// What it was identified from, in words.
    pub source: String,
    /// The machine it was identified on (empty in files from before it was recorded).
    pub machine: String,
    /// UTC date, `YYYY-MM-DD`.
    pub created: String,
    /// hexacal's version.
    pub hexacal: String,
    /// The input files with their SHA-256.
    pub inputs: Vec<InputFile>,
}

/// Number of identifiable parameters: 6 ΔL + 6×3 ΔQ.
pub const PARAM_COUNT: usize = 24;

/// A 24-vector in parameter order `dL1..dL6, dQ1.x, dQ1.y, dQ1.z, …, dQ6.z`, mm.
pub type ParamVector = SVector<f64, PARAM_COUNT>;

/// Strut reference-length errors and base-joint location errors, mm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KinematicParams {
    /// ΔL_i: the real strut is `L_commanded + ΔL_i` long, mm.
    pub dl_mm: [f64; STRUTS],
    /// ΔQ_i: real base joint = nominal + ΔQ_i, mm.
    pub dq_mm: [[f64; 3]; STRUTS],
}

/// Platform-joint location errors ΔP_i (tool frame), mm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlatformErrors {
    /// ΔP_i, mm.
    pub dp_mm: [[f64; 3]; STRUTS],
}

impl KinematicParams {
    /// All zero: the nominal model.
    pub fn zero() -> Self {
        Self::default()
    }

    /// The parameters as a 24-vector in [`param_name`] order.
    pub fn to_vector(&self) -> ParamVector {
        let mut v = ParamVector::zeros();
        for i in 0..STRUTS {
            v[i] = self.dl_mm[i];
            for k in 0..3 {
                v[dq_index(i, k)] = self.dq_mm[i][k];
            }
        }
        v
    }

    /// Parameters from a 24-vector in [`param_name`] order.
    pub fn from_vector(v: &ParamVector) -> Self {
        let mut p = Self::default();
        for i in 0..STRUTS {
            p.dl_mm[i] = v[i];
            for k in 0..3 {
                p.dq_mm[i][k] = v[dq_index(i, k)];
            }
        }
        p
    }

    /// The geometry with these base-joint errors applied (ΔL acts on commands, not geometry).
    pub fn apply_to(&self, g: &Geometry) -> Geometry {
        let mut out = *g;
        for i in 0..STRUTS {
            out.base[i] += Vector3::from(self.dq_mm[i]);
        }
        out
    }
}

impl KinematicParams {
    /// Writes a parameter file (µm) with its provenance. Refuses to overwrite a file.
    pub fn save(&self, path: &Path, provenance: &Provenance) -> Result<(), InputError> {
        if path.exists() {
            return Err(InputError::new(
                path,
                "file exists; choose another name or remove it first",
            ));
        }
        let f = ParamsFile {
            format: PARAMS_FORMAT.into(),
            source: provenance.source.clone(),
            machine: provenance.machine.clone(),
            created: provenance.created.clone(),
            hexacal: provenance.hexacal.clone(),
            dL_um: self.dl_mm.iter().map(|v| v * 1e3).collect(),
            dQ_um: self.dq_mm.iter().map(|q| q.map(|v| v * 1e3)).collect(),
            inputs: provenance.inputs.clone(),
        };
        let text = toml::to_string(&f)
            .map_err(|e| InputError::new(path, format!("cannot encode: {e}")))?;
        std::fs::write(path, text).map_err(|e| InputError::new(path, format!("cannot write: {e}")))
    }

    /// Reads a parameter file (µm).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        Ok(Self::load_with_provenance(path)?.0)
    }

    /// Reads a parameter file (µm) and where it came from.
    pub fn load_with_provenance(path: &Path) -> Result<(Self, Provenance), InputError> {
        let f: ParamsFile = load_toml(path)?;
        if f.format != PARAMS_FORMAT {
            return Err(InputError::new(
                path,
                format!(
                    "format: expected \"{PARAMS_FORMAT}\", found \"{}\"",
                    f.format
                ),
            ));
        }
        if f.dL_um.len() != STRUTS || f.dQ_um.len() != STRUTS {
            return Err(InputError::new(
                path,
                format!(
                    "expected {STRUTS} dL_um and {STRUTS} dQ_um entries, found {} and {}",
                    f.dL_um.len(),
                    f.dQ_um.len()
                ),
            ));
        }
        check_finite(path, "dL_um", &f.dL_um)?;
        let mut p = Self::zero();
        for i in 0..STRUTS {
            check_finite(path, &format!("dQ_um[{i}]"), &f.dQ_um[i])?;
            p.dl_mm[i] = f.dL_um[i] * 1e-3;
            p.dq_mm[i] = f.dQ_um[i].map(|v| v * 1e-3);
        }
        Ok((
            p,
            Provenance {
                source: f.source,
                machine: f.machine,
                created: f.created,
                hexacal: f.hexacal,
                inputs: f.inputs,
            },
        ))
    }
}

impl PlatformErrors {
    /// The geometry with these platform-joint errors applied.
    pub fn apply_to(&self, g: &Geometry) -> Geometry {
        let mut out = *g;
        for i in 0..STRUTS {
            out.platform[i] += Vector3::from(self.dp_mm[i]);
        }
        out
    }
}

/// Index of `dQ{strut+1}.{axis}` in the parameter vector.
pub const fn dq_index(strut: usize, axis: usize) -> usize {
    STRUTS + 3 * strut + axis
}

/// The name of parameter `index`: `dL1`…`dL6`, `dQ1.x`…`dQ6.z`.
pub fn param_name(index: usize) -> String {
    if index < STRUTS {
        format!("dL{}", index + 1)
    } else {
        let j = index - STRUTS;
        format!("dQ{}.{}", j / 3 + 1, ["x", "y", "z"][j % 3])
    }
}

/// All 24 names in order.
pub fn param_names() -> Vec<String> {
    (0..PARAM_COUNT).map(param_name).collect()
}

/// Which parameters the identification may change; the others stay at their prior values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParamSet {
    /// `free[i]` is true when parameter i is identified.
    pub free: [bool; PARAM_COUNT],
}

impl Default for ParamSet {
    fn default() -> Self {
        Self::all()
    }
}

impl ParamSet {
    /// Every parameter free.
    pub fn all() -> Self {
        Self {
            free: [true; PARAM_COUNT],
        }
    }

    /// Indices of the free parameters, ascending.
    pub fn indices(&self) -> Vec<usize> {
        (0..PARAM_COUNT).filter(|&i| self.free[i]).collect()
    }

    /// Number of free parameters.
    pub fn count(&self) -> usize {
        self.free.iter().filter(|f| **f).count()
    }

    /// Parses a comma-separated selection: `all`, `none`, a name (`dQ2.y`), a pattern with `*`
    /// (`dL*`, `dQ*.z`, `dQ3.*`), each optionally prefixed by `-` to remove it. Applied left to
    /// right, starting from none (or from all when the first item is a removal).
    pub fn parse(spec: &str) -> Result<Self, String> {
        let items: Vec<&str> = spec
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        let Some(first) = items.first() else {
            return Err(
                "empty parameter selection: expected e.g. `all`, `dL*,dQ*.x`, `all,-dQ*.z`".into(),
            );
        };
        let mut set = if first.starts_with('-') {
            Self::all()
        } else {
            Self {
                free: [false; PARAM_COUNT],
            }
        };
        for item in items {
            let (on, pat) = match item.strip_prefix('-') {
                Some(rest) => (false, rest),
                None => (true, item),
            };
            let matched: Vec<usize> = match pat {
                "all" => (0..PARAM_COUNT).collect(),
                "none" => {
                    set.free = [false; PARAM_COUNT];
                    continue;
                }
                _ => (0..PARAM_COUNT)
                    .filter(|&i| glob_match(pat, &param_name(i)))
                    .collect(),
            };
            if matched.is_empty() {
                return Err(format!(
                    "`{pat}` matches no parameter: expected names like dL1..dL6, dQ1.x..dQ6.z or patterns like dQ*.z"
                ));
            }
            for i in matched {
                set.free[i] = on;
            }
        }
        Ok(set)
    }
}

/// `*` matches any run of characters; everything else literally, case-insensitive.
fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.to_ascii_lowercase().chars().collect();
    let n: Vec<char> = name.to_ascii_lowercase().chars().collect();
    fn rec(p: &[char], n: &[char]) -> bool {
        match p.split_first() {
            None => n.is_empty(),
            Some(('*', rest)) => (0..=n.len()).any(|k| rec(rest, &n[k..])),
            Some((c, rest)) => n.first() == Some(c) && rec(rest, &n[1..]),
        }
    }
    rec(&p, &n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_vector_order() {
        assert_eq!(param_name(0), "dL1");
        assert_eq!(param_name(5), "dL6");
        assert_eq!(param_name(6), "dQ1.x");
        assert_eq!(param_name(dq_index(1, 1)), "dQ2.y");
        assert_eq!(param_name(23), "dQ6.z");
        let mut p = KinematicParams::zero();
        p.dl_mm[2] = 0.05;
        p.dq_mm[1][1] = -0.1;
        let v = p.to_vector();
        assert_eq!(v[2], 0.05);
        assert_eq!(v[dq_index(1, 1)], -0.1);
        assert_eq!(KinematicParams::from_vector(&v), p);
    }

    #[test]
    fn selection_parses() {
        assert_eq!(ParamSet::parse("all").map(|s| s.count()), Ok(24));
        assert_eq!(ParamSet::parse("dL*").map(|s| s.count()), Ok(6));
        assert_eq!(ParamSet::parse("all,-dQ*.z").map(|s| s.count()), Ok(18));
        assert_eq!(ParamSet::parse("-dQ1.z").map(|s| s.count()), Ok(23));
        assert!(ParamSet::parse("dX1").is_err());
        assert!(ParamSet::parse("").is_err());
    }
}
