//! A study's input files as one folder: `study.toml` naming each input, and the files beside
//! it. `report --web` writes one beside the web app and the page opens on it; the page reads
//! it back over HTTP into [`crate::input::memory`], so the same loaders read it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::input::{InputError, MAX_DATA_BYTES, files_in, is_dir, open_regular};
use crate::study::StudyInputs;

/// The bundle's own file, in its folder.
pub const BUNDLE_NAME: &str = "study.toml";
/// What its `format` says.
pub const BUNDLE_FORMAT: &str = "hexacal-study-1";
/// The folder of the measurement's files, in the bundle.
const MEASUREMENT_DIR: &str = "measurement";

/// `study.toml`: which file is which input, and every file there (a page fetches the list).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BundleManifest {
    pub format: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub machine: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// The measurement folder (traces or raw captures), when the study is of measured data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurement: Option<String>,
    /// Every file of the bundle but `study.toml`, relative to its folder.
    #[serde(default)]
    pub files: Vec<String>,
}

/// A study's inputs, read into memory.
#[derive(Clone, Debug)]
pub struct Bundle {
    pub manifest: BundleManifest,
    /// Name in the bundle, bytes.
    pub files: Vec<(String, Vec<u8>)>,
}

fn read_all(path: &Path) -> Result<Vec<u8>, InputError> {
    use std::io::Read as _;
    let mut bytes = Vec::new();
    open_regular(path, MAX_DATA_BYTES)?
        .take(MAX_DATA_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| InputError::new(path, format!("cannot read file: {e}")))?;
    Ok(bytes)
}

impl Bundle {
    /// The files `inputs` name, read (a scenario edited in the app is written as TOML); the
    /// measurement folder's `.toml` and `.csv` files go under `measurement/`.
    pub fn of(inputs: &StudyInputs) -> Result<Self, InputError> {
        let mut manifest = BundleManifest {
            format: BUNDLE_FORMAT.into(),
            ..Default::default()
        };
        let mut files = Vec::new();
        for (slot, path, name) in [
            (&mut manifest.machine, &inputs.machine, "machine.toml"),
            (&mut manifest.plan, &inputs.plan, "plan.toml"),
            (&mut manifest.scenario, &inputs.scenario, "scenario.toml"),
        ] {
            if let Some(p) = path {
                files.push((name.to_string(), read_all(p)?));
                *slot = Some(name.into());
            }
        }
        if let Some(s) = &inputs.scenario_override {
            let text = toml::to_string(s).map_err(|e| {
                InputError::new(Path::new("scenario"), format!("cannot write: {e}"))
            })?;
            files.retain(|(n, _)| n != "scenario.toml");
            files.push(("scenario.toml".into(), text.into_bytes()));
            manifest.scenario = Some("scenario.toml".into());
        }
        if let Some(t) = &inputs.traces {
            let dir = if is_dir(t) {
                t.clone()
            } else {
                t.parent().map(Path::to_path_buf).unwrap_or_default()
            };
            for f in files_in(&dir)? {
                if f.extension().is_some_and(|x| x == "toml" || x == "csv")
                    && let Some(n) = f.file_name()
                {
                    let name = format!("{MEASUREMENT_DIR}/{}", n.to_string_lossy());
                    files.push((name, read_all(&f)?));
                }
            }
            manifest.measurement = Some(MEASUREMENT_DIR.into());
        }
        manifest.files = files.iter().map(|(n, _)| n.clone()).collect();
        Ok(Self { manifest, files })
    }

    /// `study.toml`'s text.
    pub fn manifest_text(&self) -> String {
        toml::to_string(&self.manifest).unwrap_or_default()
    }

    /// Writes the bundle into `dir` (made if missing); refuses a folder that holds one
    /// already, and writes nothing then.
    pub fn write(&self, dir: &Path) -> Result<(), InputError> {
        let manifest = dir.join(BUNDLE_NAME);
        if manifest.exists() {
            return Err(InputError::new(
                &manifest,
                "a study is already here; choose another folder (nothing was written)",
            ));
        }
        let write = |path: &Path, bytes: &[u8]| -> Result<(), InputError> {
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent)
                    .map_err(|e| InputError::new(parent, format!("cannot make folder: {e}")))?;
            }
            std::fs::write(path, bytes)
                .map_err(|e| InputError::new(path, format!("cannot write: {e}")))
        };
        for (name, bytes) in &self.files {
            write(&dir.join(name), bytes)?;
        }
        write(&manifest, self.manifest_text().as_bytes())
    }
}

