//! A folder of shape folders (the LASA layout): each sub-folder with CSV
//! demos is a shape, the demos of one task.

use std::path::Path;

use cnmp_train::Dataset;

use crate::error::{Error, Result};

/// One shape: its name (the folder's) and its demos (serialisable, so
/// that a front end sends it to other processes whole).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Shape {
    /// Folder name.
    pub name: String,
    /// The demos, all training.
    pub data: Dataset,
}

/// Loads every sub-folder of `dir` that holds CSV files as a shape, sorted
/// by name. Errors name the folder or file that is wrong.
pub fn load_shapes(dir: &Path) -> Result<Vec<Shape>> {
    let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut dirs = Vec::new();
    for e in entries {
        let e = e.map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let p = e.path();
        if p.is_dir() && has_csv(&p) {
            dirs.push(p);
        }
    }
    dirs.sort();
    if dirs.is_empty() {
        return Err(Error::Dataset(format!(
            "{}: no shape folders (sub-folders with CSV demos)",
            dir.display()
        )));
    }
    dirs.into_iter()
        .map(|p| {
            let data = Dataset::from_dir(&p, None)?;
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if data.demos.len() < 3 {
                return Err(Error::Dataset(format!(
                    "{}: {} demos; leaving one out needs at least 3",
                    p.display(),
                    data.demos.len()
                )));
            }
            if data.d_tp() > 0 {
                return Err(Error::Dataset(format!(
                    "{}: the benchmark takes demos without task parameters",
                    p.display()
                )));
            }
            Ok(Shape { name, data })
        })
        .collect()
}

fn has_csv(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut it| {
        it.any(|e| {
            e.is_ok_and(|e| {
                e.path()
                    .extension()
                    .is_some_and(|x| x.eq_ignore_ascii_case("csv"))
            })
        })
    })
}
