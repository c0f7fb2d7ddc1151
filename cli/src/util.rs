//! Small helpers shared by the subcommands: list parsing and CSV output.

use crate::error::{CliError, CliResult};

/// Parses `a,b,c` into numbers; `what` names the flag in errors.
pub(crate) fn parse_f64_list(s: &str, what: &str) -> CliResult<Vec<f64>> {
    cnmp_core::parse_numbers(s, what).map_err(CliError::input)
}

/// A CSV table of text cells (numbers by [`num`], names), written
/// atomically by the one table writer of `csv-table`.
pub(crate) type Table = csv_table::Table<String>;

/// Formats a number so that it reads back to the same f64.
pub(crate) fn num(v: f64) -> String {
    format!("{v}")
}
