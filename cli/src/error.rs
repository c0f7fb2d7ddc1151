//! The one place where errors become text and exit codes.

use std::fmt::Display;

use cnmp_core::SettingError;

/// An error that ends the command: one line on stderr and an exit code.
#[derive(Debug)]
pub(crate) struct CliError {
    /// 2 for bad input (files, arguments), 1 for a failure while running.
    pub(crate) code: u8,
    pub(crate) message: String,
}

impl CliError {
    /// Bad input: exit code 2.
    pub(crate) fn input(message: impl Display) -> Self {
        CliError {
            code: 2,
            message: message.to_string(),
        }
    }

    /// A failure while running (training diverged, an unsafe trajectory, ...): exit code 1.
    pub(crate) fn failure(message: impl Display) -> Self {
        CliError {
            code: 1,
            message: message.to_string(),
        }
    }
}

impl From<cnmp_core::Error> for CliError {
    fn from(e: cnmp_core::Error) -> Self {
        match e {
            // A write that failed while running (full disk, read-only file
            // system) is a failure, not bad input.
            cnmp_core::Error::Write { .. } => CliError::failure(e),
            e => CliError::input(worded(&e)),
        }
    }
}

impl From<cnmp_train::Error> for CliError {
    fn from(e: cnmp_train::Error) -> Self {
        match e {
            cnmp_train::Error::Diverged { .. } | cnmp_train::Error::Checkpoint { .. } => {
                CliError::failure(e)
            }
            cnmp_train::Error::Core(e) => CliError::from(e),
            e => CliError::input(worded(&e)),
        }
    }
}

impl From<csv_table::Error> for CliError {
    fn from(e: csv_table::Error) -> Self {
        match e {
            // A table's write failing is the core's `Write` (a failure);
            // an `Io` is a file that could not be read: bad input.
            csv_table::Error::Core(e) => CliError::from(e),
            e => CliError::input(e),
        }
    }
}

/// `From` for the errors of library crates above the core: each variant
/// named holds a lower crate's error and converts as that error does;
/// every other variant is bad input (a setting or an input to fix), in the
/// words of the command line ([`worded`]).
macro_rules! from_library_error {
    ($($krate:ident { $($wraps:ident),* }),* $(,)?) => {$(
        impl From<$krate::Error> for CliError {
            fn from(e: $krate::Error) -> Self {
                match e {
                    $($krate::Error::$wraps(e) => CliError::from(e),)*
                    e => CliError::input(worded(&e)),
                }
            }
        }
    )*};
}

from_library_error!(
    cnmp_bench { Train, Core },
    blend { Model },
    concat_planner { Core },
    env_state { Planner },
);

/// Result of a subcommand.
pub(crate) type CliResult<T = ()> = Result<T, CliError>;

/// Maps an I/O error on `path` to an input error naming the file.
pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> CliError + '_ {
    move |e| CliError::input(format!("{}: {e}", path.display()))
}

/// The flag of `cnmp` that gives the library setting `name` (the name
/// the library's settings types and errors use, snake case), if one does:
/// the one place where setting names become flags.
pub(crate) fn flag_of(name: &str) -> Option<String> {
    let flag = match name {
        // The network's widths come from one flag.
        "hidden" | "representation" => "width",
        // Settings no flag gives: the library's message as it is.
        "d_y" | "dimensions" | "adam" | "std_floor" | "normaliser" | "search_points"
        | "time_weight" | "speed_limit" | "batch_rows" | "stop_at_goal" => return None,
        "tolerance" => "tol",
        name => name,
    };
    Some(format!("--{}", flag.replace('_', "-")))
}

/// A library error in the words of the command line: a refused setting as
/// `--FLAG: REASON` ([`flag_of`]), anything else as the library says it.
pub(crate) fn worded(e: &(impl SettingError + Display)) -> String {
    cnmp_core::worded_with(e, flag_of)
}
