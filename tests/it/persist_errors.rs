//! Persistence that tells the truth: a failed save names the file, the step and the OS error in
//! one line and leaves the old file intact; stale temporary files are cleaned at start.
//!
//! Tests may run as root, where a read-only directory does not stop writes, so the failures
//! are made in ways that stop root too (a directory where the temporary file goes, a regular
//! file where the directory should be); the read-only variant runs only when it can fail.

use hexpilot::mission::persist as mission_persist;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::persist::{SaveError, clean_stale_temp_files, save};
use std::fs;
use std::path::Path;

fn tmp_path_of(path: &Path) -> std::path::PathBuf {
    let name = path.file_name().expect("file name").to_string_lossy().into_owned();
    path.with_file_name(format!(".{name}.tmp.{}", std::process::id()))
}

fn assert_one_line_naming(e: &SaveError, path: &Path) {
    let text = e.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
    assert!(text.contains(&e.source.to_string()), "OS error in {text}");
    assert!(!text.contains('\n'), "{text}");
}

#[test]
fn a_failed_write_leaves_the_old_file_and_names_path_and_os_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("state.json");
    save(&path, b"old").expect("first save");
    // A directory where the temporary file goes: opening it for writing fails, even as root.
    fs::create_dir(tmp_path_of(&path)).expect("block the temporary file");
    let e = save(&path, b"new").expect_err("blocked save");
    assert_eq!(e.step, "writing a temporary file");
    assert_one_line_naming(&e, &path);
    assert_eq!(fs::read(&path).expect("old file"), b"old");
}

#[test]
fn a_parent_that_is_a_regular_file_is_a_readable_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let not_a_dir = dir.path().join("plain-file");
    fs::write(&not_a_dir, b"x").expect("file");
    let path = not_a_dir.join("missions.json");
    let e = save(&path, b"new").expect_err("parent is a file");
    assert_eq!(e.step, "creating the directory");
    assert_one_line_naming(&e, &path);
    // The mission and parameter saves report the same way, with their own file names.
    let e = mission_persist::save(&not_a_dir, &MissionStore::new()).expect_err("mission save");
    assert_one_line_naming(&e, &mission_persist::path_in(&not_a_dir));
    let params = ParamStore::from_embedded().expect("params");
    let e = params.save_overrides(&not_a_dir).expect_err("params save");
    assert_one_line_naming(&e, &hexpilot::params::overrides_path(&not_a_dir));
}

#[cfg(unix)]
#[test]
fn a_read_only_directory_fails_the_save_when_permissions_apply() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("tempdir");
    let state = dir.path().join("state");
    fs::create_dir(&state).expect("state dir");
    let path = state.join("params.params");
    save(&path, b"old").expect("first save");
    fs::set_permissions(&state, fs::Permissions::from_mode(0o555)).expect("chmod");
    // As root (CAP_DAC_OVERRIDE) permissions do not stop writes; the tests above cover that.
    let privileged = fs::write(state.join("probe"), b"x").is_ok();
    if !privileged {
        let e = save(&path, b"new").expect_err("read-only directory");
        assert_one_line_naming(&e, &path);
        assert_eq!(fs::read(&path).expect("old file"), b"old");
    }
    fs::set_permissions(&state, fs::Permissions::from_mode(0o755)).expect("chmod back");
}

#[test]
fn stale_temporary_files_are_removed_and_nothing_else() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    for name in [".missions.json.tmp.4242", ".params.params.tmp.17"] {
        fs::write(d.join(name), b"torn").expect("stale file");
    }
    for name in ["missions.json", "params.params", ".hidden", "notes.tmp.1"] {
        fs::write(d.join(name), b"keep").expect("kept file");
    }
    fs::create_dir(d.join(".dir.tmp.5")).expect("a directory with a temp-like name");
    let removed = clean_stale_temp_files(d).expect("clean");
    let names: Vec<String> = removed
        .iter()
        .map(|p| p.file_name().expect("name").to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec![".missions.json.tmp.4242", ".params.params.tmp.17"]);
    let mut left: Vec<String> = fs::read_dir(d)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        vec![".dir.tmp.5", ".hidden", "missions.json", "notes.tmp.1", "params.params"]
    );
    assert_eq!(
        clean_stale_temp_files(&d.join("missing")).expect("missing dir"),
        Vec::<std::path::PathBuf>::new()
    );
}

#[test]
fn a_save_after_cleaning_still_replaces_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("missions.json");
    fs::write(tmp_path_of(&path), b"torn half").expect("stale temp of this pid");
    save(&path, b"old").expect("save over a stale temp file");
    assert!(clean_stale_temp_files(dir.path()).expect("clean").is_empty());
    assert_eq!(fs::read(&path).expect("file"), b"old");
}
