//! Writing a reproduction's files into its folder all at once, for every front end.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{ReproduceError, Reproduced, Reproduction};

/// Writes `bytes` to `path` atomically: a temporary file beside it, flushed to disk, then renamed
/// over `path`. On any failure the temporary file is removed and `path` is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let temporary = temporary_path(path);
    let result = write_and_sync(&temporary, bytes).and_then(|()| std::fs::rename(&temporary, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

fn write_and_sync(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = std::fs::File::create(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// Creates a folder and its parents.
pub fn create_folder(path: &Path) -> Reproduced<()> {
    std::fs::create_dir_all(path)
        .map_err(|e| ReproduceError::Runtime(format!("cannot create {}: {e}", path.display())))
}

impl Reproduction {
    /// Writes every file into a staging folder inside `dir` (each through [`write_atomic`]), then
    /// renames them into place once all are written: a full disk or any failed write leaves `dir`
    /// as it was, with no partial file.
    pub fn publish(&self, dir: &Path) -> Reproduced<()> {
        create_folder(dir)?;
        let staging = dir.join(format!(".reproduce.{}.partial", std::process::id()));
        let _ = std::fs::remove_dir_all(&staging);
        let result = self
            .stage(dir, &staging)
            .and_then(|()| self.rename(dir, &staging));
        let _ = std::fs::remove_dir_all(&staging);
        result
    }

    fn stage(&self, dir: &Path, staging: &Path) -> Reproduced<()> {
        for (name, bytes) in &self.files {
            let staged = staging.join(name);
            let written = match staged.parent() {
                Some(parent) => std::fs::create_dir_all(parent),
                None => Ok(()),
            }
            .and_then(|()| write_atomic(&staged, bytes));
            if let Err(reason) = written {
                // The staging path means nothing to the user: name the file of `dir` instead.
                return Err(ReproduceError::Runtime(format!(
                    "cannot write {}: {reason} (nothing in {} was changed)",
                    dir.join(name).display(),
                    dir.display()
                )));
            }
        }
        Ok(())
    }

    fn rename(&self, dir: &Path, staging: &Path) -> Reproduced<()> {
        for (name, _) in &self.files {
            let target = dir.join(name);
            if let Some(parent) = target.parent() {
                create_folder(parent)?;
            }
            std::fs::rename(staging.join(name), &target).map_err(|e| {
                ReproduceError::Runtime(format!("cannot move {} into place: {e}", target.display()))
            })?;
        }
        Ok(())
    }
}
