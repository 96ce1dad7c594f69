//! Atomic file replacement for the state directory: write a temporary file beside the target,
//! sync it, rename it over the target, then sync the directory. A crash leaves either the old
//! file or the new one, never a torn one; a failed write leaves the old file as it was.
//!
//! Temporary files are named `.<file>.tmp.<pid>`. One killed mid-write stays behind; the
//! runtime removes them with [`clean_stale_temp_files`] at start, before its first save (a
//! state directory is used by one vehicle process at a time).
//!
//! [`save`] is the state directory's write: its [`SaveError`] names the file, the step that
//! failed and the OS error in one line. [`atomic_write`] is the same write with a plain
//! `io::Error` for the command-line outputs.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A state file that could not be saved; the old file (if any) is unchanged.
#[derive(Debug, Error)]
#[error(
    "saving {} failed while {step}: {source}; check that the state directory is writable and has free space",
    path.display()
)]
pub struct SaveError {
    /// The file that was to be replaced.
    pub path: PathBuf,
    /// What was being done: "creating the directory", "writing a temporary file", ...
    pub step: &'static str,
    /// The OS error.
    pub source: io::Error,
}

/// Replaces `path` with `bytes` atomically, creating parent directories as needed.
///
/// # Errors
/// [`SaveError`] naming the path, the step and the OS error; `path` is untouched then.
pub fn save(path: &Path, bytes: &[u8]) -> Result<(), SaveError> {
    replace_file(path, bytes, false)
}

/// [`save`] returning the bare OS error (callers name the path themselves).
///
/// # Errors
/// Any I/O error from creating, writing, syncing or renaming.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    save(path, bytes).map_err(|e| e.source)
}

/// [`save`] for secrets (the signing key): the temporary file is created with mode 0600
/// before any byte is written, so the contents are never readable by others, and the rename
/// keeps that mode.
///
/// # Errors
/// [`SaveError`] naming the path, the step and the OS error; `path` is untouched then.
pub fn save_private(path: &Path, bytes: &[u8]) -> Result<(), SaveError> {
    replace_file(path, bytes, true)
}

/// Writes `bytes` to a temporary file beside `path` (mode 0600 when `private`), syncs it and
/// renames it over `path`; on any failure the temporary file is removed and `path` untouched.
fn replace_file(path: &Path, bytes: &[u8], private: bool) -> Result<(), SaveError> {
    let err =
        |step: &'static str| move |source| SaveError { path: path.to_path_buf(), step, source };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    fs::create_dir_all(dir).map_err(err("creating the directory"))?;
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{file_name}{TMP_MARK}{}", std::process::id()));
    let mut opts = OpenOptions::new();
    if private {
        let _ = fs::remove_file(&tmp); // a stale one may have another mode
        opts.write(true).create_new(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut opts, 0o600);
    } else {
        opts.write(true).create(true).truncate(true);
    }
    let written = opts.open(&tmp).and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()));
    if let Err(e) = written {
        let _ = fs::remove_file(&tmp);
        return Err(err("writing a temporary file")(e));
    }
    if let Err(e) = fs::rename(&tmp, path) {
        let _ = fs::remove_file(&tmp);
        return Err(err("renaming the temporary file over it")(e));
    }
    // Make the rename itself durable.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// What marks a temporary file: `.<name>.tmp.<pid>`.
const TMP_MARK: &str = ".tmp.";

/// Whether `name` is one of [`save`]'s temporary files.
fn is_temp_name(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else { return false };
    match rest.rsplit_once(TMP_MARK) {
        Some((stem, pid)) => {
            !stem.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
        }
        None => false,
    }
}

/// Removes the temporary files [`save`] left in `dir` when a process died mid-write, and
/// returns their paths (for the log). A missing directory has none. Other files are kept.
///
/// # Errors
/// Listing the directory or removing a file failed (the OS error names the cause).
pub fn clean_stale_temp_files(dir: &Path) -> io::Result<Vec<PathBuf>> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let mut removed = Vec::new();
    for entry in entries {
        let entry = entry?;
        let name = entry.file_name();
        if entry.file_type()?.is_file() && is_temp_name(&name.to_string_lossy()) {
            fs::remove_file(entry.path())?;
            removed.push(entry.path());
        }
    }
    removed.sort();
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_contents_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("sub").join("state.json");
        atomic_write(&p, b"one").expect("first write");
        atomic_write(&p, b"two").expect("second write");
        assert_eq!(fs::read(&p).expect("read"), b"two");
        let names: Vec<_> = fs::read_dir(p.parent().expect("parent"))
            .expect("list")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[cfg(unix)]
    #[test]
    fn private_files_are_0600_and_replaced_atomically() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("secret.key");
        fs::write(&p, b"old").expect("seed");
        fs::set_permissions(&p, fs::Permissions::from_mode(0o644)).expect("chmod");
        save_private(&p, b"new").expect("save");
        assert_eq!(fs::read(&p).expect("read"), b"new");
        let mode = fs::metadata(&p).expect("meta").permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
    }

    #[test]
    fn temporary_names_are_recognised_exactly() {
        assert!(is_temp_name(".missions.json.tmp.1234"));
        assert!(is_temp_name(".params.params.tmp.7"));
        assert!(!is_temp_name("missions.json"));
        assert!(!is_temp_name(".missions.json.tmp."));
        assert!(!is_temp_name(".missions.json.tmp.12a"));
        assert!(!is_temp_name("missions.json.tmp.12"));
    }
}
