//! The crate's error type, and the file errors every crate that reads CSV
//! through it shares.

/// Defines an error enum: the variants given, then the two file variants of
/// every crate that reads CSV through this one, with the same words:
///
/// - `Io { path, source }`: a file or folder could not be read or written
///   (`{path}: {source}`);
/// - `Csv { path, line, column, reason }`: a malformed CSV file
///   (`{path}:{line}:{column}: {reason}`), lines counted as in the file.
///
/// The enum derives what its attributes say (`thiserror::Error` for the
/// messages). With `other => f` after it, it also converts from
/// [`Error`]: `Io`, `Csv` and `Core` (the enum needs a
/// `Core(cnmp_core::Error)` variant) to its own, any other to `f(error)`.
///
/// ```
/// csv_table::with_file_errors! {
///     /// Errors of a loader.
///     #[derive(Debug, thiserror::Error)]
///     pub enum Error {
///         /// An error of the core.
///         #[error(transparent)]
///         Core(#[from] cnmp_core::Error),
///         /// Anything else.
///         #[error("{0}")]
///         Other(String),
///     }
///     other => |e: csv_table::Error| Error::Other(e.to_string())
/// }
///
/// let e = Error::from(csv_table::CsvText::from_bytes(b"".to_vec(), "x.csv").records().header().unwrap_err());
/// assert!(matches!(e, Error::Csv { line: 1, .. }), "{e}");
/// ```
#[macro_export]
macro_rules! with_file_errors {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $($variants:tt)*
        }
        $(other => $other:expr)?
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $($variants)*
            /// A file or folder could not be read or written.
            #[error("{path}: {source}")]
            Io {
                /// The file or folder.
                path: ::std::path::PathBuf,
                /// What the system said.
                source: ::std::io::Error,
            },
            /// A CSV file is malformed; `line` and `column` are 1-based (0
            /// when the whole line or file is meant).
            #[error("{path}:{line}:{column}: {reason}")]
            Csv {
                /// The file (the name given for text not read from a file).
                path: ::std::path::PathBuf,
                /// 1-based line, counted in the file as it is (blank lines
                /// and CRLF line ends included).
                line: usize,
                /// 1-based column.
                column: usize,
                /// What is wrong.
                reason: String,
            },
        }

        $(
            impl From<$crate::Error> for $name {
                fn from(e: $crate::Error) -> Self {
                    match e {
                        $crate::Error::Io { path, source } => $name::Io { path, source },
                        $crate::Error::Csv {
                            path,
                            line,
                            column,
                            reason,
                        } => $name::Csv {
                            path,
                            line,
                            column,
                            reason,
                        },
                        $crate::Error::Core(e) => $name::Core(e),
                        e => ($other)(e),
                    }
                }
            }
        )?
    };
}

with_file_errors! {
    /// What went wrong reading or writing a CSV table (a table that cannot
    /// be formatted is an `Io` error too).
    #[derive(Debug, thiserror::Error)]
    #[non_exhaustive]
    pub enum Error {
        /// Writing the file failed ([`cnmp_core::write_atomic`]).
        #[error(transparent)]
        Core(#[from] cnmp_core::Error),
    }
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
