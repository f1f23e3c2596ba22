//! A zip of a measurement folder, read into memory: what a browser page is given when a
//! capture or trace folder is dropped on it as one file.

use std::io::Read as _;
use std::path::Path;

use super::InputError;

/// The most bytes a zip's files may unpack to (a zip bomb is refused before it fills memory).
pub const MAX_UNPACKED_BYTES: u64 = 512 << 20;
/// The most files read from a zip.
pub const MAX_ENTRIES: usize = 10_000;

/// The files of the zip `bytes` (named `name` in errors): name inside the archive and bytes.
/// Folders, and the resource forks some archivers add (`__MACOSX/`), are left out; when
/// every file sits in one top folder (a zipped folder) that folder is taken away from the
/// names.
pub fn unzip(name: &Path, bytes: &[u8]) -> Result<Vec<(String, Vec<u8>)>, InputError> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| InputError::new(name, format!("not a readable zip archive: {e}")))?;
    if zip.len() > MAX_ENTRIES {
        return Err(InputError::new(
            name,
            format!("{} entries; at most {MAX_ENTRIES} are read", zip.len()),
        ));
    }
    let mut files = Vec::new();
    let mut unpacked = 0u64;
    for i in 0..zip.len() {
        let mut entry = zip
            .by_index(i)
            .map_err(|e| InputError::new(name, format!("entry {i}: {e}")))?;
        let entry_name = entry
            .name()
            .map_err(|e| InputError::new(name, format!("entry {i}: {e}")))?
            .to_string();
        if entry.is_dir() || entry_name.starts_with("__MACOSX/") {
            continue;
        }
        let Some(inner) = entry.enclosed_name() else {
            return Err(InputError::new(
                &name.join(&entry_name),
                "a name inside the archive was expected (no `..`, no absolute path)",
            ));
        };
        let mut data = Vec::new();
        // The size an entry claims is not trusted: at most what is left of the cap is read.
        let left = MAX_UNPACKED_BYTES - unpacked;
        (&mut entry)
            .take(left + 1)
            .read_to_end(&mut data)
            .map_err(|e| InputError::new(&name.join(&entry_name), format!("cannot unpack: {e}")))?;
        unpacked += data.len() as u64;
        if unpacked > MAX_UNPACKED_BYTES {
            return Err(InputError::new(
                name,
                format!(
                    "unpacks to over {MAX_UNPACKED_BYTES} bytes; a measurement folder is far smaller"
                ),
            ));
        }
        files.push((inner.to_string_lossy().replace('\\', "/"), data));
    }
    if files.is_empty() {
        return Err(InputError::new(name, "the archive holds no files"));
    }
    strip_common_folder(&mut files);
    Ok(files)
}

/// Takes away a top folder that every name shares (`run3/a.csv` → `a.csv`).
fn strip_common_folder(files: &mut [(String, Vec<u8>)]) {
    loop {
        let Some(top) = files[0].0.split_once('/').map(|(t, _)| format!("{t}/")) else {
            return;
        };
        if !files.iter().all(|(n, _)| n.starts_with(&top)) {
            return;
        }
        for (n, _) in files.iter_mut() {
            n.drain(..top.len());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write as _;

    fn zip_of(entries: &[(&str, &[u8])]) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut w = zip::ZipWriter::new(&mut out);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        for (n, b) in entries {
            w.start_file(*n, opts).expect("start");
            w.write_all(b).expect("write");
        }
        w.finish().expect("finish");
        out.into_inner()
    }

    #[test]
    fn a_zipped_folder_unpacks_to_its_files_without_the_folder() {
        let z = zip_of(&[
            ("run3/captures.toml", b"format = 1"),
            ("run3/a.csv", b"1,2\n"),
            ("__MACOSX/run3/._a.csv", b"junk"),
        ]);
        let files = unzip(Path::new("run3.zip"), &z).expect("unzip");
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["captures.toml", "a.csv"]);
        assert_eq!(files[1].1, b"1,2\n");
    }

    #[test]
    fn what_is_not_a_zip_and_a_name_climbing_out_are_refused() {
        let e = unzip(Path::new("x.zip"), b"not a zip").expect_err("garbage");
        assert!(
            e.to_string().starts_with("x.zip: not a readable zip"),
            "{e}"
        );
        let z = zip_of(&[("../evil.csv", b"1")]);
        let e = unzip(Path::new("y.zip"), &z).expect_err("climbs");
        assert!(e.message.contains("no `..`"), "{e}");
    }
}
