//! The CLI's two kinds of failure and their exit codes.

/// Bad input exits with 2, a failure at run time with 1.
#[derive(Debug)]
pub enum CliError {
    /// The user's input is at fault; the message names the file, field or line and the fix.
    Input(String),
    /// Something failed while running (an unwritable output directory, a numerical failure).
    Runtime(String),
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Input(_) => 2,
            Self::Runtime(_) => 1,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            Self::Input(m) | Self::Runtime(m) => m,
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
