//! Keeping a trained model when its file cannot be written: the one place
//! that chooses where a model goes when its own path (the output or a
//! checkpoint) refused it (a full disk, a removed folder).

use std::path::{Path, PathBuf};

use cnmp_core::Cnmp;

/// Writes `model` beside `near` (a regular file's folder) as
/// `NAME.rescued-PID.cnmp`, else in the temporary folder under that name,
/// and returns where it went; `None` when neither took it.
pub fn rescue(model: &Cnmp, near: &Path) -> Option<PathBuf> {
    let name = near
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model.cnmp".into());
    let spare = format!("{name}.rescued-{}.cnmp", std::process::id());
    // Beside a regular file; a device's folder (/dev) is no place for it.
    let beside = std::fs::metadata(near)
        .map_or(true, |m| m.is_file())
        .then(|| near.with_file_name(&spare));
    beside
        .into_iter()
        .chain([std::env::temp_dir().join(&spare)])
        .find(|p| model.save(p).is_ok())
}

/// The end of a message about a model that could not be written, saying
/// where [`rescue`] put it (`; the trained model was written to P instead`).
pub fn rescued_words(at: Option<&Path>, what: &str) -> String {
    match at {
        Some(p) => format!("; {what} was written to {} instead", p.display()),
        None => format!("; {what} could not be written anywhere"),
    }
}