/// Reads `study.toml`'s text (at `path`, for errors), checking its format and that every name
/// in it stays inside the bundle's folder.
pub fn parse_manifest(path: &Path, text: &str) -> Result<BundleManifest, InputError> {
    let m: BundleManifest = crate::input::parse_toml(path, text)?;
    if m.format != BUNDLE_FORMAT {
        return Err(InputError::new(
            path,
            format!(
                "format: expected \"{BUNDLE_FORMAT}\", found \"{}\"",
                m.format
            ),
        ));
    }
    let named = [&m.machine, &m.plan, &m.scenario, &m.measurement];
    for name in m.files.iter().chain(named.into_iter().flatten()) {
        let plain = !name.is_empty()
            && Path::new(name)
                .components()
                .all(|c| matches!(c, std::path::Component::Normal(_)));
        if !plain {
            return Err(InputError::new(
                path,
                format!("\"{name}\": a name inside the study's folder was expected"),
            ));
        }
    }
    Ok(m)
}

/// The inputs of the bundle in the folder `root` (on disk or in memory).
pub fn inputs_of(root: &Path) -> Result<StudyInputs, InputError> {
    let path = root.join(BUNDLE_NAME);
    let m = parse_manifest(&path, &crate::input::read_text(&path)?)?;
    let at = |n: &Option<String>| n.as_ref().map(|n| root.join(n));
    Ok(StudyInputs {
        machine: at(&m.machine),
        plan: at(&m.plan),
        scenario: at(&m.scenario),
        scenario_override: None,
        traces: at(&m.measurement),
    })
}

/// Whether `path` is a study bundle's folder.
pub fn is_bundle(path: &Path) -> bool {
    crate::input::is_file(&path.join(BUNDLE_NAME))
}

/// The most bytes of input files a report's JSON carries: the machine, plan and scenario
/// always (a few kB), a measurement when it fits (raw 1 kHz captures are tens of MB).
pub const MAX_EMBEDDED_BYTES: usize = 4 << 20;

impl Bundle {
    /// The bundle mounted in [`crate::input::memory`] as a folder named after `label`; its path.
    pub fn mount(&self, label: &str) -> Result<PathBuf, InputError> {
        let mut files = self.files.clone();
        files.push((BUNDLE_NAME.into(), self.manifest_text().into_bytes()));
        crate::input::memory::mount(label, files)
    }

    /// The bundle as the report's JSON carries it: `{"files": {name: text}}`, the measurement
    /// left out (`measurement_left_out_bytes` says how much) when it is over
    /// [`MAX_EMBEDDED_BYTES`] or not text.
    pub fn embedded_json(&self) -> serde_json::Value {
        let measured = |n: &str| n.starts_with(&format!("{MEASUREMENT_DIR}/"));
        let measurement_bytes: usize = self
            .files
            .iter()
            .filter(|(n, _)| measured(n))
            .map(|(_, b)| b.len())
            .sum();
        let all_text = self
            .files
            .iter()
            .all(|(_, b)| std::str::from_utf8(b).is_ok());
        let carry_measurement = measurement_bytes <= MAX_EMBEDDED_BYTES && all_text;
        let mut files = serde_json::Map::new();
        for (name, bytes) in &self.files {
            if measured(name) && !carry_measurement {
                continue;
            }
            if let Ok(text) = std::str::from_utf8(bytes) {
                files.insert(name.clone(), serde_json::Value::String(text.into()));
            }
        }
        let mut v = serde_json::json!({ "format": BUNDLE_FORMAT, "manifest": self.manifest_text(), "files": files });
        if !carry_measurement && let Some(map) = v.as_object_mut() {
            map.insert(
                "measurement_left_out_bytes".into(),
                measurement_bytes.into(),
            );
        }
        v
    }

