//! Reading user files: one error type that names the file, and where known the line, column
//! and field, so every loader reports problems the same way.

use std::fmt;
use std::path::{Path, PathBuf};

pub mod archive;
pub mod memory;

/// A problem with a user-supplied file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct InputError {
    /// The file the problem is in.
    pub path: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
    /// What was wrong and what was expected.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, ":{l}:{c}")?,
            (Some(l), None) => write!(f, ":{l}")?,
            _ => {}
        }
        write!(f, ": {}", self.message)
    }
}

impl InputError {
    /// An error about the file as a whole or about a named field.
    pub fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            line: None,
            column: None,
            message: message.into(),
        }
    }

    /// An error at a known line (and column) of the file.
    pub fn at(path: &Path, line: usize, column: Option<usize>, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            line: Some(line),
            column,
            message: message.into(),
        }
    }
}

/// The largest TOML file read (machines, plans, scenarios, manifests), bytes.
pub const MAX_TOML_BYTES: u64 = 4 << 20;
/// The largest data file read (a trace CSV: a 1 kHz capture of a whole circle is about 2 MB),
/// bytes.
pub const MAX_DATA_BYTES: u64 = 256 << 20;

/// A user's file opened for reading: on disk, or held in [`memory`].
#[derive(Debug)]
pub enum UserFile {
    Disk(std::fs::File),
    Memory(std::io::Cursor<std::sync::Arc<[u8]>>),
}

impl std::io::Read for UserFile {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Self::Disk(f) => f.read(buf),
            Self::Memory(c) => c.read(buf),
        }
    }
}

/// Whether `path` is a regular file (links followed), on disk or in [`memory`].
pub fn is_file(path: &Path) -> bool {
    memory::is_file(path) || path.is_file()
}

/// Whether `path` is a folder, on disk or in [`memory`].
pub fn is_dir(path: &Path) -> bool {
    memory::is_dir(path) || path.is_dir()
}

/// Whether anything is at `path`, on disk or in [`memory`].
pub fn exists(path: &Path) -> bool {
    memory::is_file(path) || memory::is_dir(path) || path.exists()
}

/// The regular files directly in the folder `dir`, sorted.
pub fn files_in(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    if memory::is_dir(dir) {
        return Ok(memory::files_in(dir));
    }
    let entries = std::fs::read_dir(dir)
        .map_err(|e| InputError::new(dir, format!("cannot read folder: {e}")))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    Ok(files)
}

/// Opens a user's file for reading: a regular file (symbolic links followed) of at most
/// `max_bytes`. A FIFO, a device or a folder is refused rather than read (a FIFO would block
/// forever, `/dev/zero` would never end), and so is a file over the cap.
pub fn open_regular(path: &Path, max_bytes: u64) -> Result<UserFile, InputError> {
    if let Some(bytes) = memory::bytes(path) {
        if bytes.len() as u64 > max_bytes {
            return Err(InputError::new(
                path,
                format!(
                    "the file is {} bytes; at most {max_bytes} are read",
                    bytes.len()
                ),
            ));
        }
        return Ok(UserFile::Memory(std::io::Cursor::new(bytes)));
    }
    if memory::is_dir(path) {
        return Err(InputError::new(
            path,
            "expected a regular file, found a folder",
        ));
    }
    let meta = std::fs::metadata(path)
        .map_err(|e| InputError::new(path, format!("cannot read file: {e}")))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(InputError::new(
            path,
            format!("expected a regular file, found {kind}"),
        ));
    }
    if meta.len() > max_bytes {
        return Err(InputError::new(
            path,
            format!(
                "the file is {} bytes; at most {max_bytes} are read",
                meta.len()
            ),
        ));
    }
    std::fs::File::open(path)
        .map(UserFile::Disk)
        .map_err(|e| InputError::new(path, format!("cannot read file: {e}")))
}

/// Reads a whole text file (a regular file of at most [`MAX_TOML_BYTES`]), naming it in the
/// error.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    read_capped_text(path, MAX_TOML_BYTES)
}

/// Reads a whole text file of at most `max_bytes`, naming it in the error.
pub fn read_capped_text(path: &Path, max_bytes: u64) -> Result<String, InputError> {
    use std::io::Read as _;
    let file = open_regular(path, max_bytes)?;
    let mut text = String::new();
    // The cap holds even if the file grows after it was measured.
    file.take(max_bytes + 1)
        .read_to_string(&mut text)
        .map_err(|e| InputError::new(path, format!("cannot read file: {e}")))?;
    if text.len() as u64 > max_bytes {
        return Err(InputError::new(
            path,
            format!("the file is over {max_bytes} bytes"),
        ));
    }
    Ok(text)
}

