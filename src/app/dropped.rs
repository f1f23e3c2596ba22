//! Files dropped on the window or the page. On the desktop they come as paths; in a browser
//! as names and bytes, which are mounted in [`crate::input::memory`] and then opened by the
//! same paths: a measurement folder's files (or a zip of the folder), a machine, plan or
//! scenario file, a study folder, or a report (its HTML or JSON) that carries its study.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use super::HexacalApp;
use super::studies::path_text;
use crate::study::bundle::{Bundle, inputs_of, is_bundle};

/// One drop's files, read in a page: names and bytes, or why they could not be read.
type Batch = Result<Vec<(String, Arc<[u8]>)>, String>;

/// The files a page has read from drops since the last frame (a browser reads a dropped
/// file's bytes asynchronously, after the frame that saw the drop).
#[derive(Clone, Default)]
pub(super) struct Incoming(Arc<Mutex<Vec<Batch>>>);

impl Incoming {
    fn take(&self) -> Vec<Batch> {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Reads `files` in the page, and has a frame drawn when they are read.
    #[cfg(target_arch = "wasm32")]
    fn read(&self, files: Vec<egui::DroppedFileHandle>, ctx: egui::Context) {
        let to = self.0.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let mut batch = Vec::new();
            let mut failed = None;
            for f in &files {
                let name = f.path().to_string_lossy().into_owned();
                match f.bytes_async().await {
                    Ok(bytes) => batch.push((name, Arc::<[u8]>::from(bytes))),
                    Err(e) => {
                        failed = Some(format!("{name}: cannot read the dropped file: {e}"));
                        break;
                    }
                }
            }
            to.lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(failed.map_or(Ok(batch), Err));
            ctx.request_repaint();
        });
    }
}

impl HexacalApp {
    pub(super) fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        for batch in self.incoming.take() {
            match batch {
                Ok(files) => self.open_dropped_bytes(files),
                Err(e) => self.error = Some(e),
            }
        }
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        if dropped.is_empty() {
            return;
        }
        // A page has names and bytes, no paths.
        #[cfg(target_arch = "wasm32")]
        self.incoming.read(dropped, ctx.clone());
        #[cfg(not(target_arch = "wasm32"))]
        for f in dropped {
            self.open_dropped_path(f.path().to_path_buf());
        }
    }

    /// Opens what is at `path`: a measurement folder, a study folder, or a file that says what
    /// it is by its own fields.
    fn open_dropped_path(&mut self, path: PathBuf) {
        if is_bundle(&path) {
            return self.open_bundle(&path);
        }
        let slot = if crate::measurement::folder::is_measurement(&path) {
            3
        } else {
            match kind_of_file(&path) {
                Some(slot) => slot,
                None => return self.open_report(&path),
            }
        };
        self.paths[slot] = path.display().to_string();
        self.load_files();
    }

    /// Opens files dropped as bytes (a page has no paths): all of them as one folder, or the
    /// folder a single zip holds.
    pub fn open_dropped_bytes(&mut self, files: Vec<(String, Arc<[u8]>)>) {
        let mounted = match files.as_slice() {
            [(name, bytes)] if has_extension(name, "zip") => {
                crate::input::archive::unzip(Path::new(name), bytes).and_then(|inner| {
                    let label = name.trim_end_matches(".zip").trim_end_matches(".ZIP");
                    crate::input::memory::mount(label, inner)
                })
            }
            _ => crate::input::memory::mount(
                "dropped",
                files.iter().map(|(n, b)| (n.clone(), b.to_vec())).collect(),
            ),
        };
        let root = match mounted {
            Ok(root) => root,
            Err(e) => {
                self.error = Some(e.to_string());
                return;
            }
        };
        if is_bundle(&root) || crate::measurement::folder::is_measurement(&root) {
            return self.open_dropped_path(root);
        }
        // Loose files: each opened for what it is.
        for name in files.iter().map(|(n, _)| n) {
            self.open_dropped_path(root.join(name));
        }
    }

    /// Opens the study the folder `root` holds (`study.toml` and its files).
    fn open_bundle(&mut self, root: &Path) {
        match inputs_of(root) {
            Ok(inputs) => self.open_inputs(inputs),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Opens the study a report (HTML or JSON) carries.
    fn open_report(&mut self, path: &Path) {
        let opened = crate::input::read_capped_text(path, crate::input::MAX_DATA_BYTES)
            .and_then(|text| Bundle::from_report(path, &text))
            .and_then(|bundle| {
                let label = path
                    .file_stem()
                    .map_or("report".into(), |s| s.to_string_lossy().into_owned());
                bundle.mount(&label)
            });
        match opened {
            Ok(root) => self.open_bundle(&root),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Recomputes on `inputs` (every file named anew), showing their paths in the Files fields.
    fn open_inputs(&mut self, inputs: crate::study::StudyInputs) {
        self.paths = [
            path_text(&inputs.machine),
            path_text(&inputs.plan),
            path_text(&inputs.scenario),
            path_text(&inputs.traces),
        ];
        self.load_files();
    }
}

fn has_extension(name: &str, ext: &str) -> bool {
    Path::new(name)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Which Files field a file belongs in (0 machine, 1 plan, 2 scenario) by its own fields;
/// `None` for a report (HTML or JSON), opened for the study it carries.
fn kind_of_file(path: &Path) -> Option<usize> {
    let name = path.to_string_lossy();
    if has_extension(&name, "html") || has_extension(&name, "json") {
        return None;
    }
    let text = crate::input::read_text(path).unwrap_or_default();
    Some(if text.contains("base_joints_mm") {
        0
    } else if text.contains("[[tests]]") {
        1
    } else {
        2
    })
}
