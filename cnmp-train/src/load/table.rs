//! Reading one CSV file into a table of finite numbers, line-accurate,
//! with the time column and the value columns picked by name.

use super::*;

/// A CSV file in memory, with where its lines start.
///
/// The csv crate's own line numbers drift after blank lines and CRLF line
/// ends, so lines are counted here from the records' byte offsets.
pub(super) struct Source {
    bytes: Vec<u8>,
    /// Byte offset of the start of each line after the first.
    line_starts: Vec<usize>,
}

impl Source {
    fn read(path: &Path) -> Result<Source> {
        // A file whose parse cannot fit in memory is refused before it is
        // read: loading holds the text, its line index and the numbers
        // (about 3x the file), training a few times the numbers.
        let len = fs::metadata(path).map_err(io_error(path))?.len();
        if let Some(avail) = cnmp_core::available_memory() {
            if len.saturating_mul(6) > avail {
                return Err(Error::Dataset(format!(
                    "{}: {} MB is too large for this machine ({} MB of memory available; loading and training need about 6x the file)",
                    path.display(),
                    len >> 20,
                    avail >> 20
                )));
            }
        }
        let bytes = fs::read(path).map_err(io_error(path))?;
        let mut line_starts = Vec::new();
        for (i, &b) in bytes.iter().enumerate() {
            let ends_line = b == b'\n' || (b == b'\r' && bytes.get(i + 1) != Some(&b'\n'));
            if ends_line {
                line_starts.push(i + 1);
            }
        }
        Ok(Source { bytes, line_starts })
    }

    fn reader(&self) -> csv::Reader<&[u8]> {
        csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(&self.bytes[..])
    }

    /// 1-based line of a record that csv reports at byte offset `byte`
    /// (which may point at blank lines skipped before the record).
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
}

pub(super) fn map_csv_error(path: &Path, src: &Source, e: csv::Error) -> Error {
    let line = src.line_of(e.position());
    match e.into_kind() {
        csv::ErrorKind::Io(source) => Error::Io {
            path: path.to_path_buf(),
            source,
        },
        csv::ErrorKind::Utf8 { err, .. } => {
            csv_error(path, line, err.field() + 1, "not valid UTF-8")
        }
        other => csv_error(path, line, 0, format!("{other:?}")),
    }
}

/// Reads the header row: trimmed names (a leading byte-order mark removed).
pub(super) fn read_header(path: &Path) -> Result<(Vec<String>, usize)> {
    let src = Source::read(path)?;
    header_of(path, &src, &mut src.reader())
}

pub(super) fn header_of(
    path: &Path,
    src: &Source,
    rdr: &mut csv::Reader<&[u8]>,
) -> Result<(Vec<String>, usize)> {
    let mut record = csv::StringRecord::new();
    let got = rdr
        .read_record(&mut record)
        .map_err(|e| map_csv_error(path, src, e))?;
    if !got {
        return Err(csv_error(path, 1, 0, "the file is empty (no header row)"));
    }
    let line = src.line_of(record.position());
    let names: Vec<String> = record
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').trim().to_string())
        .collect();
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (j, n) in names.iter().enumerate() {
        if n.is_empty() {
            continue;
        }
        if let Some(i) = seen.insert(n, j) {
            return Err(csv_error(
                path,
                line,
                j + 1,
                format!(
                    "column `{}` appears twice (also column {})",
                    fragment(n),
                    i + 1
                ),
            ));
        }
    }
    Ok((names, line))
}

/// Index of the time column.
pub(super) fn find_time(
    path: &Path,
    header: &[String],
    line: usize,
    name: Option<&str>,
) -> Result<usize> {
    let found = match name {
        Some(n) => header.iter().position(|h| h == n),
        None => header.iter().position(|h| TIME_NAMES.contains(&h.as_str())),
    };
    found.ok_or_else(|| {
        let wanted = match name {
            Some(n) => format!("no time column `{n}` (named in the manifest)"),
            None => format!("no time column (one of {})", list(TIME_NAMES)),
        };
        csv_error(
            path,
            line,
            0,
            format!("{wanted}; columns found: {}", list(&nonempty(header))),
        )
    })
}

pub(super) fn nonempty(header: &[String]) -> Vec<&str> {
    header
        .iter()
        .map(String::as_str)
        .filter(|h| !h.is_empty())
        .collect()
}

