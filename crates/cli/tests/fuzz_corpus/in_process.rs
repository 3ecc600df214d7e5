//! What the in-process fuzz tests of core, study and inverse share (through `#[path]`): the case
//! count from `SHAREGUARD_FUZZ_CASES` and the hang guard.

use std::time::Duration;

/// Cases per property: `SHAREGUARD_FUZZ_CASES` when set, else `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("SHAREGUARD_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Hang guard: `f` must answer within a minute (a hang detector, not a timing check).
pub fn within<T: Send + 'static>(what: String, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    let worker = std::thread::spawn(move || {
        let value = f();
        let _ = tx.send(());
        value
    });
    match rx.recv_timeout(Duration::from_secs(60)) {
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            panic!("no answer within 60 s (a hang): {what}")
        }
        _ => match worker.join() {
            Ok(value) => value,
            Err(panic) => std::panic::resume_unwind(panic),
        },
    }
}
