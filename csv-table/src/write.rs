//! The one table writer: a header row, then the rows, written atomically.

use std::fmt::{Display, Write as _};
use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Rows of named columns, ready for a CSV file or a plot.
///
/// Cells are numbers by default (`Table<f64>`); a table whose cells mix
/// numbers and names (a skill, a status) is a `Table<String>`. Every cell
/// is written with `Display`, so numbers come out in shortest round-trip
/// form and read back to the same `f64`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Table<C = f64> {
    /// Column names.
    pub names: Vec<String>,
    /// Rows, each with one cell per name.
    pub rows: Vec<Vec<C>>,
}

impl<C> Table<C> {
    /// An empty table with these column names.
    pub fn new(names: Vec<String>) -> Self {
        Table {
            names,
            rows: Vec::new(),
        }
    }

    /// Adds a row (one cell per name).
    pub fn push(&mut self, row: Vec<C>) {
        debug_assert_eq!(row.len(), self.names.len());
        self.rows.push(row);
    }
}

impl Table<f64> {
    /// The values of the column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

impl<C: Display> Table<C> {
    /// Writes the table as CSV to `w`: the header row, then the rows.
    pub fn write_csv<W: Write>(&self, w: W) -> std::io::Result<()> {
        let mut wr = csv::Writer::from_writer(w);
        wr.write_record(&self.names)?;
        let mut cell = String::new();
        for r in &self.rows {
            for c in r {
                cell.clear();
                write!(cell, "{c}").expect("formatting into a String");
                wr.write_field(&cell)?;
            }
            wr.write_record(None::<&[u8]>)?;
        }
        wr.flush()
    }

    /// Writes the table as a CSV file, atomically
    /// ([`cnmp_core::write_atomic`]): a reader never sees half a file.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut bytes = Vec::new();
        self.write_csv(&mut bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(cnmp_core::write_atomic(path, &bytes)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_names_are_quoted_where_needed() {
        let mut t = Table::new(vec!["t".into(), "a,b".into()]);
        t.push(vec![0.1, 1e300]);
        t.push(vec![-0.0, 3.0]);
        let mut out = Vec::new();
        t.write_csv(&mut out).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            format!("t,\"a,b\"\n0.1,{}\n-0,3\n", 1e300)
        );
        assert_eq!(t.column("a,b"), Some(vec![1e300, 3.0]));
        let mut s: Table<String> = Table::new(vec!["skill".into()]);
        s.push(vec!["up".into()]);
        let mut out = Vec::new();
        s.write_csv(&mut out).unwrap();
        assert_eq!(out, b"skill\nup\n");
    }

    #[test]
    fn writes_files_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let t = Table {
            names: vec!["x".into()],
            rows: vec![vec![1.5]],
        };
        t.write(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "x\n1.5\n");
    }
}
