//! Reading a CSV file line-accurately: the header, then rows of cells
//! that must be finite numbers.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A CSV file in memory, with where its lines start.
///
/// The csv crate's own line numbers drift after blank lines and CRLF line
/// ends, so lines are counted here from the records' byte offsets: every
/// line number in an error is the line of the file as an editor shows it.
#[derive(Debug)]
pub struct CsvText {
    path: PathBuf,
    bytes: Vec<u8>,
    /// Byte offset of the start of each line after the first.
    line_starts: Vec<usize>,
}

impl CsvText {
    /// Reads the file at `path`.
    pub fn read(path: impl AsRef<Path>) -> Result<CsvText> {
        let path = path.as_ref();
        let bytes = cnmp_core::read_capped(path, cnmp_core::MAX_DATA_BYTES, "CSV file").map_err(
            |e| match e {
                cnmp_core::Error::Io { path, source } => Error::Io { path, source },
                e => Error::Core(e),
            },
        )?;
        Ok(CsvText::from_bytes(bytes, path))
    }

    /// Text already in memory; `path` names it in errors.
    pub fn from_bytes(bytes: Vec<u8>, path: impl Into<PathBuf>) -> CsvText {
        let mut line_starts = Vec::new();
        for (i, &b) in bytes.iter().enumerate() {
            let ends_line = b == b'\n' || (b == b'\r' && bytes.get(i + 1) != Some(&b'\n'));
            if ends_line {
                line_starts.push(i + 1);
            }
        }
        CsvText {
            path: path.into(),
            bytes,
            line_starts,
        }
    }

    /// The file's name, as errors give it.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// An [`Error::Csv`] at `line` and `column` of this file.
    pub fn error(&self, line: usize, column: usize, reason: impl Into<String>) -> Error {
        Error::Csv {
            path: self.path.clone(),
            line,
            column,
            reason: reason.into(),
        }
    }

    /// The records, from the first (the header); fields trimmed, rows of
    /// any length (checked by [`Row::check_len`]), blank lines skipped.
    pub fn records(&self) -> Records<'_> {
        let reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(&self.bytes[..]);
        Records {
            text: self,
            reader,
            record: csv::StringRecord::new(),
        }
    }

    /// 1-based line of a record that csv reports at `position` (whose
    /// byte offset may point at blank lines skipped before the record).
    fn line_of(&self, position: Option<&csv::Position>) -> usize {
        let Some(p) = position else { return 0 };
        let mut b = usize::try_from(p.byte())
            .unwrap_or(usize::MAX)
            .min(self.bytes.len());
        while matches!(self.bytes.get(b), Some(b'\n' | b'\r')) {
            b += 1;
        }
        1 + self.line_starts.partition_point(|&s| s <= b)
    }

    fn csv_error(&self, e: csv::Error) -> Error {
        let line = self.line_of(e.position());
        match e.into_kind() {
            csv::ErrorKind::Io(source) => Error::Io {
                path: self.path.clone(),
                source,
            },
            csv::ErrorKind::Utf8 { err, .. } => {
                self.error(line, err.field() + 1, "not valid UTF-8")
            }
            other => self.error(line, 0, format!("{other:?}")),
        }
    }
}

/// The header row of a file: trimmed names and the line they stand on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Header {
    /// Column names, trimmed, a leading byte-order mark removed.
    pub names: Vec<String>,
    /// The header's 1-based line.
    pub line: usize,
}

