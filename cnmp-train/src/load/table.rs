//! Reading one CSV file into a table of finite numbers, line-accurate
//! (the rules of `csv-table`), with the time column and the value columns
//! picked by name.

use csv_table::{CsvText, Header};

use super::*;

/// Reads a CSV file by the rules of `csv-table` (lines counted as in the
/// file), refusing one whose parse cannot fit in memory before it is read:
/// loading holds the text, its line index and the numbers (about 3x the
/// file), training a few times the numbers.
fn open(path: &Path) -> Result<CsvText> {
    let len = fs::metadata(path).map_err(io_error(path))?.len();
    check_fits(path, len, cnmp_core::available_memory())?;
    Ok(CsvText::read(path)?)
}

/// Refuses a file of `len` bytes when about 6x that is more than the
/// `available` bytes of memory (unknown: accepted).
fn check_fits(path: &Path, len: u64, available: Option<u64>) -> Result<()> {
    match available {
        Some(avail) if len.saturating_mul(6) > avail => Err(Error::Dataset(format!(
            "{}: {} MB is too large for this machine ({} MB of memory available; loading and training need about 6x the file)",
            path.display(),
            len >> 20,
            avail >> 20
        ))),
        _ => Ok(()),
    }
}

/// Reads the header row: trimmed names (a leading byte-order mark removed),
/// each non-empty name once.
pub(super) fn read_header(path: &Path) -> Result<Header> {
    let text = open(path)?;
    let header = text.records().header()?;
    header.check_unique(&text)?;
    Ok(header)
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
    let text = open(path)?;
    let mut records = text.records();
    let head = records.header()?;
    head.check_unique(&text)?;
    let (header, header_line) = (&head.names, head.line);
    let time = find_time(path, header, header_line, sel.time)?;
    let (names, columns): (Vec<String>, Vec<usize>) = match sel.values {
        None => default_values(header, time)
            .into_iter()
            .map(|(j, n)| (n.to_string(), j))
            .unzip(),
        Some(wanted) => {
            let mut columns = Vec::with_capacity(wanted.len());
            for n in wanted {
                match find_value(header, n) {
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
                                list(&nonempty(header))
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
                list(&nonempty(header))
            ),
        ));
    }

    let mut times = Vec::new();
    let mut values = Vec::new();
    let mut lines = Vec::new();
    let mut last_line = header_line;
    while let Some(row) = records.next_row()? {
        last_line = row.line();
        lines.push(last_line);
        row.check_len(&head)?;
        let t = row.number(time, &head)?;
        if let Some(&prev) = times.last() {
            if t <= prev {
                return Err(row
                    .error(
                        time + 1,
                        format!(
                            "time does not increase: {} after {} in column `{}`",
                            row.text(time),
                            prev,
                            header[time]
                        ),
                    )
                    .into());
            }
        }
        times.push(t);
        for &j in &columns {
            values.push(row.number(j, &head)?);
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
        source: Source {
            path: path.to_path_buf(),
            lines,
            columns,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_too_large_for_the_memory_is_refused_before_it_is_read() {
        let p = Path::new("big.csv");
        let gib = 1u64 << 30;
        // 222 MB on a machine with 1 GiB free: refused, naming the file
        // and both sizes; with 2 GiB free or an unknown amount: accepted.
        let e = check_fits(p, 222 << 20, Some(gib)).unwrap_err().to_string();
        assert!(
            e.contains("big.csv: 222 MB is too large") && e.contains("1024 MB"),
            "{e}"
        );
        assert!(check_fits(p, 222 << 20, Some(2 * gib)).is_ok());
        assert!(check_fits(p, 222 << 20, None).is_ok());
        assert!(check_fits(p, 1 << 62, Some(1 << 63)).is_err());
        assert!(check_fits(p, 0, Some(0)).is_ok());
    }
}
