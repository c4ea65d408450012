//! Output files: checked writable before any work starts, written to a temporary file in the
//! same folder and renamed into place (a reader never sees half a file, and a failed run leaves
//! the old file as it was).
//!
//! The temporary file comes from the `tempfile` crate: a random name opened with `O_EXCL`, so a
//! file or symlink planted in the folder is never opened or truncated. An existing output that
//! is not a regular file (`/dev/null`, a FIFO) is written in place, never renamed over; a
//! symlink named as the output is replaced by the new file (its target is left as it was). An
//! output that is one of the command's inputs is refused. New files get 0666 less the umask
//! (usually 0644), like any other file the tools write.

use std::fs::Permissions;
use std::io::Write;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

use crate::exit::Failure;

fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// True if `path` exists (following symlinks) and is a device, FIFO or socket: written in place.
fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| {
        let t = m.file_type();
        t.is_char_device() || t.is_block_device() || t.is_fifo() || t.is_socket()
    })
}

/// True if `a` and `b` are the same file (device and inode, through symlinks and hard links).
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// `.NAME.` for the temporary file of `path`.
fn temp_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map_or_else(|| "out".to_string(), |n| n.to_string_lossy().into_owned());
    format!(".{name}.")
}

/// A new temporary file in `dir` (random name, `O_EXCL`) with the open(2) mode less the umask:
/// 0644 as for any new file (tempfile's default is 0600).
fn new_temp(dir: &Path, prefix: &str) -> std::io::Result<tempfile::NamedTempFile> {
    tempfile::Builder::new()
        .prefix(prefix)
        .suffix(".tmp")
        .permissions(Permissions::from_mode(0o666))
        .tempfile_in(dir)
}

/// Fail now (exit status 2) if `path` cannot be written: a missing folder, a folder in the
/// way, no permission, or one of `inputs` (`(name, path)`: the file would be destroyed).
/// `flag` names the option in the message.
pub fn check_writable(flag: &str, path: &Path, inputs: &[(&str, &Path)]) -> Result<(), Failure> {
    let bad = |why: String| Failure::input(format!("{flag} {}: {why}", path.display()));
    for (name, input) in inputs {
        if same_file(path, input) {
            return Err(bad(format!(
                "is the same file as the {name} {} (choose another output; the input would \
                 be overwritten)",
                input.display()
            )));
        }
    }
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
    if is_special(path) {
        // Written in place; opening a FIFO here would block until a reader comes.
        let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes())
            .map_err(|_| bad("contains a NUL byte".into()))?;
        // SAFETY: access(2) reads a NUL-terminated path and touches nothing else.
        if unsafe { libc::access(c.as_ptr(), libc::W_OK) } != 0 {
            return Err(bad("not writable (permission denied)".into()));
        }
        return Ok(());
    }
    new_temp(&dir, &temp_prefix(path))
        .map(drop)
        .map_err(|e| bad(format!("cannot write in {}: {e}", dir.display())))
}

/// Write `bytes` to `path` atomically (temporary file in the same folder, then rename); an
/// existing device or FIFO is written in place. A full disk is an error naming the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let fail = |e: std::io::Error| Failure::input(format!("cannot write {}: {e}", path.display()));
    if is_special(path) {
        return std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|mut f| f.write_all(bytes).and_then(|()| f.flush()))
            .map_err(fail);
    }
    let mut tmp = new_temp(&folder(path), &temp_prefix(path)).map_err(fail)?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .map_err(fail)?;
    // On failure the NamedTempFile is dropped, which removes it.
    tmp.persist(path).map(drop).map_err(|e| fail(e.error))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    #[test]
    fn a_planted_symlink_is_never_followed_and_the_mode_is_0644_less_umask() {
        let d = dir();
        let victim = d.path().join("victim.txt");
        std::fs::write(&victim, "keep me").unwrap();
        // The old predictable name: `.out.csv.tmp-PID`.
        let planted = d
            .path()
            .join(format!(".out.csv.tmp-{}", std::process::id()));
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        let out = d.path().join("out.csv");
        check_writable("--out", &out, &[]).unwrap();
        write_atomic(&out, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "new");
        let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
        assert_ne!(mode, 0o600, "a temp file's 0600 leaked to the output");
    }

    #[test]
    fn a_device_is_written_in_place_and_an_input_is_refused() {
        let null = Path::new("/dev/null");
        check_writable("--out", null, &[]).unwrap();
        write_atomic(null, b"x").unwrap();
        assert!(std::fs::metadata(null)
            .unwrap()
            .file_type()
            .is_char_device());
        let d = dir();
        let input = d.path().join("s.toml");
        std::fs::write(&input, "x").unwrap();
        let e = check_writable("--out", &input, &[("scenario", &input)]).unwrap_err();
        assert!(
            e.message.contains("same file as the scenario"),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_full_disk_is_an_error_naming_the_path() {
        let e = write_atomic(Path::new("/dev/full"), b"x").unwrap_err();
        assert!(e.message.contains("/dev/full"), "{}", e.message);
        assert_eq!(e.code, crate::exit::INVALID_INPUT);
    }
}
