//! Writing outputs without harm: a regular file (or a missing one, or the
//! target of a symlink) is replaced atomically; a device, FIFO or socket is
//! written through as a stream; a folder is refused; temporary files are
//! removed on every error and stale ones of dead processes cleaned up.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// How an output path is written, decided from what it names now.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Output {
    /// A regular file or nothing yet (possibly reached through symlinks):
    /// replaced atomically by renaming a temporary file over it.
    Replace(PathBuf),
    /// A character or block device or a FIFO: written through as a stream.
    Stream(PathBuf),
    /// A Unix socket: connected to and written through as a stream.
    Socket(PathBuf),
}

const MAX_SYMLINKS: usize = 40;

fn not_writable(path: &Path, reason: impl Into<String>) -> Error {
    Error::NotWritable {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn write_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Follows `path` through symlinks and says how it is written.
fn classify(path: &Path) -> Result<Output> {
    // `out/` names a folder, whatever exists there.
    let text = path.as_os_str().as_encoded_bytes();
    if text.ends_with(b"/") || text.ends_with(b"/.") {
        return Err(not_writable(
            path,
            "ends in `/`: names a folder, not a file",
        ));
    }
    let mut p = path.to_path_buf();
    for _ in 0..=MAX_SYMLINKS {
        if p.file_name().is_none() {
            return Err(not_writable(
                path,
                "names a folder (`/`, `.` or `..`), not a file",
            ));
        }
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let dir = parent_dir(&p);
                return match std::fs::metadata(&dir) {
                    Ok(m) if m.is_dir() => Ok(Output::Replace(p)),
                    Ok(_) => Err(not_writable(
                        path,
                        format!("{} is not a folder", dir.display()),
                    )),
                    Err(_) => Err(not_writable(
                        path,
                        format!("folder {} does not exist", dir.display()),
                    )),
                };
            }
            Err(e) => return Err(not_writable(path, e.to_string())),
        };
        let ft = meta.file_type();
        if ft.is_symlink() {
            let target = std::fs::read_link(&p).map_err(|e| not_writable(path, e.to_string()))?;
            p = if target.is_absolute() {
                target
            } else {
                parent_dir(&p).join(target)
            };
            continue;
        }
        if ft.is_file() {
            refuse_protected(path, &p, &meta)?;
            return Ok(Output::Replace(p));
        }
        if ft.is_dir() {
            return Err(not_writable(path, "is a folder, not a file"));
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if ft.is_socket() {
                return Ok(Output::Socket(p));
            }
        }
        return Ok(Output::Stream(p));
    }
    Err(not_writable(
        path,
        format!("more than {MAX_SYMLINKS} symlinks to follow"),
    ))
}

/// Refuses to replace an existing file that this process could not write
/// in place: one the user made read-only (no write permission for anyone,
/// refused even for root), or one a write would be denied (another user's
/// file). The atomic rename needs only the folder's permission, so without
/// this it would replace a file its owner protected.
fn refuse_protected(path: &Path, target: &Path, meta: &std::fs::Metadata) -> Result<()> {
    if meta.permissions().readonly() {
        return Err(not_writable(
            path,
            "the file is read-only: make it writable or write elsewhere",
        ));
    }
    // Opening for writing (no truncation, nothing written) asks the
    // system's own permission check.
    match std::fs::OpenOptions::new().write(true).open(target) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => Err(not_writable(
            path,
            format!("the file may not be written by this user ({e})"),
        )),
        Err(_) => Ok(()),
    }
}

fn parent_dir(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn tmp_prefix(target: &Path) -> String {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!(".{name}.tmp")
}

/// Checks, before any long work, that [`write_atomic`] can write `path`: it
/// names a regular file, a missing file in an existing folder, a device, a
/// FIFO or a socket (through any symlinks), and for a file its folder
/// accepts a new file. Nothing is left behind.
///
/// Every refusal is [`Error::NotWritable`] (bad input, found before the
/// work): a path that cannot be a file (a folder, a missing folder, `/`,
/// a path ending in `/`), an existing file that is read-only or not this
/// user's to write, a folder that refuses the probe file (read-only, full).
pub fn check_writable(path: &Path) -> Result<()> {
    match classify(path)? {
        Output::Replace(target) => {
            let dir = parent_dir(&target);
            let probe = dir.join(format!(
                "{}{}.probe",
                tmp_prefix(&target),
                std::process::id()
            ));
            let _ = std::fs::remove_file(&probe);
            let r = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&probe);
            match r {
                Ok(_) => {
                    let _ = std::fs::remove_file(&probe);
                    Ok(())
                }
                Err(e) => Err(not_writable(
                    path,
                    format!("folder {} refuses a new file: {e}", dir.display()),
                )),
            }
        }
        Output::Stream(p) => std::fs::OpenOptions::new()
            .write(true)
            .open(&p)
            .map(drop)
            .map_err(|e| not_writable(path, e.to_string())),
        Output::Socket(_) => Ok(()),
    }
}

