//! Persistence of changed parameters in the state directory.
//!
//! `<state-dir>/params.params` (QGC format) holds the values that differ from the baseline
//! (the defaults, or the `--params` file once [`ParamStore::commit_baseline`] was called). It is
//! replaced atomically ([`crate::persist::atomic_write`]). Reading it is never fatal: a missing
//! file means no overrides; unreadable files and bad rows (unknown names, values out of range
//! after a metadata change) are logged and skipped one by one.

use std::path::{Path, PathBuf};

use super::file::ParamFileError;
use super::store::ParamStore;
use crate::persist::SaveError;

/// File name of the overrides inside the state directory.
pub const OVERRIDES_FILE: &str = "params.params";

/// `<dir>/params.params`.
pub fn overrides_path(dir: &Path) -> PathBuf {
    dir.join(OVERRIDES_FILE)
}

impl ParamStore {
    /// Applies `<dir>/params.params` if present; returns the problems found (each also logged
    /// at warn level). Good rows are applied even when others are bad.
    pub fn load_overrides(&mut self, dir: &Path) -> Vec<String> {
        let path = overrides_path(dir);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Vec::new(),
            Err(e) => {
                let msg =
                    format!("cannot read {}: {e}; starting without overrides", path.display());
                tracing::warn!("{msg}");
                return vec![msg];
            }
        };
        let text = String::from_utf8_lossy(&bytes);
        let bad: Vec<ParamFileError> =
            self.apply_params_text_lenient(&text, &path.display().to_string());
        bad.iter()
            .map(|e| {
                let msg = format!("{e}; row skipped");
                tracing::warn!("{msg}");
                msg
            })
            .collect()
    }

    /// Writes the values that differ from the baseline to `<dir>/params.params` atomically
    /// (an empty table when nothing changed). On error the old file is unchanged.
    ///
    /// # Errors
    /// [`SaveError`] naming the file, the failed step and the OS error.
    pub fn save_overrides(&self, dir: &Path) -> Result<(), SaveError> {
        let rows = self.differs_from_baseline();
        let text = super::file::render_params_file(
            &["hexpilot parameter overrides (values changed at run time); written atomically"],
            1,
            1,
            &rows,
        );
        crate::persist::save(&overrides_path(dir), text.as_bytes())
    }
}
