//! Files held in memory under a path of their own, read by the same loaders as files on disk:
//! what a browser page has instead of a file system (files dropped on it, a zip of a capture
//! folder, the study a `report --web` folder carries). A path that is mounted here is read
//! from here; every other path from the disk.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use super::InputError;

/// The most bytes held in memory over all mounts: a dropped folder of raw 1 kHz captures is
/// some tens of MB.
pub const MAX_MOUNTED_BYTES: u64 = 1 << 30;
/// The most files one mount holds.
pub const MAX_MOUNTED_FILES: usize = 10_000;

static FILES: Mutex<BTreeMap<PathBuf, Arc<[u8]>>> = Mutex::new(BTreeMap::new());

fn files() -> MutexGuard<'static, BTreeMap<PathBuf, Arc<[u8]>>> {
    // A panic while the map was held leaves it whole (inserts are single calls).
    FILES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Mounts `files` (name in the folder, bytes) as a folder named after `label` (a name not yet
/// mounted: `label`, else `label (2)`, …) and returns the folder's path. A name may hold
/// sub-folders (`raw/a.csv`); one that climbs out (`..`), is absolute, or repeats is refused,
/// and so is a set over the caps.
pub fn mount(label: &str, files_in: Vec<(String, Vec<u8>)>) -> Result<PathBuf, InputError> {
    let label = label.trim_matches('/');
    let label = if label.is_empty() { "files" } else { label };
    if files_in.len() > MAX_MOUNTED_FILES {
        return Err(InputError::new(
            Path::new(label),
            format!(
                "{} files; at most {MAX_MOUNTED_FILES} are opened at once",
                files_in.len()
            ),
        ));
    }
    let mut map = files();
    let held: u64 = map.values().map(|b| b.len() as u64).sum();
    let adding: u64 = files_in.iter().map(|(_, b)| b.len() as u64).sum();
    if held + adding > MAX_MOUNTED_BYTES {
        return Err(InputError::new(
            Path::new(label),
            format!(
                "{adding} bytes; with what is open already that is over the {MAX_MOUNTED_BYTES} bytes held in memory"
            ),
        ));
    }
    let root = (1..)
        .map(|n| match n {
            1 => PathBuf::from(label),
            n => PathBuf::from(format!("{label} ({n})")),
        })
        .find(|r| !is_dir_in(&map, r) && !map.contains_key(r))
        .unwrap_or_else(|| PathBuf::from(label));
    let mut staged = BTreeMap::new();
    for (name, bytes) in files_in {
        let rel = Path::new(&name);
        let plain = rel
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
        if name.is_empty() || !plain {
            return Err(InputError::new(
                &root.join(&name),
                "a file name inside the folder was expected (no `..`, no absolute path)",
            ));
        }
        let path = root.join(rel);
        if staged
            .insert(path.clone(), Arc::<[u8]>::from(bytes))
            .is_some()
        {
            return Err(InputError::new(&path, "given twice"));
        }
    }
    map.extend(staged);
    Ok(root)
}

/// The bytes of a mounted file.
pub fn bytes(path: &Path) -> Option<Arc<[u8]>> {
    files().get(path).cloned()
}

/// Whether `path` is a mounted file.
pub fn is_file(path: &Path) -> bool {
    files().contains_key(path)
}

/// Whether `path` is a folder of mounted files.
pub fn is_dir(path: &Path) -> bool {
    is_dir_in(&files(), path)
}

fn is_dir_in(map: &BTreeMap<PathBuf, Arc<[u8]>>, path: &Path) -> bool {
    map.range(path.to_path_buf()..)
        .next()
        .is_some_and(|(p, _)| p != path && p.starts_with(path))
}

/// The mounted files directly in the folder `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<PathBuf> {
    files()
        .range(dir.to_path_buf()..)
        .take_while(|(p, _)| p.starts_with(dir))
        .filter(|(p, _)| p.parent() == Some(dir))
        .map(|(p, _)| p.clone())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mounted_folder_reads_as_files_and_names_stay_inside_it() {
        let root = mount(
            "mem-test",
            vec![
                ("a.toml".into(), b"x = 1".to_vec()),
                ("sub/b.csv".into(), b"1,2".to_vec()),
            ],
        )
        .expect("mount");
        assert!(is_dir(&root));
        assert!(is_file(&root.join("a.toml")));
        assert!(is_dir(&root.join("sub")));
        assert!(!is_file(&root));
        assert_eq!(files_in(&root), vec![root.join("a.toml")]);
        assert_eq!(bytes(&root.join("sub/b.csv")).as_deref(), Some(&b"1,2"[..]));
        // A second mount of the same label gets a folder of its own.
        let again = mount("mem-test", vec![("a.toml".into(), b"y = 2".to_vec())]).expect("mount");
        assert_ne!(again, root);
        assert_eq!(bytes(&root.join("a.toml")).as_deref(), Some(&b"x = 1"[..]));
        for bad in ["../x.csv", "/etc/passwd", ""] {
            let e = mount("mem-bad", vec![(bad.into(), vec![])]).expect_err(bad);
            assert!(e.message.contains("file name inside the folder"), "{e}");
        }
        let e = mount(
            "mem-twice",
            vec![("a.csv".into(), vec![]), ("a.csv".into(), vec![])],
        )
        .expect_err("twice");
        assert!(e.message.contains("given twice"), "{e}");
        assert!(!is_dir(Path::new("mem-twice")), "nothing mounted");
    }
}