/// Writes `bytes` to `path` without ever leaving a half-written file there.
///
/// - A regular file, or a missing one, is replaced atomically: the bytes go
///   to a temporary file `.NAME.tmpPID` beside it, which is synced and
///   renamed over it (keeping the old file's permissions). A symlink is
///   followed (however many) and its final target is replaced that way; the
///   link itself stays.
/// - A character or block device or a FIFO is written through as a stream,
///   and a Unix socket is connected to and written to: neither is ever
///   replaced.
/// - A folder (or `/`, `.`, `..`) is refused with [`Error::NotWritable`].
///
/// The temporary file is removed on every error path, and after a
/// successful write any `.NAME.tmpPID` left beside the target by a process
/// that no longer runs (a killed earlier run) is removed too. Failures while
/// writing are [`Error::Write`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    match classify(path)? {
        Output::Replace(target) => replace_atomic(path, &target, bytes),
        Output::Stream(p) => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&p)
                .map_err(write_err(path))?;
            f.write_all(bytes).map_err(write_err(path))?;
            f.flush().map_err(write_err(path))
        }
        Output::Socket(p) => {
            #[cfg(unix)]
            {
                let mut s = std::os::unix::net::UnixStream::connect(&p).map_err(write_err(path))?;
                s.write_all(bytes).map_err(write_err(path))
            }
            #[cfg(not(unix))]
            {
                let _ = p;
                Err(not_writable(path, "is a socket"))
            }
        }
    }
}

fn replace_atomic(path: &Path, target: &Path, bytes: &[u8]) -> Result<()> {
    let dir = parent_dir(target);
    let prefix = tmp_prefix(target);
    let tmp = dir.join(format!("{prefix}{}", std::process::id()));
    let mode = std::fs::metadata(target).ok().map(|m| m.permissions());
    let open = || {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
    };
    let f = match open() {
        Ok(f) => f,
        // A leftover of an earlier process with our PID (never followed:
        // create_new does not open through a symlink).
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let _ = std::fs::remove_file(&tmp);
            open().map_err(write_err(path))?
        }
        Err(e) => return Err(write_err(path)(e)),
    };
    let result = (|| {
        let mut f = f;
        f.write_all(bytes)?;
        if let Some(mode) = mode {
            f.set_permissions(mode)?;
        }
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, target)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(write_err(path)(e));
    }
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    remove_stale(&dir, &prefix);
    Ok(())
}

/// Removes `PREFIXPID` files in `dir` whose process no longer runs (only
/// where that can be known, from `/proc`).
fn remove_stale(dir: &Path, prefix: &str) {
    let proc_ok = Path::new("/proc/self").exists();
    if !proc_ok {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(pid) = name.strip_prefix(prefix) else {
            continue;
        };
        let pid = pid.strip_suffix(".probe").unwrap_or(pid);
        if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        if pid == std::process::id().to_string() {
            continue;
        }
        if !Path::new("/proc").join(pid).exists() {
            if let Ok(ft) = e.file_type() {
                if ft.is_file() {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
}

/// Whether `a` and `b` name the same file: the same existing file (through
/// symlinks and hard links), or, where neither exists yet, the same name
/// in the same folder.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    let resolve = |p: &Path| {
        let dir = std::fs::canonicalize(parent_dir(p)).ok()?;
        Some(dir.join(p.file_name()?))
    };
    match (resolve(a), resolve(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// Refuses two outputs (or an output and an input it would destroy) that
/// name the same file ([`same_file`]): `files` are pairs of the setting's
/// name (as the front end calls it: `--out`, `out`) and its path; the
/// refusal names both.
pub fn check_distinct(files: &[(&str, &Path)]) -> Result<()> {
    for (i, (na, a)) in files.iter().enumerate() {
        for (nb, b) in &files[i + 1..] {
            if same_file(a, b) {
                return Err(not_writable(
                    a,
                    format!("{na} and {nb} name the same file: one would replace the other"),
                ));
            }
        }
    }
    Ok(())
}