impl Header {
    /// Refuses a name that appears twice (empty names are not compared).
    pub fn check_unique(&self, text: &CsvText) -> Result<()> {
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (j, n) in self.names.iter().enumerate() {
            if n.is_empty() {
                continue;
            }
            if let Some(i) = seen.insert(n, j) {
                return Err(text.error(
                    self.line,
                    j + 1,
                    format!(
                        "column `{}` appears twice (also column {})",
                        fragment(n),
                        i + 1
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The records of a [`CsvText`], read one at a time.
#[derive(Debug)]
pub struct Records<'a> {
    text: &'a CsvText,
    reader: csv::Reader<&'a [u8]>,
    record: csv::StringRecord,
}

impl Records<'_> {
    /// Reads the header row (an error if the file has none).
    pub fn header(&mut self) -> Result<Header> {
        let got = self
            .reader
            .read_record(&mut self.record)
            .map_err(|e| self.text.csv_error(e))?;
        if !got {
            return Err(self.text.error(1, 0, "the file is empty (no header row)"));
        }
        let line = self.text.line_of(self.record.position());
        let names = self
            .record
            .iter()
            .map(|h| h.trim_start_matches('\u{feff}').trim().to_string())
            .collect();
        Ok(Header { names, line })
    }

    /// The next row, `None` after the last.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>> {
        let got = self
            .reader
            .read_record(&mut self.record)
            .map_err(|e| self.text.csv_error(e))?;
        if !got {
            return Ok(None);
        }
        Ok(Some(Row {
            text: self.text,
            line: self.text.line_of(self.record.position()),
            record: &self.record,
        }))
    }
}

/// One data row: its fields and its line.
#[derive(Debug)]
pub struct Row<'a> {
    text: &'a CsvText,
    line: usize,
    record: &'a csv::StringRecord,
}

impl Row<'_> {
    /// The row's 1-based line in the file.
    pub fn line(&self) -> usize {
        self.line
    }

    /// Number of fields.
    pub fn len(&self) -> usize {
        self.record.len()
    }

    /// Whether the row has no field.
    pub fn is_empty(&self) -> bool {
        self.record.is_empty()
    }

    /// The trimmed text of field `j` (0-based; empty past the end).
    pub fn text(&self, j: usize) -> &str {
        self.record.get(j).unwrap_or("")
    }

    /// Refuses a row whose number of fields differs from the header's.
    pub fn check_len(&self, header: &Header) -> Result<()> {
        let (n, want) = (self.record.len(), header.names.len());
        if n == want {
            return Ok(());
        }
        Err(self.error(
            n.min(want) + 1,
            format!("{n} fields, the header has {want}"),
        ))
    }

    /// Field `j` as a finite number; an empty cell, text that is not a
    /// number, NaN and infinities are errors naming the column.
    pub fn number(&self, j: usize, header: &Header) -> Result<f64> {
        let text = self.text(j);
        let name = header.names.get(j).map_or("", String::as_str);
        if text.is_empty() {
            return Err(self.error(j + 1, format!("empty cell in column `{}`", fragment(name))));
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.error(
                j + 1,
                format!(
                    "`{}` in column `{}` is not a finite number",
                    fragment(text),
                    fragment(name)
                ),
            )),
            Err(_) => Err(self.error(
                j + 1,
                format!(
                    "`{}` in column `{}` is not a number",
                    fragment(text),
                    fragment(name)
                ),
            )),
        }
    }

    /// An [`Error::Csv`] at `column` of this row's line.
    pub fn error(&self, column: usize, reason: impl Into<String>) -> Error {
        self.text.error(self.line, column, reason)
    }
}

/// A short, escaped fragment of text read from a file: at most 32
/// characters, control and non-ASCII characters escaped, so that a file
/// that is not CSV is never echoed at length in an error.
pub fn fragment(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i == 32 {
            out.push_str("...");
            break;
        }
        if c.is_ascii_graphic() || c == ' ' {
            out.push(c);
        } else {
            out.extend(c.escape_default());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_stay_right_after_blank_lines_and_crlf() {
        let text = CsvText::from_bytes(b"t,x\r\n\r\n0,1\n\n\n1,oops\n".to_vec(), "a.csv");
        let mut rows = text.records();
        let header = rows.header().unwrap();
        assert_eq!(
            (header.names.clone(), header.line),
            (vec!["t".into(), "x".into()], 1)
        );
        let row = rows.next_row().unwrap().unwrap();
        assert_eq!((row.line(), row.number(1, &header).unwrap()), (3, 1.0));
        let row = rows.next_row().unwrap().unwrap();
        let e = row.number(1, &header).unwrap_err().to_string();
        assert_eq!(e, "a.csv:6:2: `oops` in column `x` is not a number");
        assert!(rows.next_row().unwrap().is_none());
    }

    #[test]
    fn non_finite_and_empty_cells_are_refused() {
        let text = CsvText::from_bytes(b"t,x\n0,NaN\n1,\n2,inf\n".to_vec(), "a.csv");
        let mut rows = text.records();
        let h = rows.header().unwrap();
        let mut errors = Vec::new();
        while let Some(row) = rows.next_row().unwrap() {
            errors.push(row.number(1, &h).unwrap_err().to_string());
        }
        assert!(errors[0].contains("a.csv:2:2:") && errors[0].contains("finite"));
        assert!(errors[1].contains("a.csv:3:2:") && errors[1].contains("empty"));
        assert!(errors[2].contains("a.csv:4:2:") && errors[2].contains("finite"));
    }

    #[test]
    fn short_rows_and_repeated_names_name_their_column() {
        let text = CsvText::from_bytes("\u{feff}t, x ,x\n0,1\n".into(), "a.csv");
        let mut rows = text.records();
        let h = rows.header().unwrap();
        assert_eq!(h.names, ["t", "x", "x"]);
        let e = h.check_unique(&text).unwrap_err().to_string();
        assert_eq!(e, "a.csv:1:3: column `x` appears twice (also column 2)");
        let row = rows.next_row().unwrap().unwrap();
        let e = row.check_len(&h).unwrap_err().to_string();
        assert_eq!(e, "a.csv:2:3: 2 fields, the header has 3");
    }

    #[test]
    fn fragments_are_short_and_escaped() {
        assert_eq!(fragment("a\u{1b}b"), "a\\u{1b}b");
        assert_eq!(fragment(&"x".repeat(40)), format!("{}...", "x".repeat(32)));
    }
}
