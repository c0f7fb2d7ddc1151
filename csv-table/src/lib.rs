//! # csv-table
//!
//! The CSV tables of the CNMP toolkit, read and written by one set of
//! rules whichever crate holds the file: the training loader of
//! `cnmp-train`, the robot recorder layout of `robots` and every table the
//! `cnmp` command writes.
//!
//! - [`CsvText`]: a file in memory, read line-accurately. Its
//!   [`Records`] give the [`Header`] (trimmed names, a byte-order mark
//!   removed) and then each [`Row`], whose cells are read as finite
//!   numbers ([`Row::number`]). Every error is an [`Error::Csv`] naming
//!   file, line and column, with lines counted as an editor counts them
//!   (blank lines and CRLF line ends included).
//! - [`Table`]: rows of named columns and the one CSV writer, atomic
//!   through [`cnmp_core::write_atomic`].
//!
//! ```
//! use csv_table::{CsvText, Table};
//!
//! let text = CsvText::from_bytes(b"t,x\n\n0,1.5\n1,NaN\n".to_vec(), "demo.csv");
//! let mut records = text.records();
//! let header = records.header()?;
//! let mut table = Table::new(header.names.clone());
//! let mut errors = Vec::new();
//! while let Some(row) = records.next_row()? {
//!     row.check_len(&header)?;
//!     match (row.number(0, &header), row.number(1, &header)) {
//!         (Ok(t), Ok(x)) => table.push(vec![t, x]),
//!         (Err(e), _) | (_, Err(e)) => errors.push(e.to_string()),
//!     }
//! }
//! assert_eq!(table.column("x"), Some(vec![1.5]));
//! assert_eq!(errors, ["demo.csv:4:2: `NaN` in column `x` is not a finite number"]);
//! # Ok::<(), csv_table::Error>(())
//! ```
//!
//! Example program: `cargo run -p csv-table --example check_csv -- FILE.csv`
//! checks that every cell of a file is a finite number.

mod error;
mod read;
mod write;

pub use error::{Error, Result};
pub use read::{fragment, CsvText, Header, Records, Row};
pub use write::Table;
