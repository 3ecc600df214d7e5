//! Tests' scratch study files (compiled only for tests: `#[cfg(test)]` in the library, `#[path]`
//! in the integration tests).

use std::path::{Path, PathBuf};

/// A study file path in the system's temp dir, unique per process and call, with no file yet.
/// The file and SQLite's side files (`-wal`, `-shm`, `-journal`) are removed when it is dropped,
/// so a test run leaves nothing behind.
#[derive(Debug)]
pub struct TemporaryStore(PathBuf);

impl TemporaryStore {
    pub fn new(name: &str) -> Self {
        static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!(
            "shareguard-store-{name}-{}-{k}.db",
            std::process::id()
        ));
        let store = TemporaryStore(path);
        store.remove();
        store
    }

    /// Removes the file and its side files, if any.
    pub fn remove(&self) {
        for suffix in ["", "-wal", "-shm", "-journal"] {
            let _ = std::fs::remove_file(format!("{}{suffix}", self.0.display()));
        }
    }
}

impl std::ops::Deref for TemporaryStore {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TemporaryStore {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TemporaryStore {
    fn drop(&mut self) {
        self.remove();
    }
}