/// Parses TOML text into `T`, reporting the line and column of the first problem.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
) -> Result<T, InputError> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = match e.span() {
            Some(span) => {
                let (l, c) = line_column(text, span.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        InputError {
            path: path.to_path_buf(),
            line,
            column,
            message: e.message().trim().to_string(),
        }
    })
}

/// Reads and parses a TOML file.
pub fn load_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, InputError> {
    let text = read_text(path)?;
    parse_toml(path, &text)
}

/// 1-based line and column of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

/// The SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex_bytes(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    hex(&sha2::Sha256::digest(bytes))
}

/// `bytes` as lower-case hex.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of a regular file (at most [`MAX_DATA_BYTES`]), hex: what a report or an export
/// names its inputs by.
pub fn sha256_hex(path: &Path) -> Result<String, InputError> {
    use sha2::Digest as _;
    use std::io::Read as _;
    let mut file = open_regular(path, MAX_DATA_BYTES)?;
    let mut hasher = sha2::Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file
            .read(&mut buf)
            .map_err(|e| InputError::new(path, format!("cannot read file: {e}")))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

/// A file an identification was made from, with its SHA-256.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputFile {
    /// The path as given.
    pub file: String,
    /// Its SHA-256, hex.
    pub sha256: String,
}

/// The files of a measurement folder (its `.toml` manifest and `.csv` data, sorted by name)
/// with their SHA-256; a file given instead of a folder is taken with its folder.
pub fn folder_inputs(path: &Path) -> Result<Vec<InputFile>, InputError> {
    let dir = if is_dir(path) {
        path.to_path_buf()
    } else {
        path.parent().map(Path::to_path_buf).unwrap_or_default()
    };
    files_in(&dir)?
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x == "toml" || x == "csv"))
        .map(|f| {
            Ok(InputFile {
                file: f.display().to_string(),
                sha256: sha256_hex(f)?,
            })
        })
        .collect()
}

/// Refuses an output path that is one of the `inputs` (the same file, links followed): an
/// output never replaces what it was made from.
pub fn refuse_overwriting_inputs(out: &Path, inputs: &[&Path]) -> Result<(), InputError> {
    let Ok(out_real) = out.canonicalize() else {
        // Not there yet: it cannot be an input.
        return Ok(());
    };
    for input in inputs {
        if input.canonicalize().is_ok_and(|i| i == out_real) {
            return Err(InputError::new(
                out,
                format!(
                    "is an input of this command ({}); choose another output name (nothing was written)",
                    input.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Today's UTC date, `YYYY-MM-DD`.
pub fn utc_date_today() -> String {
    // `std::time::SystemTime` panics in a browser; `web_time` is it on the desktop.
    let secs = web_time::SystemTime::now()
        .duration_since(web_time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_date(secs)
}

/// The UTC date of `secs` after 1970-01-01, `YYYY-MM-DD` (the civil calendar from a day count).
pub fn utc_date(secs: u64) -> String {
    let days = (secs / 86_400) as i64 + 719_468;
    let era = days.div_euclid(146_097);
    let doe = days.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Checks that every number is finite, naming the field.
pub fn check_finite(path: &Path, field: &str, values: &[f64]) -> Result<(), InputError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(InputError::new(
            path,
            format!(
                "{field}[{i}]: expected a finite number, found {}",
                values[i]
            ),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_and_hashes() {
        assert_eq!(utc_date(0), "1970-01-01");
        assert_eq!(utc_date(951_782_400), "2000-02-29");
        assert_eq!(utc_date(1_797_379_200), "2026-12-16");
        let dir = tempfile::tempdir().expect("tempdir");
        let f = dir.path().join("abc.txt");
        std::fs::write(&f, "abc").expect("write");
        assert_eq!(
            sha256_hex(&f).expect("hash"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn folders_devices_and_oversized_files_are_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let e = read_text(dir.path()).expect_err("a folder");
        assert!(e.message.contains("a folder"), "{e}");
        #[cfg(unix)]
        {
            let e = read_text(Path::new("/dev/zero")).expect_err("a device");
            assert!(e.message.contains("not a regular file"), "{e}");
            let link = dir.path().join("zero.toml");
            std::os::unix::fs::symlink("/dev/zero", &link).expect("symlink");
            let e = read_text(&link).expect_err("a link to a device");
            assert!(e.to_string().contains("zero.toml"), "{e}");
        }
        let big = dir.path().join("big.csv");
        std::fs::write(&big, vec![b'1'; 100]).expect("write");
        let e = open_regular(&big, 50).expect_err("over the cap");
        assert!(e.message.contains("100 bytes"), "{e}");
        assert!(open_regular(&big, 100).is_ok());
    }
}
