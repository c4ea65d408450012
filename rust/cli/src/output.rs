//! Output files: checked writable before any work starts, written to a temporary file in the
//! same folder and renamed into place (a reader never sees half a file, and a failed run leaves
//! the old file as it was).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::exit::Failure;

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "out".to_string(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Fail now (exit status 2) if `path` cannot be written: a missing folder, a folder in the
/// way, or no permission. `flag` names the option in the message.
pub fn check_writable(flag: &str, path: &Path) -> Result<(), Failure> {
    let bad = |why: String| Failure::input(format!("{flag} {}: {why}", path.display()));
    if path.is_dir() {
        return Err(bad("is a directory, not a file".into()));
    }
    let dir = folder(path);
    if !dir.exists() {
        return Err(bad(format!("folder {} does not exist", dir.display())));
    }
    if !dir.is_dir() {
        return Err(bad(format!("{} is not a folder", dir.display())));
    }
    let probe = temp_path(path);
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(bad(format!("cannot write in {}: {e}", dir.display()))),
    }
}

/// Write `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let tmp = temp_path(path);
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()))
        .and_then(|()| std::fs::rename(&tmp, path));
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Failure::input(format!("{}: {e}", path.display()))
    })
}
