//! Small helpers shared by the subcommands: list parsing and CSV output.

use std::path::Path;

use crate::error::{CliError, CliResult};

/// Parses `a,b,c` into numbers; `what` names the flag in errors.
pub(crate) fn parse_f64_list(s: &str, what: &str) -> CliResult<Vec<f64>> {
    cnmp_core::parse_numbers(s, what).map_err(CliError::input)
}

/// A CSV table built in memory and written atomically.
#[derive(Debug)]
pub(crate) struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    pub(crate) fn new(header: Vec<String>) -> Self {
        Table {
            header,
            rows: Vec::new(),
        }
    }

    pub(crate) fn push(&mut self, row: Vec<String>) {
        debug_assert_eq!(row.len(), self.header.len());
        self.rows.push(row);
    }

    pub(crate) fn write(&self, path: &Path) -> CliResult {
        let mut w = csv::Writer::from_writer(Vec::new());
        let fail = |e: csv::Error| CliError::failure(format!("{}: {e}", path.display()));
        w.write_record(&self.header).map_err(fail)?;
        for r in &self.rows {
            w.write_record(r).map_err(fail)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| CliError::failure(format!("{}: {e}", path.display())))?;
        cnmp_core::write_atomic(path, &bytes)?;
        Ok(())
    }
}

/// Formats a number so that it reads back to the same f64.
pub(crate) fn num(v: f64) -> String {
    format!("{v}")
}
