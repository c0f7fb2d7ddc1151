//! Checks that every cell of a CSV file is a finite number and prints the
//! number of rows and columns, or the first error with its line and column.
//!
//! `cargo run -p csv-table --example check_csv -- FILE.csv`

use std::process::ExitCode;

fn check(path: &str) -> csv_table::Result<(usize, usize)> {
    let text = csv_table::CsvText::read(path)?;
    let mut records = text.records();
    let header = records.header()?;
    let mut rows = 0;
    while let Some(row) = records.next_row()? {
        row.check_len(&header)?;
        for j in 0..row.len() {
            row.number(j, &header)?;
        }
        rows += 1;
    }
    Ok((rows, header.names.len()))
}

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: check_csv FILE.csv");
        return ExitCode::from(2);
    };
    match check(&path) {
        Ok((rows, columns)) => {
            println!("{path}: {rows} rows of {columns} finite numbers");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
