//! The crate's error type.

use std::path::PathBuf;

/// What went wrong reading or writing a CSV table.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read, or a table not formatted.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A CSV file is malformed; `line` and `column` are 1-based (0 when
    /// the whole line or file is meant).
    #[error("{path}:{line}:{column}: {reason}")]
    Csv {
        /// The file (the name given for text not read from a file).
        path: PathBuf,
        /// 1-based line, counted in the file as it is (blank lines and
        /// CRLF line ends included).
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        reason: String,
    },
    /// Writing the file failed ([`cnmp_core::write_atomic`]).
    #[error(transparent)]
    Core(#[from] cnmp_core::Error),
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
