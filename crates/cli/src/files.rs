//! Every file the CLI reads or writes goes through here: inputs are regular files read with a
//! bounded reader, outputs are written to a temporary name in the same folder and renamed into
//! place, so a refused or interrupted command never leaves a half-written file.

use std::io::Read;
use std::path::Path;

use crate::error::{CliError, CliResult};

/// The largest configuration (TOML) file read, bytes.
pub const MAX_CONFIG_BYTES: u64 = 4 << 20;
/// The largest flight log (CSV) read, bytes.
pub const MAX_LOG_BYTES: u64 = 64 << 20;
/// The largest module file read, bytes.
pub const MAX_MODULE_BYTES: u64 = 4 << 20;

/// Reads a regular file of at most `limit` bytes; `what` names it in errors ("configuration").
pub fn read_bytes(path: &Path, what: &str, limit: u64) -> CliResult<Vec<u8>> {
    let metadata = std::fs::metadata(path)
        .map_err(|e| CliError::Input(format!("{}: cannot read the {what}: {e}", path.display())))?;
    if !metadata.is_file() {
        return Err(CliError::Input(format!(
            "{}: the {what} must be a regular file (not a folder, FIFO or device)",
            path.display()
        )));
    }
    let file = std::fs::File::open(path)
        .map_err(|e| CliError::Input(format!("{}: cannot read the {what}: {e}", path.display())))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| CliError::Input(format!("{}: cannot read the {what}: {e}", path.display())))?;
    if bytes.len() as u64 > limit {
        return Err(CliError::Input(format!(
            "{}: the {what} is larger than the limit of {} MiB",
            path.display(),
            limit >> 20
        )));
    }
    Ok(bytes)
}

/// [`read_bytes`] as UTF-8 text, without a leading byte-order mark.
pub fn read_text(path: &Path, what: &str, limit: u64) -> CliResult<String> {
    let bytes = read_bytes(path, what, limit)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        CliError::Input(format!(
            "{}: the {what} is not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// The axes of a trajectory CSV ([`shareguard::sampled_trajectory::parse_csv`]) at `path`, named
/// `name` in reports (the path as the user wrote it); errors as `PATH: line L, column C: …`.
pub fn read_trajectory(path: &Path, name: &str) -> CliResult<Vec<shareguard::SampledTrajectory>> {
    let text = read_text(path, "trajectory CSV", MAX_LOG_BYTES)?;
    shareguard::sampled_trajectory::parse_csv(name, &text)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
}

/// Writes `bytes` to `path` atomically ([`shareguard_reproduce::publish::write_atomic`]: a
/// temporary file beside it, flushed, renamed over `path`; on failure `path` is left as it was).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult<()> {
    shareguard_reproduce::publish::write_atomic(path, bytes)
        .map_err(|e| CliError::Runtime(format!("cannot write {}: {e}", path.display())))
}

/// Creates an output folder (and its parents).
pub fn create_folder(path: &Path) -> CliResult<()> {
    std::fs::create_dir_all(path)
        .map_err(|e| CliError::Runtime(format!("cannot create {}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("shareguard-files-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn atomic_writes_replace_whole_files_and_leave_no_temporary() {
        let dir = scratch("atomic");
        let path = dir.join("out.csv");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        let missing = dir.join("no-such-folder").join("out.csv");
        assert!(matches!(
            write_atomic(&missing, b"x"),
            Err(CliError::Runtime(_))
        ));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn reads_are_bounded_and_only_of_regular_files() {
        let dir = scratch("bounded");
        let path = dir.join("in.toml");
        std::fs::write(&path, "\u{feff}a = 1").unwrap();
        assert_eq!(read_text(&path, "configuration", 100).unwrap(), "a = 1");
        assert!(matches!(
            read_bytes(&path, "configuration", 3),
            Err(CliError::Input(_))
        ));
        assert!(matches!(
            read_bytes(&dir, "configuration", 100),
            Err(CliError::Input(_))
        ));
        if Path::new("/dev/zero").exists() {
            assert!(matches!(
                read_bytes(Path::new("/dev/zero"), "module", 100),
                Err(CliError::Input(_))
            ));
        }
        std::fs::write(&path, [0xff, 0xfe, 0x00]).unwrap();
        assert!(matches!(
            read_text(&path, "configuration", 100),
            Err(CliError::Input(_))
        ));
        std::fs::remove_dir_all(dir).unwrap();
    }
}
