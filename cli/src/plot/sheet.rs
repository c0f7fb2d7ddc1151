//! A CSV the toolkit wrote, in memory for a figure: its column names and
//! cells, read as numbers where a figure needs numbers (errors name file,
//! line and column as every reader of the toolkit does).

use std::path::Path;

use csv_table::{fragment, CsvText};

use crate::error::{CliError, CliResult};

/// Largest number of rows a figure reads (a `cnmp predict --steps` at its
/// largest).
const MAX_ROWS: usize = cnmp_core::MAX_PHASES;

/// The cells of a CSV by row, with each row's line in the file.
#[derive(Debug)]
pub(crate) struct Sheet {
    text: CsvText,
    pub(crate) names: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

impl Sheet {
    /// Reads `path`: a header and rows of its length.
    pub(crate) fn read(path: &Path) -> CliResult<Sheet> {
        let text = CsvText::read(path)?;
        let mut records = text.records();
        let header = records.header()?;
        let mut rows = Vec::new();
        while let Some(row) = records.next_row()? {
            row.check_len(&header)?;
            if rows.len() == MAX_ROWS {
                return Err(CliError::input(format!(
                    "{}: more than {MAX_ROWS} rows, more than a figure draws",
                    path.display()
                )));
            }
            let cells = (0..row.len()).map(|j| row.text(j).to_string()).collect();
            rows.push((row.line(), cells));
        }
        if rows.len() < 2 {
            return Err(CliError::input(format!(
                "{}: {} data rows, a figure needs two or more",
                path.display(),
                rows.len()
            )));
        }
        let names = header.names;
        Ok(Sheet { text, names, rows })
    }

    /// The file's name.
    pub(crate) fn path(&self) -> &Path {
        self.text.path()
    }

    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        self.rows.len()
    }

    /// The index of column `name`.
    pub(crate) fn col(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Column `j` as finite numbers, empty cells as `None`.
    pub(crate) fn optional(&self, j: usize) -> CliResult<Vec<Option<f64>>> {
        self.rows
            .iter()
            .map(|(line, cells)| {
                let text = cells[j].as_str();
                if text.is_empty() {
                    return Ok(None);
                }
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(Some(v)),
                    _ => Err(self
                        .text
                        .error(
                            *line,
                            j + 1,
                            format!(
                                "`{}` in column `{}` is not a finite number",
                                fragment(text),
                                fragment(&self.names[j])
                            ),
                        )
                        .into()),
                }
            })
            .collect()
    }

    /// Column `j` as finite numbers; an empty cell is an error.
    pub(crate) fn numbers(&self, j: usize) -> CliResult<Vec<f64>> {
        let v = self.optional(j)?;
        v.iter()
            .zip(&self.rows)
            .map(|(v, (line, _))| {
                v.ok_or_else(|| {
                    self.text
                        .error(
                            *line,
                            j + 1,
                            format!("empty cell in column `{}`", fragment(&self.names[j])),
                        )
                        .into()
                })
            })
            .collect()
    }

    /// Column `j` as text.
    pub(crate) fn texts(&self, j: usize) -> Vec<&str> {
        self.rows.iter().map(|(_, c)| c[j].as_str()).collect()
    }
}