    /// The bundle a report carries: `text` is the report's HTML or its JSON (`name` names it
    /// in errors). A report of measured data whose measurement was left out is refused: the
    /// study cannot be remade from it.
    pub fn from_report(name: &Path, text: &str) -> Result<Self, InputError> {
        const OPEN: &str = "<script type=\"application/json\" id=\"hexacal-data\">";
        let json = match text.find(OPEN) {
            Some(at) => {
                let rest = &text[at + OPEN.len()..];
                let end = rest
                    .find("</script>")
                    .ok_or_else(|| InputError::new(name, "the report's data block has no end"))?;
                rest[..end].replace("<\\/", "</")
            }
            None => text.to_string(),
        };
        let v: serde_json::Value = serde_json::from_str(&json)
            .map_err(|e| InputError::new(name, format!("not a hexacal report or its JSON: {e}")))?;
        let b = v.get("study_bundle").ok_or_else(|| {
            InputError::new(
                name,
                "the report carries no study_bundle (it was made before reports carried their inputs); open the input files instead",
            )
        })?;
        if let Some(n) = b.get("measurement_left_out_bytes").and_then(|n| n.as_u64()) {
            return Err(InputError::new(
                name,
                format!(
                    "the report's study was measured, and its {n} bytes of measurement are not in the report; drop the measurement folder's files (or a zip of it), or open the folder `hexacal report --web` writes"
                ),
            ));
        }
        let manifest_text = b.get("manifest").and_then(|m| m.as_str()).unwrap_or("");
        let manifest = parse_manifest(&name.join(BUNDLE_NAME), manifest_text)?;
        let Some(files_v) = b.get("files").and_then(|f| f.as_object()) else {
            return Err(InputError::new(
                name,
                "study_bundle.files: expected an object",
            ));
        };
        let mut files = Vec::new();
        for f in &manifest.files {
            let text = files_v.get(f).and_then(|t| t.as_str()).ok_or_else(|| {
                InputError::new(name, format!("study_bundle.files: \"{f}\" is missing"))
            })?;
            files.push((f.clone(), text.as_bytes().to_vec()));
        }
        Ok(Self { manifest, files })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bundle_mounted_in_memory_gives_back_the_same_inputs() {
        let dir = tempfile::tempdir().expect("tmp");
        let machine = dir.path().join("m.toml");
        std::fs::write(&machine, crate::model::machine::BUILTIN_MACHINE_TOML).expect("write");
        let inputs = StudyInputs {
            machine: Some(machine),
            ..Default::default()
        };
        let b = Bundle::of(&inputs).expect("bundle");
        assert_eq!(b.manifest.machine.as_deref(), Some("machine.toml"));
        // Through a report's JSON and back.
        let json = serde_json::json!({ "study_bundle": b.embedded_json() }).to_string();
        let back = Bundle::from_report(Path::new("r.json"), &json).expect("from report");
        let root = back.mount("bundle-test").expect("mount");
        let again = inputs_of(&root).expect("inputs");
        assert_eq!(again.machine, Some(root.join("machine.toml")));
        assert_eq!(
            again.machine().expect("machine"),
            inputs.machine().expect("machine")
        );
        // On disk the same.
        let out = dir.path().join("out");
        b.write(&out).expect("write");
        assert!(
            b.write(&out).is_err(),
            "a second bundle in one folder is refused"
        );
        assert_eq!(
            inputs_of(&out).expect("inputs").machine().expect("machine"),
            inputs.machine().expect("machine")
        );
    }

    #[test]
    fn a_manifest_naming_a_file_outside_its_folder_is_refused() {
        let text = format!("format = \"{BUNDLE_FORMAT}\"\nmachine = \"../m.toml\"\n");
        let e = parse_manifest(Path::new("study.toml"), &text).expect_err("climbs out");
        assert!(e.message.contains("inside the study's folder"), "{e}");
        let e = parse_manifest(Path::new("study.toml"), "format = \"x\"").expect_err("format");
        assert!(e.message.contains("format"), "{e}");
    }
}
