//! The CLI's kinds of failure and their exit codes (see the README's "Exit codes").

/// Bad input exits with 2, a log to fly again with 3, a failure at run time with 1.
#[derive(Debug)]
pub enum CliError {
    /// The user's input is at fault; the message names the file, field or line and the fix.
    Input(String),
    /// A flight log was refused (too short, a long gap, another plan's, a nonlinear response):
    /// the command was right, the flight has to be flown again.
    BadLog(String),
    /// Something failed while running (an unwritable output directory, a numerical failure).
    Runtime(String),
    /// The estimate ran out of iterations before it converged: its report is printed, and it
    /// certifies nothing.
    NotConverged(String),
}

/// Exit code of bad input: fix the command.
pub const EXIT_BAD_INPUT: i32 = 2;
/// Exit code of a refused flight log: fly again.
pub const EXIT_BAD_LOG: i32 = 3;
/// Exit code of a failure of the machine (I/O, disk full, a lock held too long).
pub const EXIT_RUNTIME: i32 = 1;
/// Exit code of an internal error (a panic): EX_SOFTWARE of sysexits.h.
pub const EXIT_INTERNAL: i32 = 70;

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Input(_) => EXIT_BAD_INPUT,
            Self::BadLog(_) => EXIT_BAD_LOG,
            Self::Runtime(_) | Self::NotConverged(_) => EXIT_RUNTIME,
        }
    }

    /// The `kind` of the JSON error: `bad_input`, `bad_log`, `io` or `not_converged`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Input(_) => "bad_input",
            Self::BadLog(_) => "bad_log",
            Self::Runtime(_) => "io",
            Self::NotConverged(_) => "not_converged",
        }
    }

    pub fn message(&self) -> &str {
        match self {
            Self::Input(m) | Self::BadLog(m) | Self::Runtime(m) | Self::NotConverged(m) => m,
        }
    }
}

impl From<anyhow::Error> for CliError {
    fn from(error: anyhow::Error) -> Self {
        Self::Runtime(format!("{error:#}"))
    }
}

pub type CliResult<T> = Result<T, CliError>;

/// Shorthand for an input error.
pub fn input<T>(message: impl Into<String>) -> CliResult<T> {
    Err(CliError::Input(message.into()))
}

/// Prints one error on stderr: `plain` as it is, or with `--json` the object
/// `{"error": {"kind": KIND, "message": MESSAGE, "exit_code": CODE}}` on one line.
pub fn report(json: bool, kind: &str, exit_code: i32, message: &str, plain: &str) {
    if json {
        let object = serde_json::json!({
            "error": { "kind": kind, "message": message, "exit_code": exit_code }
        });
        eprintln!("{object}");
    } else {
        eprintln!("{plain}");
    }
}