/// All columns but time, time stamps and unnamed ones: (index, name).
pub(super) fn default_values(header: &[String], time: usize) -> Vec<(usize, &str)> {
    header
        .iter()
        .enumerate()
        .filter(|&(j, h)| j != time && !h.is_empty() && !STAMP_NAMES.contains(&h.as_str()))
        .map(|(j, h)| (j, h.as_str()))
        .collect()
}

/// Index of the column for value `name`: exact, or an underscore-padded
/// header whose bare name is `name`.
pub(super) fn find_value(header: &[String], name: &str) -> Option<usize> {
    header.iter().position(|h| h == name).or_else(|| {
        header
            .iter()
            .position(|h| h.starts_with('_') && h.trim_matches('_') == name)
    })
}

pub(super) fn read_table(path: &Path, sel: &Selection<'_>) -> Result<Table> {
    let src = Source::read(path)?;
    let mut rdr = src.reader();
    let (header, header_line) = header_of(path, &src, &mut rdr)?;
    let time = find_time(path, &header, header_line, sel.time)?;
    let (names, columns): (Vec<String>, Vec<usize>) = match sel.values {
        None => default_values(&header, time)
            .into_iter()
            .map(|(j, n)| (n.to_string(), j))
            .unzip(),
        Some(wanted) => {
            let mut columns = Vec::with_capacity(wanted.len());
            for n in wanted {
                match find_value(&header, n) {
                    Some(j) if j == time => {
                        return Err(csv_error(
                            path,
                            header_line,
                            j + 1,
                            format!("value `{n}` is the time column"),
                        ))
                    }
                    Some(j) => columns.push(j),
                    None => {
                        let from = sel
                            .source
                            .map(|m| format!(" (named in the values of {})", m.display()))
                            .unwrap_or_default();
                        return Err(csv_error(
                            path,
                            header_line,
                            0,
                            format!(
                                "no value column `{n}`{from}; columns found: {}",
                                list(&nonempty(&header))
                            ),
                        ));
                    }
                }
            }
            (wanted.to_vec(), columns)
        }
    };
    if names.is_empty() {
        return Err(csv_error(
            path,
            header_line,
            0,
            format!(
                "no value columns besides time; columns found: {}",
                list(&nonempty(&header))
            ),
        ));
    }

    let mut times = Vec::new();
    let mut values = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut last_line = header_line;
    loop {
        match rdr.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(map_csv_error(path, &src, e)),
        }
        let line = src.line_of(record.position());
        last_line = line;
        if record.len() != header.len() {
            let column = record.len().min(header.len()) + 1;
            return Err(csv_error(
                path,
                line,
                column,
                format!("{} fields, the header has {}", record.len(), header.len()),
            ));
        }
        let cell = |j: usize| -> Result<f64> {
            let text = &record[j];
            if text.is_empty() {
                return Err(csv_error(
                    path,
                    line,
                    j + 1,
                    format!("empty cell in column `{}`", fragment(&header[j])),
                ));
            }
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(csv_error(
                    path,
                    line,
                    j + 1,
                    format!(
                        "`{}` in column `{}` is not a finite number",
                        fragment(text),
                        fragment(&header[j])
                    ),
                )),
                Err(_) => Err(csv_error(
                    path,
                    line,
                    j + 1,
                    format!(
                        "`{}` in column `{}` is not a number",
                        fragment(text),
                        fragment(&header[j])
                    ),
                )),
            }
        };
        let t = cell(time)?;
        if let Some(&prev) = times.last() {
            if t <= prev {
                return Err(csv_error(
                    path,
                    line,
                    time + 1,
                    format!(
                        "time does not increase: {} after {} in column `{}`",
                        &record[time], prev, header[time]
                    ),
                ));
            }
        }
        times.push(t);
        for &j in &columns {
            values.push(cell(j)?);
        }
    }
    if times.len() < 2 {
        return Err(csv_error(
            path,
            last_line,
            0,
            format!("{} data rows; a demo needs at least 2", times.len()),
        ));
    }
    let phase =
        phase_of(&times).map_err(|e| csv_error(path, last_line, time + 1, e.to_string()))?;
    Ok(Table {
        names,
        phase,
        values,
    })
}
