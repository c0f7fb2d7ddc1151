//! Reading an input file whole, as hostile input: only a regular file is
//! read (a device such as `/dev/zero`, a FIFO, a socket or a folder is
//! refused before it is opened), and never more than a size cap and the
//! memory available, whatever the file claims or however it grows.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// The largest model or checkpoint file read (bytes): 16 GiB, room for a
/// checkpoint of the largest network (2^27 weights, each with the best
/// model's copy and Adam's two moments, 4 GiB) several times over.
pub const MAX_MODEL_BYTES: u64 = 16 << 30;

/// The largest data file (CSV, manifest) read (bytes): 1 GiB, about 40
/// million numbers; a larger data set is a folder of files.
pub const MAX_DATA_BYTES: u64 = 1 << 30;

fn refuse(path: &Path, reason: String) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, reason),
    }
}

/// The bytes of the regular file at `path` (through symlinks), at most
/// `max` of them, `what` naming the kind of file in the refusals
/// ("model file", "CSV file"): a path that is not a regular file, a file
/// larger than `max` or than the memory available, are refused as
/// [`Error::Io`] naming the file, before anything is allocated.
pub fn read_capped(path: &Path, max: u64, what: &str) -> Result<Vec<u8>> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(refuse(
            path,
            format!("not a regular file ({}): not a {what}", kind(&meta)),
        ));
    }
    let limit = match crate::memory::available_memory() {
        Some(free) => max.min(free),
        None => max,
    };
    let too_large = |len: u64| {
        refuse(
            path,
            format!(
                "{len} bytes, larger than the {} this reads for a {what}{}",
                bytes(max),
                if limit < max {
                    format!(" or the {} of memory available", bytes(limit))
                } else {
                    String::new()
                }
            ),
        )
    };
    if meta.len() > limit {
        return Err(too_large(meta.len()));
    }
    let f = std::fs::File::open(path).map_err(io)?;
    let mut out = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    // One byte past the limit tells a file that grew while read.
    f.take(limit + 1).read_to_end(&mut out).map_err(io)?;
    if out.len() as u64 > limit {
        return Err(too_large(out.len() as u64));
    }
    Ok(out)
}

fn kind(meta: &std::fs::Metadata) -> &'static str {
    let ft = meta.file_type();
    if ft.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_char_device() || ft.is_block_device() {
            return "a device";
        }
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    "not a file"
}

fn bytes(n: u64) -> String {
    if n >= 1 << 30 && n.is_multiple_of(1 << 30) {
        format!("{} GiB", n >> 30)
    } else if n >= 1 << 20 {
        format!("{} MiB", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(unix)]
    fn devices_fifos_and_folders_are_refused_unopened() {
        let e = read_capped(Path::new("/dev/zero"), 1 << 20, "model file").unwrap_err();
        assert!(
            e.to_string().contains("not a regular file (a device)"),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let e = read_capped(dir.path(), 1 << 20, "model file").unwrap_err();
        assert!(e.to_string().contains("(a folder)"), "{e}");
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.is_ok_and(|s| s.success()), "mkfifo runs");
        // Opening a FIFO without a writer would block: it is never opened.
        let e = read_capped(&fifo, 1 << 20, "CSV file").unwrap_err();
        assert!(e.to_string().contains("(a FIFO)"), "{e}");
    }

    #[test]
    fn a_file_over_the_cap_is_refused_and_one_within_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, vec![b'x'; 100]).unwrap();
        assert_eq!(read_capped(&p, 100, "CSV file").unwrap().len(), 100);
        let e = read_capped(&p, 99, "CSV file").unwrap_err();
        assert!(
            e.to_string()
                .contains("100 bytes, larger than the 99 bytes"),
            "{e}"
        );
    }
}
