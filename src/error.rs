//! The one error type of the crate, with the CLI exit code each kind maps to.

use crate::record::RecordError;
use crate::world::Instability;
use std::path::PathBuf;

/// One problem in the input, with its place: file, line and column where known, and the
/// field path (`particles[3].radius`).
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file the problem is in.
    pub file: PathBuf,
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// 1-based column, if known.
    pub column: Option<usize>,
    /// Field path, empty for whole-file problems.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        if !self.path.is_empty() {
            write!(f, ": {}", self.path)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Everything that can end a command other than success.
#[derive(Debug)]
pub enum Error {
    /// Invalid input found before the run starts (exit code 2); all problems at once.
    Input(Vec<InputError>),
    /// The run became unstable (exit code 1).
    Unstable(Instability),
    /// Output failed while running (exit code 3).
    Output(RecordError),
    /// Interrupted by a signal (exit code 128 + signal: 130 SIGINT, 143 SIGTERM).
    Interrupted(i32),
}

impl Error {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Unstable(_) => 1,
            Error::Output(_) => 3,
            Error::Interrupted(sig) => 128 + sig,
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Input(list) => {
                for (k, e) in list.iter().enumerate() {
                    if k > 0 {
                        writeln!(f)?;
                    }
                    write!(f, "error: {e}")?;
                }
                Ok(())
            }
            Error::Unstable(i) => write!(f, "error: the run became unstable: {i}"),
            Error::Output(e) => write!(f, "error: output failed: {e}"),
            Error::Interrupted(sig) => write!(f, "interrupted by signal {sig}"),
        }
    }
}

impl std::error::Error for Error {}
