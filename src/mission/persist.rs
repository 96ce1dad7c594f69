//! Saving and loading the stored mission and fence as JSON in the state directory
//! (`<state-dir>/missions.json`), written atomically via [`crate::persist::atomic_write`].
//!
//! A file that cannot be read back (bad JSON, an item list that no longer validates) is a
//! [`PersistError`] with one readable line; the runtime logs it, moves the file aside with
//! [`set_aside`] and starts with an empty store.

use super::item::{MissionItem, MissionKind};
use super::store::MissionStore;
use super::validate::ValidationError;
use crate::persist::SaveError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The file name inside the state directory.
pub const FILE_NAME: &str = "missions.json";

/// The on-disk format version written by [`save`].
const FORMAT: u32 = 1;

/// Why the mission file could not be loaded.
#[derive(Debug, Error)]
pub enum PersistError {
    /// Reading failed.
    #[error("mission file {path}: {source}; check the --state-dir directory and its permissions")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid mission JSON.
    #[error("mission file {path} is not valid JSON ({source}); it is set aside and ignored")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The parse error.
        source: serde_json::Error,
    },
    /// The file parses but its lists are not valid (or the format is unknown).
    #[error("mission file {path} holds an invalid list ({reason}); it is set aside and ignored")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

#[derive(Serialize, Deserialize)]
struct StoredFile {
    format: u32,
    current_seq: u16,
    mission_version: u32,
    fence_version: u32,
    mission: Vec<StoredItem>,
    fence: Vec<StoredItem>,
}

/// An item on disk: like [`MissionItem`] but with non-finite floats as `null` (JSON has no
/// NaN, and MAVSDK sends NaN for unset parameters; a download must return what was uploaded).
#[derive(Serialize, Deserialize)]
struct StoredItem {
    seq: u16,
    frame: u8,
    command: u16,
    current: bool,
    autocontinue: bool,
    params: [Option<f32>; 4],
    x: i32,
    y: i32,
    z: Option<f32>,
    kind: MissionKind,
}

fn finite(v: f32) -> Option<f32> {
    v.is_finite().then_some(v)
}

impl From<&MissionItem> for StoredItem {
    fn from(i: &MissionItem) -> Self {
        StoredItem {
            seq: i.seq,
            frame: i.frame,
            command: i.command,
            current: i.current,
            autocontinue: i.autocontinue,
            params: [finite(i.param1), finite(i.param2), finite(i.param3), finite(i.param4)],
            x: i.x,
            y: i.y,
            z: finite(i.z),
            kind: i.kind,
        }
    }
}

impl From<StoredItem> for MissionItem {
    fn from(s: StoredItem) -> Self {
        let nan = |v: Option<f32>| v.unwrap_or(f32::NAN);
        MissionItem {
            seq: s.seq,
            frame: s.frame,
            command: s.command,
            current: s.current,
            autocontinue: s.autocontinue,
            param1: nan(s.params[0]),
            param2: nan(s.params[1]),
            param3: nan(s.params[2]),
            param4: nan(s.params[3]),
            x: s.x,
            y: s.y,
            z: nan(s.z),
            kind: s.kind,
        }
    }
}

/// The mission file's path inside `dir`.
pub fn path_in(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}

/// Writes the store's mission and fence to `dir/missions.json` atomically. On error the old
/// file is unchanged, so the caller must not report the new lists as stored.
///
/// # Errors
/// [`SaveError`] naming the file, the failed step and the OS error.
pub fn save(dir: &Path, store: &MissionStore) -> Result<(), SaveError> {
    let path = path_in(dir);
    let file = StoredFile {
        format: FORMAT,
        current_seq: store.current_seq(),
        mission_version: store.version(MissionKind::Mission),
        fence_version: store.version(MissionKind::Fence),
        mission: store.items(MissionKind::Mission).iter().map(StoredItem::from).collect(),
        fence: store.items(MissionKind::Fence).iter().map(StoredItem::from).collect(),
    };
    let bytes = serde_json::to_vec_pretty(&file).map_err(|e| SaveError {
        path: path.clone(),
        step: "encoding the lists",
        source: std::io::Error::other(e),
    })?;
    crate::persist::save(&path, &bytes)
}

/// Reads `dir/missions.json`; a missing file is an empty store.
///
/// # Errors
/// [`PersistError::Corrupt`] / [`PersistError::Invalid`] for a file that cannot be used,
/// [`PersistError::Io`] when it exists but cannot be read.
pub fn load(dir: &Path) -> Result<MissionStore, PersistError> {
    let path = path_in(dir);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(MissionStore::new()),
        Err(source) => return Err(PersistError::Io { path, source }),
    };
    let file: StoredFile = match serde_json::from_slice(&bytes) {
        Ok(f) => f,
        Err(source) => return Err(PersistError::Corrupt { path, source }),
    };
    if file.format != FORMAT {
        let reason = format!("format {} is not {FORMAT}", file.format);
        return Err(PersistError::Invalid { path, reason });
    }
    MissionStore::from_parts(
        file.mission.into_iter().map(MissionItem::from).collect(),
        file.fence.into_iter().map(MissionItem::from).collect(),
        file.current_seq,
        (file.mission_version, file.fence_version),
    )
    .map_err(|e: ValidationError| PersistError::Invalid { path, reason: e.to_string() })
}

/// Renames an unusable `dir/missions.json` to `missions.json.bad` (or `.bad.N` if taken) and
/// returns the new path, so the vehicle can start empty without losing the file.
///
/// # Errors
/// The rename's I/O error.
pub fn set_aside(dir: &Path) -> std::io::Result<PathBuf> {
    let from = path_in(dir);
    let mut to = dir.join(format!("{FILE_NAME}.bad"));
    let mut n = 1u32;
    while to.exists() && n < 1000 {
        to = dir.join(format!("{FILE_NAME}.bad.{n}"));
        n += 1;
    }
    std::fs::rename(&from, &to)?;
    Ok(to)
}
